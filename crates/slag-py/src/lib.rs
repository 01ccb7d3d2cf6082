//! Python bindings of slag (built by maturin); see `python/slag`.
