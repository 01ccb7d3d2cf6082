//! Foxglove's well-known message types as JSON, and JSON schemas for them.
//!
//! Foxglove reads a channel with message encoding `json` and schema
//! encoding `jsonschema` by the schema's *name* (`foxglove.SceneUpdate`,
//! ...); the schema text only describes the fields for its message-path
//! completion. The schemas here are written for the fields this crate
//! emits, following Foxglove's published message definitions: times are
//! `{sec, nsec}`, every array of a `SceneEntity` is present (empty when
//! unused), enums are integers.
//!
//! The table is the `z = 0` plane of Foxglove's 3-D scene: world `x` to the
//! right, `y` away from the robot, `z` up.

use nalgebra::{Isometry2, Point2};
use serde_json::{Value, json};

/// Nanoseconds since the start for `time_s` seconds of simulated time
/// (negative and non-finite times clamp to 0).
pub fn nanos(time_s: f64) -> u64 {
    if time_s.is_finite() && time_s > 0.0 {
        (time_s * 1e9).round() as u64
    } else {
        0
    }
}

/// A `foxglove.Time` for `time_s` seconds.
pub fn time(time_s: f64) -> Value {
    let ns = nanos(time_s);
    json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000})
}

/// An RGBA colour, components in `[0, 1]`.
pub type Rgba = [f64; 4];

/// A `foxglove.Color`.
pub fn color(c: Rgba) -> Value {
    json!({"r": c[0], "g": c[1], "b": c[2], "a": c[3]})
}

/// `v` rounded to 10 µm (1e-5 of a metre or radian): the log's lengths
/// and angles, far below the laser's 1 cm noise, in short JSON numbers.
pub fn round5(v: f64) -> f64 {
    (v * 1e5).round() / 1e5
}

/// A `foxglove.Vector3` / `foxglove.Point3` (rounded by [`round5`]).
pub fn vec3(x: f64, y: f64, z: f64) -> Value {
    json!({"x": round5(x), "y": round5(y), "z": round5(z)})
}

/// A `foxglove.Quaternion` for a rotation by `yaw_rad` about `z`.
pub fn yaw(yaw_rad: f64) -> Value {
    let h = 0.5 * yaw_rad;
    json!({"x": 0.0, "y": 0.0, "z": h.sin(), "w": h.cos()})
}

/// A `foxglove.Pose` at `(x, y, z)` turned by `yaw_rad` about `z`.
pub fn pose(x: f64, y: f64, z: f64, yaw_rad: f64) -> Value {
    json!({"position": vec3(x, y, z), "orientation": yaw(yaw_rad)})
}

/// The pose of a planar frame, lifted to height `z`.
pub fn pose_of(frame: &Isometry2<f64>, z: f64) -> Value {
    let t = frame.translation.vector;
    pose(t.x, t.y, z, frame.rotation.angle())
}

/// A `foxglove.CubePrimitive`: a box of `size` (m) centred at the planar
/// frame `centre`, standing on the table with height `height_m`.
pub fn cube(centre: &Isometry2<f64>, size: [f64; 2], height_m: f64, c: Rgba) -> Value {
    json!({
        "pose": pose_of(centre, 0.5 * height_m),
        "size": vec3(size[0], size[1], height_m),
        "color": color(c),
    })
}

/// A `foxglove.SpherePrimitive` of diameter `diameter_m` at `p`, height `z`.
pub fn sphere(p: &Point2<f64>, z: f64, diameter_m: f64, c: Rgba) -> Value {
    json!({
        "pose": pose(p.x, p.y, z, 0.0),
        "size": vec3(diameter_m, diameter_m, diameter_m),
        "color": color(c),
    })
}

/// How a `foxglove.LinePrimitive` joins its points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LineType {
    /// Consecutive points joined (`LINE_STRIP`).
    Strip = 0,
    /// A strip closed back to the first point (`LINE_LOOP`).
    Loop = 1,
    /// Point pairs as separate segments (`LINE_LIST`).
    List = 2,
}

/// A `foxglove.LinePrimitive` through `points` at height `z`, `thickness_m`
/// wide.
pub fn line(kind: LineType, points: &[Point2<f64>], z: f64, thickness_m: f64, c: Rgba) -> Value {
    let points: Vec<Value> = points.iter().map(|p| vec3(p.x, p.y, z)).collect();
    json!({
        "type": kind as u8,
        "pose": pose(0.0, 0.0, 0.0, 0.0),
        "thickness": thickness_m,
        "scale_invariant": false,
        "points": points,
        "color": color(c),
        "colors": [],
        "indices": [],
    })
}

