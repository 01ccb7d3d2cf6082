//! Where a running trial streams its records: [`TrialSink`].

use super::result::{PlanRecord, UpdateRecord};
use crate::contingency::TrueScene;
use crate::robot::FrontLine;

/// Receives a trial's records as [`super::run_trial_observed`] makes them,
/// each complete and equal to the one the result will hold (truth and
/// localisation error included), so a sink that writes them out (a live
/// log) leaves a usable prefix of the trial if the process dies.
///
/// Every method defaults to doing nothing. The calls come in trial order:
/// [`TrialSink::on_start`] once, then [`TrialSink::on_update`] per filter
/// update (the first scan's first), with [`TrialSink::on_plan`] for each
/// plan when its execution ends (its record is final only then: see
/// [`PlanRecord::end`]), after the last update it executed and before the
/// next plan's first update, and [`TrialSink::on_relocalise`] where the
/// trial re-localised.
pub trait TrialSink {
    /// The scene was drawn and the target's front face fitted on the first
    /// scan (what places the belief's coordinates in the world), before any
    /// record.
    fn on_start(&mut self, _scene: &TrueScene, _line: &FrontLine) {}

    /// A filter update's record (`result.trace[record.update - 1]`).
    fn on_update(&mut self, _record: &UpdateRecord) {}

    /// A plan's record, once its execution ended
    /// (`result.plans[record.index]`).
    fn on_plan(&mut self, _record: &PlanRecord) {}

    /// The target was seen off its line and its face refitted on `line`
    /// (`planner.relocalise`): later records place the boxes on it. Comes
    /// after the update that showed it and the end of the plan it
    /// stopped.
    fn on_relocalise(&mut self, _line: &FrontLine) {}

    /// Asked after every filter update, and after every SQP iteration while
    /// the robot plans (a plan takes a good part of a second; a large
    /// planner configuration, minutes): `true` ends the trial there with
    /// [`SimError::Interrupted`](crate::SimError::Interrupted) and no
    /// result (the records already streamed stay streamed). Default: never.
    fn interrupted(&mut self) -> bool {
        false
    }
}

/// A sink that ignores everything ([`super::run_trial`]'s).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoSink;

impl TrialSink for NoSink {}
