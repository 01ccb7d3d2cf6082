//! The `slag` command-line tool: a thin shell over slag-sim.
//!
//! ```sh
//! slag trial --contingency hard --seed 3
//! slag experiment --trials 12 --contingency both --jobs 2 --out results/paper
//! slag config > my.toml && slag trial --config my.toml
//! slag config --config my.toml   # checked, printed in full
//! slag trial --contingency hard --log hard.mcap --figure hard.svg
//! ```

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use slag_core::planner::Termination;
use slag_sim::experiment::{ExperimentPlan, PUSHING_DISABLED, Progress, run_experiment, summarise};
use slag_sim::report;
use slag_sim::robot::FrontLine;
use slag_sim::trial::{
    PlanRecord, TrialConfig, TrialResult, TrialSink, TrialSummary, UpdateRecord, run_trial_observed,
};
use slag_sim::{Contingency, TrueScene};

/// Belief-space planning for the two-box SLAG scenario.
#[derive(Parser, Debug)]
#[command(name = "slag", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// Which contingencies an experiment runs.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum Which {
    /// Boxes usually separated by a visible gap.
    Easy,
    /// The occluder pressed against the target.
    Hard,
    /// Both, easy first.
    Both,
}

/// The contingency of one trial.
#[derive(Clone, Copy, Debug, ValueEnum)]
enum One {
    /// Boxes usually separated by a visible gap.
    Easy,
    /// The occluder pressed against the target.
    Hard,
}

