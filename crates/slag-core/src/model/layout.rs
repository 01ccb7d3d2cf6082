//! How a state vector splits into its known and uncertain parts.

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::error::{Result, check_len};

/// The split of a state `x ∈ Rⁿ` into a known part (the robot's, first
/// `known` components) and an uncertain part (the world's, the remaining
/// `uncertain` components), over which the belief is held.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct StateLayout {
    /// Number of known components (may be 0).
    pub known: usize,
    /// Number of uncertain components (at least 1 for a planning problem).
    pub uncertain: usize,
}

impl StateLayout {
    /// A layout with `known` known and `uncertain` uncertain components.
    pub fn new(known: usize, uncertain: usize) -> Self {
        Self { known, uncertain }
    }

    /// The whole state dimension `n = known + uncertain`.
    pub fn dim(&self) -> usize {
        self.known + self.uncertain
    }

    /// Joins a known and an uncertain part into a state, checking lengths.
    pub fn join(&self, known: &[f64], uncertain: &[f64]) -> Result<DVector<f64>> {
        check_len("known part of the state", self.known, known.len())?;
        check_len(
            "uncertain part of the state",
            self.uncertain,
            uncertain.len(),
        )?;
        Ok(DVector::from_iterator(
            self.dim(),
            known.iter().chain(uncertain).copied(),
        ))
    }

    /// The known part of `x`.
    ///
    /// # Panics
    /// As slice indexing does, if `x` is shorter than the known part.
    pub fn known_part<'a>(&self, x: &'a [f64]) -> &'a [f64] {
        &x[..self.known]
    }

    /// The uncertain part of `x`.
    ///
    /// # Panics
    /// As slice indexing does, if `x` is shorter than the known part.
    pub fn uncertain_part<'a>(&self, x: &'a [f64]) -> &'a [f64] {
        &x[self.known..]
    }
}
