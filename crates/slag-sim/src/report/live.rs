//! A trial's MCAP log written as the trial runs: [`LiveLog`], a
//! [`TrialSink`] over [`TrialLog`].

use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

use super::mcap::TrialLog;
use crate::contingency::TrueScene;
use crate::error::SimError;
use crate::robot::FrontLine;
use crate::trial::{PlanRecord, TrialConfig, TrialSink, TrialSummary, UpdateRecord};

/// The file before the trial starts, its log after.
enum State<'a> {
    Waiting(BufWriter<File>),
    Logging(Box<TrialLog<'a, BufWriter<File>>>),
    /// Writing failed (the error is kept) or the file was handed on.
    Stopped,
}

/// Writes a trial's MCAP log (see [`super::mcap`]) record by record as
/// [`crate::trial::run_trial_observed`] streams them, each flushed to disk
/// before the trial goes on: a process killed mid-trial leaves a log that
/// opens up to the last update made. [`LiveLog::finish`] writes the summary
/// and the index. The messages are those [`super::write_trial_log`] writes
/// for the trial's result, in the same order.
///
/// ```no_run
/// use slag_sim::Contingency;
/// use slag_sim::report::LiveLog;
/// use slag_sim::trial::{TrialConfig, run_trial_observed};
///
/// let config = TrialConfig::default();
/// let mut log = LiveLog::create("hard.mcap".as_ref(), &config)?;
/// let result = run_trial_observed(&config, Contingency::Hard, 0, &mut log)?;
/// log.finish(&result.summary)?;
/// # Ok::<(), slag_sim::SimError>(())
/// ```
pub struct LiveLog<'a> {
    name: String,
    config: &'a TrialConfig,
    state: State<'a>,
    /// The first write error; logging stops there.
    error: Option<SimError>,
}

impl<'a> LiveLog<'a> {
    /// Creates (or truncates) the file `path` for the log of a trial
    /// running with `config`; its first records are written when the trial
    /// starts.
    pub fn create(path: &Path, config: &'a TrialConfig) -> Result<Self, SimError> {
        let name = path.display().to_string();
        let file = File::create(path).map_err(|e| SimError::Io {
            path: name.clone(),
            reason: e.to_string(),
        })?;
        Ok(Self {
            name,
            config,
            state: State::Waiting(BufWriter::new(file)),
            error: None,
        })
    }

    /// Writes the trial's summary and the index that makes the file
    /// seekable. Fails with the first error met while logging, if any (the
    /// file then holds the records before it), or if the trial never
    /// started.
    pub fn finish(mut self, summary: &TrialSummary) -> Result<(), SimError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        match std::mem::replace(&mut self.state, State::Stopped) {
            State::Logging(log) => log.finish(summary),
            State::Waiting(_) | State::Stopped => Err(SimError::Io {
                path: self.name,
                reason: "the trial never started: nothing was logged".to_string(),
            }),
        }
    }

    /// Runs `write` on the log, keeping its first error and stopping there.
    fn write(
        &mut self,
        write: impl FnOnce(&mut TrialLog<'a, BufWriter<File>>) -> Result<(), SimError>,
    ) {
        if let State::Logging(log) = &mut self.state
            && let Err(e) = write(log)
        {
            self.state = State::Stopped;
            self.error = Some(e);
        }
    }
}

impl TrialSink for LiveLog<'_> {
    fn on_start(&mut self, scene: &TrueScene, line: &FrontLine) {
        let State::Waiting(file) = std::mem::replace(&mut self.state, State::Stopped) else {
            return;
        };
        match TrialLog::new(file, self.name.clone(), self.config, scene, line) {
            Ok(log) => self.state = State::Logging(Box::new(log)),
            Err(e) => self.error = Some(e),
        }
    }

    fn on_update(&mut self, record: &UpdateRecord) {
        self.write(|log| log.log_update(record));
    }

    fn on_plan(&mut self, record: &PlanRecord) {
        self.write(|log| log.log_plan(record));
    }

    fn on_relocalise(&mut self, line: &FrontLine) {
        self.write(|log| {
            log.relocalise(line);
            Ok(())
        });
    }
}