impl From<One> for Contingency {
    fn from(one: One) -> Self {
        match one {
            One::Easy => Contingency::Easy,
            One::Hard => Contingency::Hard,
        }
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run one trial, printing a line per plan as it ends and a summary.
    Trial {
        /// The contingency.
        #[arg(long, value_enum, default_value = "easy")]
        contingency: One,
        /// The trial's seed (a whole number, 0 or more).
        #[arg(long, default_value_t = 0, value_parser = whole_number, allow_hyphen_values = true)]
        seed: u64,
        /// A TOML configuration (see `slag config`); defaults otherwise.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Forbid the planner to push (the ablation of the hard case).
        #[arg(long)]
        no_push: bool,
        /// Also write the whole trial result (trace, plans) as JSON here
        /// (`-`: to standard output, the other lines then going to standard
        /// error).
        #[arg(long)]
        json: Option<PathBuf>,
        /// Also write an MCAP log of the trial here, for Foxglove: true and
        /// estimated boxes, paddle, scans, transforms, belief, plans. It is
        /// written as the trial runs: an interrupted trial leaves a log
        /// that opens up to its last filter update.
        #[arg(long, value_name = "FILE.mcap")]
        log: Option<PathBuf>,
        /// Also draw the trial (true and hypothesis boxes, paddle path,
        /// pushes, scan rays) here: SVG, or PNG if the name ends in `.png`.
        #[arg(long, value_name = "FILE.svg")]
        figure: Option<PathBuf>,
    },
    /// Run the paper's experiment: seeds 0..N (or S..S+N) per contingency, in parallel,
    /// resumable, with summary.json, trials.csv, summary.md and the paper's
    /// Figure 3(c, d) (figure3.svg, figure3.png) in DIR.
    Experiment {
        /// Trials per contingency (seeds 0..N, or from --first-seed).
        #[arg(long, default_value_t = 12, value_parser = count, allow_hyphen_values = true)]
        trials: u64,
        /// The first seed: runs seeds S..S+N (0, the paper's experiment, by
        /// default; others measure a setting on seeds it was not tuned on).
        #[arg(long, value_name = "S", default_value_t = 0, value_parser = whole_number, allow_hyphen_values = true)]
        first_seed: u64,
        /// The contingencies.
        #[arg(long, value_enum, default_value = "both")]
        contingency: Which,
        /// Worker threads (default: the machine's cores).
        #[arg(long, value_parser = count, allow_hyphen_values = true)]
        jobs: Option<u64>,
        /// The output directory (re-running with it skips finished trials; one of
        /// another configuration is an error).
        #[arg(long)]
        out: PathBuf,
        /// A TOML configuration (see `slag config`); defaults otherwise.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Forbid the planner to push.
        #[arg(long)]
        no_push: bool,
    },
    /// Print the default configuration as TOML, every key commented; with
    /// --config, that file's configuration (checked, and merged over the
    /// defaults), without running anything.
    Config {
        /// A TOML configuration to check and print in full.
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

/// A seed: a whole number from 0 to `u64::MAX`.
fn whole_number(text: &str) -> Result<u64, String> {
    text.trim()
        .parse()
        .map_err(|_| format!("need a whole number from 0 to {}, got `{text}`", u64::MAX))
}

/// A count (trials, jobs): a whole number from 1.
fn count(text: &str) -> Result<u64, String> {
    match text.trim().parse::<u64>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("need a whole number of at least 1, got `{text}`")),
    }
}

/// Writes a line to standard output: an error, not a panic, when it cannot
/// be written (a full disk); a reader that has gone away (`slag trial |
/// head`) ends the program quietly, see [`main`].
macro_rules! say {
    ($($arg:tt)*) => {
        writeln!(std::io::stdout(), $($arg)*).context("cannot write to standard output")?
    };
}

/// Checks before a trial runs that `path` (an output file of `flag`) can be
/// written where it names: not a directory, in a directory that exists, a
/// file that can be opened for writing (one that did not exist is removed
/// again). Returns the path as it will be written, for comparison.
fn check_output_path(flag: &str, path: &Path) -> Result<PathBuf> {
    if path.is_dir() {
        anyhow::bail!("{flag} {}: is a directory", path.display());
    }
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !parent.is_dir() {
        anyhow::bail!(
            "{flag} {}: the directory {} does not exist",
            path.display(),
            parent.display()
        );
    }
    let existed = path.exists();
    std::fs::OpenOptions::new()
        .append(true)
        .create(true)
        .open(path)
        .with_context(|| format!("{flag} {}: cannot be written", path.display()))?;
    if !existed {
        // (It is written after the trial; a leftover empty file is harmless.)
        let _ = std::fs::remove_file(path);
    }
    let name = path.file_name().unwrap_or_default();
    Ok(std::fs::canonicalize(parent)
        .unwrap_or_else(|_| parent.to_path_buf())
        .join(name))
}

/// Checks every output of a trial (see [`check_output_path`]) and that no
/// two name the same file (the later would overwrite the earlier).
fn check_outputs(outputs: &[(&str, Option<&PathBuf>)]) -> Result<()> {
    let mut seen: Vec<(&str, PathBuf)> = Vec::new();
    for &(flag, path) in outputs {
        let Some(path) = path else { continue };
        let resolved = check_output_path(flag, path)?;
        if let Some((other, _)) = seen.iter().find(|(_, p)| *p == resolved) {
            anyhow::bail!(
                "{other} and {flag} name the same file {}: give each output its own",
                path.display()
            );
        }
        seen.push((flag, resolved));
    }
    Ok(())
}

/// Whether a trial figure's file name asks for PNG (`.png`) rather than SVG
/// (`.svg`); any other name is an error naming the flag.
fn figure_is_png(path: &Path) -> Result<bool> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("png") => Ok(true),
        Some(e) if e.eq_ignore_ascii_case("svg") => Ok(false),
        _ => anyhow::bail!(
            "--figure {}: the name must end in .svg or .png",
            path.display()
        ),
    }
}

fn load(path: Option<&PathBuf>, no_push: bool) -> Result<TrialConfig> {
    let mut config = match path {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read {}", p.display()))?;
            TrialConfig::from_toml_str(&text).with_context(|| format!("in {}", p.display()))?
        }
        None => TrialConfig::default(),
    };
    if no_push {
        config.planner.model.pushing = false;
    }
    Ok(config)
}

