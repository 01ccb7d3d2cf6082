//! slag-sim
