//! Looking at trials: MCAP logs for Foxglove, figures (SVG and PNG), and
//! the commented default configuration. Everything here reads results (or
//! a running trial's records); nothing runs a trial, so the CLI and the
//! Python module share it.
//!
//! * [`mcap`]: a trial as an MCAP log ([`write_trial_mcap`]), stamped in
//!   simulated time; [`live`]: the same log written as the trial runs
//!   ([`LiveLog`]); [`foxglove`]: the JSON messages and schemas it uses.
//! * [`trial_figure`]: the paper's Figure 2 for one trial
//!   ([`trial_figure_svg`]).
//! * [`experiment_figure`]: the paper's Figure 3(c, d) for an experiment
//!   directory ([`write_experiment_figure`]).
//! * [`svg`], [`png`]: the SVG writer and its rasterisation (resvg, with an
//!   embedded font).
//! * [`config_doc`](mod@config_doc): [`commented_toml`], the configuration with a comment
//!   on every key.
//! * [`view`]: a trial's result placed in the world frame.
//!
//! # Example
//!
//! ```
//! use slag_sim::report::{commented_toml, experiment_figure_svg};
//! use slag_sim::trial::TrialConfig;
//!
//! let text = commented_toml(&TrialConfig::default())?;
//! assert!(text.contains("# Number of rays in the fan, at most 100 000."));
//! let svg = experiment_figure_svg(&[]);
//! assert!(svg.starts_with("<?xml"));
//! # Ok::<(), slag_sim::SimError>(())
//! ```

pub mod config_doc;
pub mod experiment_figure;
pub mod foxglove;
pub mod live;
pub mod mcap;
pub mod png;
pub mod svg;
pub mod trial_figure;
pub mod view;

pub use config_doc::{commented_toml, config_doc, config_keys};
pub use experiment_figure::{experiment_figure_svg, write_experiment_figure};
pub use live::LiveLog;
pub use mcap::{
    LenientRead, LoggedMessage, TrialLog, read_messages_lenient, write_trial_log, write_trial_mcap,
};
pub use png::{svg_to_png, write_svg_png};
pub use trial_figure::trial_figure_svg;
pub use view::{BoxPair, TrialView};