/// How a trial ended: its termination, and for a failure that ended
/// `goal_reached` that only the belief reached it (`Θ ≥ ω` with the tip
/// off the corner).
fn termination_text(s: &TrialSummary) -> String {
    match s.termination {
        Termination::GoalReached if !s.success => "goal_reached in belief only".into(),
        t => t.to_string(),
    }
}

fn summary_line(s: &TrialSummary) -> String {
    // (The robot's models hold the target fixed: say when it was not.)
    let moved = if s.target_moved_m >= 0.005 || s.target_turned_rad.abs() >= 0.02 {
        format!(
            ", target pushed {:.1} cm and turned {:.2} rad",
            100.0 * s.target_moved_m,
            s.target_turned_rad
        )
    } else {
        String::new()
    };
    let moved = match s.relocalisations {
        0 => moved,
        n => format!("{moved}, re-localised {n}×"),
    };
    format!(
        "{} seed {}: final error {:.2} cm ({}), {} filter updates, {} re-plans, {} pushes{moved}, {}, {:.1} s (filter {:.1}, plan {:.1}, physics {:.1})",
        s.contingency,
        s.seed,
        100.0 * s.final_error_m,
        if s.success { "success" } else { "failure" },
        s.filter_updates,
        s.replans,
        s.pushes,
        termination_text(s),
        s.wall.total_s,
        s.wall.filtering_s,
        s.wall.planning_s,
        s.wall.physics_s
    )
}

/// A progress bar on stderr with each finished trial's line printed above
/// it (the bar is hidden while a line is printed, so lines never mix with
/// it; without a terminal only the lines appear).
struct Bar(ProgressBar, std::sync::atomic::AtomicUsize);
impl Progress for Bar {
    fn trial_done(&self, summary: &TrialSummary, cached: bool) {
        if cached {
            self.1.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        let tag = if cached { " (finished earlier)" } else { "" };
        // (A progress line that cannot be written is dropped.)
        self.0.suspend(|| {
            let _ = writeln!(std::io::stderr(), "{}{tag}", summary_line(summary));
        });
        self.0.inc(1);
    }

    fn note(&self, message: &str) {
        self.0.suspend(|| {
            let _ = writeln!(std::io::stderr(), "note: {message}");
        });
    }
}

fn progress_bar(total: u64) -> ProgressBar {
    let bar = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40.cyan/blue}] {pos}/{len} trials, eta {eta}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    // Redraw twice a second so the clock runs between trials (a no-op
    // without a terminal).
    bar.enable_steady_tick(std::time::Duration::from_millis(500));
    bar
}

/// A plan's line: its hypothesis, cost, solve and how it ended.
fn plan_line(p: &PlanRecord) -> String {
    let h: &[f64] = p.samples.first().map_or(&[], Vec::as_slice);
    format!(
        "plan {:2} after update {:3}: hypothesis s={:+.3} dx={:+.3} dy={:+.3} dθ={:+.3}, J = {:.3}, SQP {:?} in {} iterations, {} after {} steps",
        p.index,
        p.after_update,
        h.get(2).copied().unwrap_or(f64::NAN),
        h.get(3).copied().unwrap_or(f64::NAN),
        h.get(4).copied().unwrap_or(f64::NAN),
        h.get(5).copied().unwrap_or(f64::NAN),
        p.cost,
        p.status,
        p.iterations,
        p.end
            .map_or("still running at the trial's end".to_string(), |e| format!(
                "ended {e}"
            )),
        p.steps_executed
    )
}

/// A trial's sink that prints each plan's line as the plan ends (and each
/// re-localisation), passing everything on to the MCAP log if there is one.
struct Printer<'a> {
    log: Option<report::LiveLog<'a>>,
    /// The last filter update seen.
    update: usize,
    /// Plans printed.
    printed: usize,
    /// The first line that could not be written.
    error: Option<anyhow::Error>,
    /// Whether the lines go to standard error (standard output holds JSON).
    to_stderr: bool,
}