/// A `foxglove.TextPrimitive`: a billboard label at `p`, height `z`.
pub fn text(p: &Point2<f64>, z: f64, label: &str, c: Rgba) -> Value {
    json!({
        "pose": pose(p.x, p.y, z, 0.0),
        "billboard": true,
        "font_size": 14.0,
        "scale_invariant": true,
        "color": color(c),
        "text": label,
    })
}

/// The primitives of one `foxglove.SceneEntity`.
#[derive(Clone, Debug, Default)]
pub struct Primitives {
    /// Cube primitives.
    pub cubes: Vec<Value>,
    /// Sphere primitives.
    pub spheres: Vec<Value>,
    /// Line primitives.
    pub lines: Vec<Value>,
    /// Text primitives.
    pub texts: Vec<Value>,
}

/// A `foxglove.SceneEntity` `id` in `frame_id` at `time_s`, with string
/// `metadata`.
pub fn entity(
    id: &str,
    frame_id: &str,
    time_s: f64,
    primitives: Primitives,
    metadata: &[(&str, String)],
) -> Value {
    let metadata: Vec<Value> = metadata
        .iter()
        .map(|(k, v)| json!({"key": k, "value": v}))
        .collect();
    json!({
        "timestamp": time(time_s),
        "frame_id": frame_id,
        "id": id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": false,
        "metadata": metadata,
        "arrows": [],
        "cubes": primitives.cubes,
        "spheres": primitives.spheres,
        "cylinders": [],
        "lines": primitives.lines,
        "triangles": [],
        "texts": primitives.texts,
        "models": [],
    })
}

/// A `foxglove.SceneUpdate` that first deletes every entity of its topic
/// older than `time_s`, then shows `entities`: each message is the whole
/// scene of its topic.
pub fn scene_update(time_s: f64, entities: Vec<Value>) -> Value {
    json!({
        "deletions": [{"timestamp": time(time_s), "type": 1, "id": ""}],
        "entities": entities,
    })
}

/// A `foxglove.FrameTransform`: `child` in `parent` (planar, `z = 0`).
pub fn frame_transform(
    time_s: f64,
    parent: &str,
    child: &str,
    parent_from_child: &Isometry2<f64>,
) -> Value {
    let t = parent_from_child.translation.vector;
    json!({
        "timestamp": time(time_s),
        "parent_frame_id": parent,
        "child_frame_id": child,
        "translation": vec3(t.x, t.y, 0.0),
        "rotation": yaw(parent_from_child.rotation.angle()),
    })
}

/// A `foxglove.LaserScan` in `frame_id`, bearings counter-clockwise from
/// the frame's `x` axis, evenly spaced from `start_angle` to `end_angle`.
pub fn laser_scan(
    time_s: f64,
    frame_id: &str,
    start_angle: f64,
    end_angle: f64,
    ranges: &[f64],
) -> Value {
    json!({
        "timestamp": time(time_s),
        "frame_id": frame_id,
        "pose": pose(0.0, 0.0, 0.0, 0.0),
        "start_angle": start_angle,
        "end_angle": end_angle,
        "ranges": ranges.iter().map(|r| round5(*r)).collect::<Vec<_>>(),
        "intensities": [],
    })
}

// --- JSON schemas -----------------------------------------------------------

fn number() -> Value {
    json!({"type": "number"})
}

fn object(title: &str, properties: Value) -> Value {
    json!({"title": title, "type": "object", "properties": properties})
}

fn array_of(items: Value) -> Value {
    json!({"type": "array", "items": items})
}

fn time_schema() -> Value {
    json!({
        "title": "time", "type": "object",
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
        }
    })
}

fn vec3_schema(title: &str) -> Value {
    object(title, json!({"x": number(), "y": number(), "z": number()}))
}

fn quaternion_schema() -> Value {
    object(
        "foxglove.Quaternion",
        json!({"x": number(), "y": number(), "z": number(), "w": number()}),
    )
}

fn pose_schema() -> Value {
    object(
        "foxglove.Pose",
        json!({"position": vec3_schema("foxglove.Vector3"), "orientation": quaternion_schema()}),
    )
}

fn color_schema() -> Value {
    object(
        "foxglove.Color",
        json!({"r": number(), "g": number(), "b": number(), "a": number()}),
    )
}

