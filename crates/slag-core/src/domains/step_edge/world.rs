//! The simulated step-edge world.

use nalgebra::{DVector, dvector};
use rand::RngCore;
use rand_distr::{Distribution, Normal};

use super::{BASELINE, MAX_SPEED, NOISE_STD, STEP_HEIGHT, STEP_WIDTH, logistic};
use crate::error::{Error, Result, check_len};
use crate::planner::{Measurement, World};

/// The simulated step-edge world: a true edge, noisy observations.
#[derive(Clone, Debug)]
pub struct StepEdgeWorld<R> {
    q: f64,
    edge: f64,
    noise: Normal<f64>,
    rng: R,
}

impl<R: RngCore> StepEdgeWorld<R> {
    /// A world with the sensor at `q` and the edge at `edge`; `rng` draws the
    /// observation noise.
    pub fn new(q: f64, edge: f64, rng: R) -> Result<Self> {
        if !(q.is_finite() && edge.is_finite()) {
            return Err(Error::non_finite("step-edge world start"));
        }
        let noise =
            Normal::new(0.0, NOISE_STD).map_err(|e| Error::invalid("noise_std", e.to_string()))?;
        Ok(Self {
            q,
            edge,
            noise,
            rng,
        })
    }

    /// The true edge position (for metrics; the controller never sees it).
    pub fn edge(&self) -> f64 {
        self.edge
    }

    /// The sensor's position.
    pub fn sensor(&self) -> f64 {
        self.q
    }
}

impl<R: RngCore> World for StepEdgeWorld<R> {
    fn known_state(&self) -> DVector<f64> {
        dvector![self.q]
    }

    fn execute(&mut self, u: &DVector<f64>) -> Result<Vec<Measurement>> {
        check_len("step-edge action", 1, u.len())?;
        if !u[0].is_finite() {
            return Err(Error::non_finite("step-edge action"));
        }
        self.q += u[0].clamp(-MAX_SPEED, MAX_SPEED);
        let clean = BASELINE - STEP_HEIGHT * logistic((self.q - self.edge) / STEP_WIDTH);
        let z = clean + self.noise.sample(&mut self.rng);
        Ok(vec![Measurement {
            known: dvector![self.q],
            z: dvector![z],
        }])
    }
}