impl Printer<'_> {
    fn print(&mut self, line: &str) {
        if self.error.is_some() {
            return;
        }
        if let Err(e) = write_line(self.to_stderr, line) {
            self.error = Some(e);
        }
    }
}

/// Writes `line` to standard error (`to_stderr`) or standard output.
fn write_line(to_stderr: bool, line: &str) -> Result<()> {
    if to_stderr {
        writeln!(std::io::stderr(), "{line}").context("cannot write to standard error")
    } else {
        writeln!(std::io::stdout(), "{line}").context("cannot write to standard output")
    }
}

impl TrialSink for Printer<'_> {
    fn on_start(&mut self, scene: &TrueScene, line: &FrontLine) {
        if let Some(log) = self.log.as_mut() {
            log.on_start(scene, line);
        }
    }

    fn on_update(&mut self, record: &UpdateRecord) {
        self.update = record.update;
        if let Some(log) = self.log.as_mut() {
            log.on_update(record);
        }
    }

    fn on_plan(&mut self, record: &PlanRecord) {
        self.print(&plan_line(record));
        self.printed += 1;
        if let Some(log) = self.log.as_mut() {
            log.on_plan(record);
        }
    }

    fn on_relocalise(&mut self, line: &FrontLine) {
        self.print(&format!(
            "re-localised after update {:3}: the target left its line; its face refitted at ({:+.3}, {:+.3}) m, {:+.3} rad",
            self.update, line.origin.x, line.origin.y, line.angle_rad
        ));
        if let Some(log) = self.log.as_mut() {
            log.on_relocalise(line);
        }
    }
}

