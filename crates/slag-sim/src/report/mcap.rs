//! A trial as an MCAP log for Foxglove, stamped in simulated time.
//!
//! Channels (JSON messages, JSON schemas; frames `world`, `paddle`,
//! `laser`):
//!
//! | topic | schema | messages |
//! |---|---|---|
//! | `/tf` | `foxglove.FrameTransform` | 2 per filter update: `world → paddle` (the tip), `paddle → laser` (its `x` axis along the paddle) |
//! | `/scan` | `foxglove.LaserScan` | 1 per filter update, in `laser` |
//! | `/truth` | `foxglove.SceneUpdate` | 1 per filter update: the true boxes, the paddle, its path so far and where it pushed |
//! | `/estimate` | `foxglove.SceneUpdate` | 1 per filter update: the MAP boxes, the executed plan's hypothesis boxes, the marginal of `s` as bars along the target's front face |
//! | `/belief` | `slag.Belief` | 1 per filter update: `Θ`, the MAP, the hypothesis, the localisation error, the four marginals with their bin centres |
//! | `/plan` | `foxglove.SceneUpdate` | 1 per plan: the hypothesis's nominal tip path, its boxes, the other samples' target corners, the plan's cost and stop reasons as metadata |
//!
//! Two metadata records, `slag.config` (the configuration as TOML) first
//! and `slag.summary` (the trial summary as JSON) last.
//!
//! **Cut-off logs.** Messages go into uncompressed chunks of one message
//! each, and the file is flushed after every record, so a log whose writer
//! was interrupted holds every message written before the interruption in
//! complete chunks: Foxglove opens it (as an unindexed file) and mcap's
//! readers return its messages up to the cut, then report the truncation
//! (see `read_messages_lenient`). A finished log is indexed. Written live
//! ([`super::LiveLog`]), a log killed with its trial holds every update up
//! to the last one made, and every plan whose execution had ended.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::Path;

use nalgebra::{Isometry2, Point2, Vector2};
use serde_json::{Value, json};

use super::foxglove::{self as fg, LineType, Primitives, Rgba};
use super::view::TrialView;
use crate::contingency::TrueScene;
use crate::error::SimError;
use crate::geometry::PaddleGeometry;
use crate::robot::FrontLine;
use crate::trial::{PlanRecord, TrialConfig, TrialResult, TrialSummary, UpdateRecord};

/// Topic of the frame transforms.
pub const TOPIC_TF: &str = "/tf";
/// Topic of the laser scans.
pub const TOPIC_SCAN: &str = "/scan";
/// Topic of the true scene.
pub const TOPIC_TRUTH: &str = "/truth";
/// Topic of the estimated scene.
pub const TOPIC_ESTIMATE: &str = "/estimate";
/// Topic of the belief's summary.
pub const TOPIC_BELIEF: &str = "/belief";
/// Topic of the plans.
pub const TOPIC_PLAN: &str = "/plan";

/// Height at which the boxes are drawn (m): the scenario is planar.
const BOX_HEIGHT_M: f64 = 0.05;
const TARGET: Rgba = [0.20, 0.65, 0.30, 0.9];
const OCCLUDER: Rgba = [0.35, 0.45, 0.80, 0.9];
const PADDLE: Rgba = [0.15, 0.15, 0.15, 1.0];
const MAP: Rgba = [1.0, 0.55, 0.10, 0.35];
const HYPOTHESIS: Rgba = [0.85, 0.10, 0.10, 1.0];
const PATH: Rgba = [0.10, 0.10, 0.10, 1.0];
const PLAN: Rgba = [0.75, 0.20, 0.75, 1.0];

struct Channels {
    tf: u16,
    scan: u16,
    truth: u16,
    estimate: u16,
    belief: u16,
    plan: u16,
}

