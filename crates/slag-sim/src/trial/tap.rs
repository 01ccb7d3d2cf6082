//! The box world with its truth shared as it happens, so the recorder can
//! complete each filter update's record while the controller runs (the
//! controller holds the world and the recorder apart).

use std::cell::RefCell;

use nalgebra::DVector;
use slag_core::planner::{Measurement, World};

use super::world::{BoxWorld, StepTruth};

/// [`BoxWorld`] behind slag-core's [`World`], copying each control step's
/// truth into a cell the recorder reads.
pub(crate) struct TappedWorld<'a> {
    world: &'a mut BoxWorld,
    truth: &'a RefCell<Vec<StepTruth>>,
}

impl<'a> TappedWorld<'a> {
    /// Wraps `world`; its truth so far and from now on goes to `truth`.
    pub fn new(world: &'a mut BoxWorld, truth: &'a RefCell<Vec<StepTruth>>) -> Self {
        if let Ok(mut copy) = truth.try_borrow_mut() {
            copy.clone_from(&world.truth);
        }
        Self { world, truth }
    }
}

impl World for TappedWorld<'_> {
    fn known_state(&self) -> DVector<f64> {
        self.world.known_state()
    }

    fn execute(&mut self, u: &DVector<f64>) -> slag_core::Result<Vec<Measurement>> {
        let measurements = self.world.execute(u);
        // Also after an error: whatever steps the world logged.
        let mut truth = self
            .truth
            .try_borrow_mut()
            .map_err(|e| slag_core::Error::model("world", e))?;
        let seen = truth.len();
        truth.extend(self.world.truth.iter().skip(seen).cloned());
        measurements
    }
}