/// Draws the trial into `path` (PNG if `png`, else SVG).
fn write_trial_figure(
    config: &TrialConfig,
    result: &TrialResult,
    path: &Path,
    png: bool,
) -> Result<()> {
    let svg = report::trial_figure_svg(config, result)?;
    if png {
        let bytes = report::svg_to_png(&svg, 2.0, path)?;
        std::fs::write(path, bytes).with_context(|| format!("cannot write {}", path.display()))?;
    } else {
        report::write_svg_png(&svg, path, None)?;
    }
    Ok(())
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Trial {
            contingency,
            seed,
            config,
            no_push,
            json,
            log,
            figure,
        } => {
            let config = load(config.as_ref(), no_push)?;
            // `--json -`: the JSON alone on standard output.
            let json_to_stdout = json.as_deref() == Some(Path::new("-"));
            let tell = |line: &str| write_line(json_to_stdout, line);
            // Output paths are checked before the trial runs, not after.
            let figure_png = figure.as_deref().map(figure_is_png).transpose()?;
            check_outputs(&[
                ("--json", json.as_ref().filter(|_| !json_to_stdout)),
                ("--log", log.as_ref()),
                ("--figure", figure.as_ref()),
            ])?;
            let mut printer = Printer {
                log: log
                    .as_ref()
                    .map(|path| report::LiveLog::create(path, &config))
                    .transpose()?,
                update: 0,
                printed: 0,
                error: None,
                to_stderr: json_to_stdout,
            };
            let result = run_trial_observed(&config, contingency.into(), seed, &mut printer)?;
            if let Some(e) = printer.error.take() {
                return Err(e);
            }
            // (Plans the trial ended inside were not streamed.)
            for p in result.plans.iter().skip(printer.printed) {
                tell(&plan_line(p))?;
            }
            tell(&summary_line(&result.summary))?;
            // Every output is attempted; the failures are reported together.
            let mut failures: Vec<anyhow::Error> = Vec::new();
            if let Some(path) = &json {
                let written = serde_json::to_string(&result)
                    .map_err(anyhow::Error::from)
                    .and_then(|text| {
                        if json_to_stdout {
                            writeln!(std::io::stdout(), "{text}")
                                .context("cannot write to standard output")
                        } else {
                            std::fs::write(path, text)
                                .with_context(|| format!("cannot write {}", path.display()))
                        }
                    });
                match written {
                    Ok(()) if json_to_stdout => {}
                    Ok(()) => tell(&format!("json: {}", path.display()))?,
                    Err(e) => failures.push(e),
                }
            }
            if let (Some(path), Some(live)) = (&log, printer.log) {
                match live.finish(&result.summary) {
                    Ok(()) => tell(&format!("log: {}", path.display()))?,
                    Err(e) => failures.push(e.into()),
                }
            }
            if let (Some(path), Some(png)) = (&figure, figure_png) {
                match write_trial_figure(&config, &result, path, png) {
                    Ok(()) => tell(&format!("figure: {}", path.display()))?,
                    Err(e) => failures.push(e),
                }
            }
            if !failures.is_empty() {
                let all: Vec<String> = failures.iter().map(|e| format!("{e:#}")).collect();
                anyhow::bail!("{}", all.join("; "));
            }
        }
        Command::Experiment {
            trials,
            first_seed,
            contingency,
            jobs,
            out,
            config,
            no_push,
        } => {
            let config = load(config.as_ref(), no_push)?;
            let contingencies = match contingency {
                Which::Easy => vec![Contingency::Easy],
                Which::Hard => vec![Contingency::Hard],
                Which::Both => vec![Contingency::Easy, Contingency::Hard],
            };
            let jobs = match jobs {
                Some(n) => usize::try_from(n).unwrap_or(usize::MAX),
                None => std::thread::available_parallelism().map_or(1, |n| n.get()),
            };
            let started = std::time::Instant::now();
            let plan = ExperimentPlan {
                config: config.clone(),
                contingencies,
                trials,
                first_seed,
                jobs,
                out: out.clone(),
            };
            let bar = progress_bar((plan.contingencies.len() as u64).saturating_mul(trials));
            let progress = Bar(bar.clone(), Default::default());
            let outcome = run_experiment(&plan, &progress);
            bar.finish_and_clear();
            let earlier = progress.1.into_inner();
            let all = outcome?;
            let summary = summarise(&config, &all, &out)?;
            report::write_experiment_figure(&out, &all)?;
            if !config.planner.model.pushing {
                say!("{PUSHING_DISABLED}");
            }
            for (name, c) in &summary.contingencies {
                say!("{}", c.line(name));
            }
            say!("the paper's claims:");
            for claim in &summary.paper_claims {
                say!("  {}", claim.line());
            }
            let earlier = match earlier {
                0 => String::new(),
                n => format!(
                    " ({n} finished earlier, {} run now)",
                    all.len().saturating_sub(n)
                ),
            };
            say!(
                "{} trials{earlier} in {:.1} s; results and figure3.svg/png in {}",
                all.len(),
                started.elapsed().as_secs_f64(),
                out.display()
            );
            // (The summary is of this run's seeds; say if the directory
            // holds others, from an earlier, larger run.)
            let kept = std::fs::read_dir(out.join("trials")).map_or(0, |d| {
                d.filter_map(|e| e.ok())
                    .filter(|e| e.path().extension().is_some_and(|x| x == "json"))
                    .count()
            });
            if kept > all.len() {
                say!(
                    "note: {} also holds {} finished trials of other seeds or contingencies, not in this summary",
                    out.display(),
                    kept - all.len()
                );
            }
        }
        Command::Config { config } => {
            let text = report::commented_toml(&load(config.as_ref(), false)?)?;
            write!(std::io::stdout(), "{text}").context("cannot write to standard output")?;
        }
    }
    std::io::stdout()
        .flush()
        .context("cannot write to standard output")
}

/// Whether `e` is a write to a pipe whose reader has gone away.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        // The reader stopped reading (`slag trial | head`): nothing is
        // wrong with the run, and there is no one left to tell.
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            // (Nowhere to report a failure to write this.)
            let _ = writeln!(std::io::stderr(), "error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