/// Writes a trial's log incrementally: [`TrialLog::log_update`] per filter
/// update, [`TrialLog::log_plan`] per plan, then [`TrialLog::finish`].
/// Every record is flushed to `W` as it is written.
pub struct TrialLog<'a, W: Write + Seek> {
    writer: mcap::Writer<W>,
    channels: Channels,
    view: TrialView<'a>,
    name: String,
    sequence: u32,
    centres: Vec<Vec<f64>>,
    path: Vec<Point2<f64>>,
    pushes: Vec<Point2<f64>>,
    /// The stamp of each update logged so far, by 0-based update.
    update_times: Vec<f64>,
}

fn mcap_error(name: &str) -> impl Fn(mcap::McapError) -> SimError + use<> {
    let name = name.to_string();
    move |e| SimError::Io {
        path: name.clone(),
        reason: format!("MCAP: {e}"),
    }
}

fn belief_schema() -> Value {
    let marginal = json!({
        "type": "object",
        "properties": {
            "centres": {"type": "array", "items": {"type": "number"}},
            "probabilities": {"type": "array", "items": {"type": "number"}}
        }
    });
    let coordinates = json!({
        "type": "object",
        "properties": {
            "s": {"type": "number"}, "dx": {"type": "number"},
            "dy": {"type": "number"}, "dtheta": {"type": "number"}
        }
    });
    json!({
        "title": "slag.Belief",
        "description": "The robot's histogram belief after one filter update",
        "type": "object",
        "properties": {
            "timestamp": {"type": "object", "properties": {
                "sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
            "update": {"type": "integer", "description": "1-based filter update"},
            "goal_probability": {"type": "number", "description": "Θ: belief mass within the goal radius"},
            "map_error_m": {"type": "number", "description": "MAP target corner to true corner (m)"},
            "map": coordinates,
            "hypothesis": coordinates,
            "marginals": {"type": "object", "properties": {
                "s": marginal, "dx": marginal, "dy": marginal, "dtheta": marginal}}
        }
    })
}

const COORDINATES: [&str; 4] = ["s", "dx", "dy", "dtheta"];

fn coordinates(w: &[f64; 4]) -> Value {
    let mut out = serde_json::Map::new();
    for (k, v) in COORDINATES.iter().zip(w) {
        out.insert((*k).to_string(), finite(*v));
    }
    Value::Object(out)
}

/// JSON has no NaN or infinity: those become `null`.
fn finite(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

impl<'a, W: Write + Seek> TrialLog<'a, W> {
    /// A log written to `w` (`name` names it in errors) of a trial running
    /// with `config` in `scene`, its belief's coordinates placed by the
    /// front face `line` (all known once the first scan is fitted, so the
    /// log can be written as the trial runs).
    pub fn new(
        w: W,
        name: String,
        config: &'a TrialConfig,
        scene: &TrueScene,
        line: &FrontLine,
    ) -> Result<Self, SimError> {
        let err = mcap_error(&name);
        let options = mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .chunk_size(None);
        let mut writer = options.create(w).map_err(&err)?;
        let schema = |writer: &mut mcap::Writer<W>, title: &str, schema: Value| {
            writer.add_schema(title, "jsonschema", schema.to_string().as_bytes())
        };
        let no_metadata = BTreeMap::new();
        let channel = |writer: &mut mcap::Writer<W>, topic: &str, title: &str, s: Value| {
            let id = schema(writer, title, s)?;
            writer.add_channel(id, topic, "json", &no_metadata)
        };
        let channels = Channels {
            tf: channel(
                &mut writer,
                TOPIC_TF,
                "foxglove.FrameTransform",
                fg::frame_transform_schema(),
            )
            .map_err(&err)?,
            scan: channel(
                &mut writer,
                TOPIC_SCAN,
                "foxglove.LaserScan",
                fg::laser_scan_schema(),
            )
            .map_err(&err)?,
            truth: channel(
                &mut writer,
                TOPIC_TRUTH,
                "foxglove.SceneUpdate",
                fg::scene_update_schema(),
            )
            .map_err(&err)?,
            estimate: channel(
                &mut writer,
                TOPIC_ESTIMATE,
                "foxglove.SceneUpdate",
                fg::scene_update_schema(),
            )
            .map_err(&err)?,
            belief: channel(&mut writer, TOPIC_BELIEF, "slag.Belief", belief_schema())
                .map_err(&err)?,
            plan: channel(
                &mut writer,
                TOPIC_PLAN,
                "foxglove.SceneUpdate",
                fg::scene_update_schema(),
            )
            .map_err(&err)?,
        };
        let grid = config.scenario.filter.grid.to_grid()?;
        let centres = (0..grid.dim())
            .map(|d| grid.axis_centres(d).map_err(SimError::from))
            .collect::<Result<Vec<_>, _>>()?;
        let mut log = Self {
            writer,
            channels,
            view: TrialView::of_scene(config, scene, line)?,
            name,
            sequence: 0,
            centres,
            path: Vec::new(),
            pushes: Vec::new(),
            update_times: Vec::new(),
        };
        let toml = config.to_toml_string()?;
        log.metadata("slag.config", [("toml".to_string(), toml)])?;
        Ok(log)
    }

    fn metadata(
        &mut self,
        name: &str,
        entries: impl IntoIterator<Item = (String, String)>,
    ) -> Result<(), SimError> {
        let record = mcap::records::Metadata {
            name: name.to_string(),
            metadata: entries.into_iter().collect(),
        };
        let err = mcap_error(&self.name);
        self.writer.write_metadata(&record).map_err(&err)?;
        self.writer.flush().map_err(&err)
    }

    fn send(&mut self, channel: u16, time_s: f64, message: &Value) -> Result<(), SimError> {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: fg::nanos(time_s),
            publish_time: fg::nanos(time_s),
        };
        self.sequence = self.sequence.wrapping_add(1);
        let err = mcap_error(&self.name);
        self.writer
            .write_to_known_channel(&header, message.to_string().as_bytes())
            .map_err(&err)?;
        // One message per chunk, on disk before the next is made.
        self.writer.flush().map_err(&err)
    }

    /// Logs one filter update: transforms, scan, true and estimated scene,
    /// belief (6 messages).
    pub fn log_update(&mut self, update: &UpdateRecord) -> Result<(), SimError> {
        let t = if update.time_s.is_finite() {
            update.time_s
        } else {
            0.0
        };
        self.update_times.push(t);
        let tip = TrialView::tip(update);
        self.path.push(tip);
        if update.pushing_occluder {
            self.pushes.push(tip);
        }

        let world_from_paddle = PaddleGeometry::world_from_paddle(&tip);
        let paddle_from_laser =
            self.view.laser.paddle_from_laser() * Isometry2::rotation(std::f64::consts::FRAC_PI_2);
        let tf = [
            fg::frame_transform(t, "world", "paddle", &world_from_paddle),
            fg::frame_transform(t, "paddle", "laser", &paddle_from_laser),
        ];
        for m in &tf {
            self.send(self.channels.tf, t, m)?;
        }

        let angles = self.view.laser.angles();
        let (first, last) = (
            angles.first().copied().unwrap_or(0.0),
            angles.last().copied().unwrap_or(0.0),
        );
        let scan = fg::laser_scan(t, "laser", first, last, &update.scan);
        self.send(self.channels.scan, t, &scan)?;

        let truth = self.truth_scene(update, t);
        self.send(self.channels.truth, t, &truth)?;
        let estimate = self.estimate_scene(update, t);
        self.send(self.channels.estimate, t, &estimate)?;

        let marginals: serde_json::Map<String, Value> = COORDINATES
            .iter()
            .enumerate()
            .map(|(d, k)| {
                // Probabilities to 1e-6, bin centres to 10 µm: short JSON.
                let p: Vec<f64> = update.marginals.get(d).map_or_else(Vec::new, |p| {
                    p.iter().map(|v| (v * 1e6).round() / 1e6).collect()
                });
                let c: Vec<f64> = self
                    .centres
                    .get(d)
                    .map_or_else(Vec::new, |c| c.iter().map(|v| fg::round5(*v)).collect());
                ((*k).to_string(), json!({"centres": c, "probabilities": p}))
            })
            .collect();
        let belief = json!({
            "timestamp": fg::time(t),
            "update": update.update,
            "goal_probability": finite(update.goal_probability),
            "map_error_m": finite(update.map_error_m),
            "map": coordinates(&update.map),
            "hypothesis": update.hypothesis.as_ref().map_or(Value::Null, coordinates),
            "marginals": marginals,
        });
        self.send(self.channels.belief, t, &belief)
    }

    fn box_cubes(&self, boxes: &super::view::BoxPair, target: Rgba, occluder: Rgba) -> Vec<Value> {
        let (ts, os) = (self.view.target_size(), self.view.occluder_size());
        vec![
            fg::cube(
                &boxes.target.world_from_centre(&ts),
                [ts.width_m, ts.depth_m],
                BOX_HEIGHT_M,
                target,
            ),
            fg::cube(
                &boxes.occluder.world_from_centre(&os),
                [os.width_m, os.depth_m],
                BOX_HEIGHT_M,
                occluder,
            ),
        ]
    }

    fn box_outlines(&self, boxes: &super::view::BoxPair, z: f64, c: Rgba) -> Vec<Value> {
        self.view
            .rectangles(boxes)
            .iter()
            .map(|r| fg::line(LineType::Loop, &r.corners(), z, 0.003, c))
            .collect()
    }

    fn truth_scene(&self, update: &UpdateRecord, t: f64) -> Value {
        let boxes = self.view.true_boxes(update);
        let boxes_entity = fg::entity(
            "boxes",
            "world",
            t,
            Primitives {
                cubes: self.box_cubes(&boxes, TARGET, OCCLUDER),
                ..Primitives::default()
            },
            &[],
        );
        let paddle = &self.view.paddle;
        let centre = Isometry2::new(paddle.centre_in_paddle(), 0.0);
        let paddle_entity = fg::entity(
            "paddle",
            "paddle",
            t,
            Primitives {
                cubes: vec![fg::cube(
                    &centre,
                    [paddle.width_m, paddle.length_m],
                    0.02,
                    PADDLE,
                )],
                ..Primitives::default()
            },
            &[],
        );
        let path_entity = fg::entity(
            "path",
            "world",
            t,
            Primitives {
                lines: vec![fg::line(LineType::Strip, &self.path, 0.001, 0.002, PATH)],
                spheres: self
                    .pushes
                    .iter()
                    .map(|p| fg::sphere(p, 0.01, 0.008, HYPOTHESIS))
                    .collect(),
                ..Primitives::default()
            },
            &[("pushes", self.pushes.len().to_string())],
        );
        fg::scene_update(t, vec![boxes_entity, paddle_entity, path_entity])
    }

    fn estimate_scene(&self, update: &UpdateRecord, t: f64) -> Value {
        let map = self.view.boxes_at(&update.map);
        let mut entities = vec![fg::entity(
            "map",
            "world",
            t,
            Primitives {
                cubes: self.box_cubes(&map, MAP, MAP),
                spheres: vec![fg::sphere(&map.target.corner, BOX_HEIGHT_M, 0.01, MAP)],
                ..Primitives::default()
            },
            &[("map_error_m", format!("{:.4}", update.map_error_m))],
        )];
        if let Some(h) = &update.hypothesis {
            let boxes = self.view.boxes_at(h);
            entities.push(fg::entity(
                "hypothesis",
                "world",
                t,
                Primitives {
                    lines: self.box_outlines(&boxes, BOX_HEIGHT_M + 0.002, HYPOTHESIS),
                    ..Primitives::default()
                },
                &[],
            ));
        }
        // The marginal of s as bars in front of the target's face line.
        let line = self.view.geometry.line();
        let (Some(centres), Some(p)) = (self.centres.first(), update.marginals.first()) else {
            return fg::scene_update(t, entities);
        };
        let width = if centres.len() > 1 {
            0.8 * (centres[1] - centres[0]).abs()
        } else {
            0.01
        };
        let bars = centres
            .iter()
            .zip(p)
            .map(|(s, p)| {
                let at = line.point_at(*s) - 0.03 * line.normal();
                let frame = Isometry2::new(Vector2::new(at.x, at.y), line.angle_rad);
                fg::cube(&frame, [width, 0.004], (0.15 * p).max(1e-4), MAP)
            })
            .collect();
        entities.push(fg::entity(
            "marginal_s",
            "world",
            t,
            Primitives {
                cubes: bars,
                ..Primitives::default()
            },
            &[],
        ));
        fg::scene_update(t, entities)
    }

    /// Places later records' boxes on the refitted `line` (a
    /// re-localisation).
    pub fn relocalise(&mut self, line: &FrontLine) {
        self.view = self.view.on_line(line);
    }

    /// Logs a plan (1 message), stamped at the update after which it was
    /// made (which must have been logged; time 0 otherwise).
    pub fn log_plan(&mut self, plan: &PlanRecord) -> Result<(), SimError> {
        let t = self
            .update_times
            .get(plan.after_update.saturating_sub(1))
            .copied()
            .unwrap_or(0.0);
        let knots: Vec<Point2<f64>> = plan
            .nominal_tip_path
            .iter()
            .map(|p| Point2::new(p[0], p[1]))
            .collect();
        let mut primitives = Primitives {
            lines: vec![fg::line(LineType::Strip, &knots, 0.003, 0.003, PLAN)],
            spheres: knots
                .iter()
                .map(|p| fg::sphere(p, 0.003, 0.005, PLAN))
                .collect(),
            ..Primitives::default()
        };
        if let Some(h) = TrialView::plan_hypothesis(plan) {
            primitives
                .lines
                .extend(self.box_outlines(&self.view.boxes_at(&h), 0.004, PLAN));
        }
        for sample in plan.samples.iter().skip(1) {
            if let Some(w) = sample.get(sample.len().saturating_sub(4)..) {
                let corner = self.view.geometry.target_corner(w);
                primitives
                    .spheres
                    .push(fg::sphere(&corner, 0.004, 0.006, MAP));
            }
        }
        let metadata = [
            ("index", plan.index.to_string()),
            ("after_update", plan.after_update.to_string()),
            ("cost", format!("{:.4}", plan.cost)),
            ("sqp", format!("{:?}", plan.status)),
            ("iterations", plan.iterations.to_string()),
            ("end", format!("{:?}", plan.end)),
            ("steps_executed", plan.steps_executed.to_string()),
        ];
        let entity = fg::entity("plan", "world", t, primitives, &metadata);
        let message = fg::scene_update(t, vec![entity]);
        self.send(self.channels.plan, t, &message)
    }

    /// Writes the summary metadata, then the summary section and the footer
    /// (the index that makes the finished file seekable).
    pub fn finish(mut self, summary: &TrialSummary) -> Result<(), SimError> {
        let json = serde_json::to_string(summary).map_err(|e| SimError::Io {
            path: self.name.clone(),
            reason: e.to_string(),
        })?;
        self.metadata("slag.summary", [("json".to_string(), json)])?;
        let err = mcap_error(&self.name);
        self.writer.finish().map_err(&err)?;
        Ok(())
    }
}

/// Writes `result` (ran with `config`) to `w` as an MCAP log, in the order
/// a live log ([`super::LiveLog`]) writes it as the trial runs: every
/// update, each plan after the last update it executed (when its record
/// became final), that is before the next plan's first update.
pub fn write_trial_log<W: Write + Seek>(
    w: W,
    name: &str,
    config: &TrialConfig,
    result: &TrialResult,
) -> Result<(), SimError> {
    let mut log = TrialLog::new(w, name.to_string(), config, &result.scene, &result.line)?;
    // Plan k's execution ended where plan k + 1 was made.
    let ends: Vec<usize> = result
        .plans
        .iter()
        .skip(1)
        .map(|p| p.after_update)
        .chain(std::iter::once(result.trace.len()))
        .collect();
    let mut plans = result.plans.iter().zip(ends).peekable();
    let mut relocalisations = result.relocalisations.iter().peekable();
    for (i, update) in result.trace.iter().enumerate() {
        while let Some(r) = relocalisations.next_if(|r| r.after_update < update.update) {
            log.relocalise(&r.line);
        }
        log.log_update(update)?;
        while let Some((plan, _)) = plans.next_if(|(_, end)| *end <= i + 1) {
            log.log_plan(plan)?;
        }
    }
    for (plan, _) in plans {
        log.log_plan(plan)?;
    }
    log.finish(&result.summary)
}

/// Writes `result` (ran with `config`) to the file `path` as an MCAP log
/// (see the module docs for its channels).
pub fn write_trial_mcap(
    path: &Path,
    config: &TrialConfig,
    result: &TrialResult,
) -> Result<(), SimError> {
    let name = path.display().to_string();
    let file = File::create(path).map_err(|e| SimError::Io {
        path: name.clone(),
        reason: e.to_string(),
    })?;
    write_trial_log(BufWriter::new(file), &name, config, result)
}

/// One message read back from an MCAP file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LoggedMessage {
    /// Its channel's topic.
    pub topic: String,
    /// Its log time (ns of simulated time).
    pub log_time_ns: u64,
    /// Its payload (JSON text for a trial log).
    pub data: Vec<u8>,
}

/// What [`read_messages_lenient`] recovers from a possibly damaged file.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LenientRead {
    /// The messages before the first damaged or missing record, in order.
    pub messages: Vec<LoggedMessage>,
    /// The reader's complaint about the rest (`None` for an intact file).
    pub error: Option<String>,
}

