//! slag-py