fn entity_schema() -> Value {
    let shaped = |title: &str| {
        object(
            title,
            json!({"pose": pose_schema(), "size": vec3_schema("foxglove.Vector3"), "color": color_schema()}),
        )
    };
    let line = object(
        "foxglove.LinePrimitive",
        json!({
            "type": {"title": "foxglove.LineType", "type": "integer", "enum": [0, 1, 2]},
            "pose": pose_schema(),
            "thickness": number(),
            "scale_invariant": {"type": "boolean"},
            "points": array_of(vec3_schema("foxglove.Point3")),
            "color": color_schema(),
            "colors": array_of(color_schema()),
            "indices": array_of(json!({"type": "integer", "minimum": 0})),
        }),
    );
    let text = object(
        "foxglove.TextPrimitive",
        json!({
            "pose": pose_schema(),
            "billboard": {"type": "boolean"},
            "font_size": number(),
            "scale_invariant": {"type": "boolean"},
            "color": color_schema(),
            "text": {"type": "string"},
        }),
    );
    let unused = || array_of(json!({"type": "object"}));
    object(
        "foxglove.SceneEntity",
        json!({
            "timestamp": time_schema(),
            "frame_id": {"type": "string"},
            "id": {"type": "string"},
            "lifetime": time_schema(),
            "frame_locked": {"type": "boolean"},
            "metadata": array_of(object(
                "foxglove.KeyValuePair",
                json!({"key": {"type": "string"}, "value": {"type": "string"}}),
            )),
            "arrows": unused(),
            "cubes": array_of(shaped("foxglove.CubePrimitive")),
            "spheres": array_of(shaped("foxglove.SpherePrimitive")),
            "cylinders": unused(),
            "lines": array_of(line),
            "triangles": unused(),
            "texts": array_of(text),
            "models": unused(),
        }),
    )
}

/// The JSON schema of `foxglove.SceneUpdate` (the fields emitted here).
pub fn scene_update_schema() -> Value {
    let deletion = object(
        "foxglove.SceneEntityDeletion",
        json!({
            "timestamp": time_schema(),
            "type": {"title": "foxglove.SceneEntityDeletionType", "type": "integer", "enum": [0, 1]},
            "id": {"type": "string"},
        }),
    );
    object(
        "foxglove.SceneUpdate",
        json!({"deletions": array_of(deletion), "entities": array_of(entity_schema())}),
    )
}

/// The JSON schema of `foxglove.FrameTransform`.
pub fn frame_transform_schema() -> Value {
    object(
        "foxglove.FrameTransform",
        json!({
            "timestamp": time_schema(),
            "parent_frame_id": {"type": "string"},
            "child_frame_id": {"type": "string"},
            "translation": vec3_schema("foxglove.Vector3"),
            "rotation": quaternion_schema(),
        }),
    )
}

/// The JSON schema of `foxglove.LaserScan`.
pub fn laser_scan_schema() -> Value {
    object(
        "foxglove.LaserScan",
        json!({
            "timestamp": time_schema(),
            "frame_id": {"type": "string"},
            "pose": pose_schema(),
            "start_angle": number(),
            "end_angle": number(),
            "ranges": array_of(number()),
            "intensities": array_of(number()),
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_splits_seconds_and_nanoseconds() {
        assert_eq!(time(1.25), json!({"sec": 1, "nsec": 250_000_000}));
        assert_eq!(nanos(-1.0), 0);
        assert_eq!(nanos(f64::NAN), 0);
    }

    #[test]
    fn yaw_quaternion_is_unit_and_turns_about_z() {
        let q = yaw(std::f64::consts::FRAC_PI_2);
        let (z, w) = (q["z"].as_f64(), q["w"].as_f64());
        let (z, w) = (z.unwrap_or(f64::NAN), w.unwrap_or(f64::NAN));
        assert!((z * z + w * w - 1.0).abs() < 1e-12);
        assert!((z - w).abs() < 1e-12, "a quarter turn: z = w = 1/√2");
    }

    #[test]
    fn every_scene_entity_array_is_present() {
        let e = entity("a", "world", 0.0, Primitives::default(), &[]);
        let schema = entity_schema();
        for key in schema["properties"].as_object().into_iter().flatten() {
            assert!(e.get(key.0).is_some(), "entity lacks {}", key.0);
        }
    }
}