/// The messages of an MCAP file read linearly up to the first damaged or
/// missing record: a log cut off mid-write yields every message before
/// the cut (its chunks hold one message each).
pub fn read_messages_lenient(bytes: &[u8]) -> LenientRead {
    let options = mcap::read::Options::IgnoreEndMagic.into();
    let mut out = LenientRead::default();
    let stream = match mcap::MessageStream::new_with_options(bytes, options) {
        Ok(s) => s,
        Err(e) => {
            out.error = Some(e.to_string());
            return out;
        }
    };
    for message in stream {
        match message {
            Ok(m) => out.messages.push(LoggedMessage {
                topic: m.channel.topic.clone(),
                log_time_ns: m.log_time,
                data: m.data.into_owned(),
            }),
            Err(e) => {
                out.error = Some(e.to_string());
                break;
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Cursor;

    /// Writes `n` messages the way [`TrialLog`] does: one chunk each,
    /// flushed.
    fn log_of(n: usize) -> Vec<u8> {
        let options = mcap::WriteOptions::new().compression(None).chunk_size(None);
        let Ok(mut w) = options.create(Cursor::new(Vec::new())) else {
            panic!("cannot create");
        };
        let schema = w.add_schema("slag.Test", "jsonschema", b"{}");
        let channel = schema.and_then(|s| w.add_channel(s, "/t", "json", &BTreeMap::new()));
        let Ok(channel) = channel else {
            panic!("cannot add the channel");
        };
        for k in 0..n {
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: k as u32,
                log_time: k as u64,
                publish_time: k as u64,
            };
            let data = format!("{{\"k\": {k}}}");
            assert!(w.write_to_known_channel(&header, data.as_bytes()).is_ok());
            assert!(w.flush().is_ok());
        }
        assert!(w.finish().is_ok());
        w.into_inner().into_inner()
    }

    #[test]
    fn a_cut_log_yields_the_messages_before_the_cut() {
        let bytes = log_of(10);
        let all = read_messages_lenient(&bytes);
        assert_eq!(all.error, None);
        assert_eq!(all.messages.len(), 10);
        let half = read_messages_lenient(&bytes[..bytes.len() / 2]);
        assert!(half.error.is_some());
        assert!(!half.messages.is_empty() && half.messages.len() < 10);
        assert_eq!(half.messages[..], all.messages[..half.messages.len()]);
        let no_footer = read_messages_lenient(&bytes[..bytes.len() - 1]);
        assert_eq!(no_footer.messages.len(), 10);
    }

    #[test]
    fn garbage_is_an_error_not_a_panic() {
        let read = read_messages_lenient(b"not an mcap file");
        assert!(read.messages.is_empty() && read.error.is_some());
    }
}
