//! Static check that no admissible placement brings a box near the paddle
//! or the laser at their start pose.
//!
//! For a fixed orientation, the union of a box over its whole translation
//! region and size range is exactly a convex polygon: the boxes are anchored
//! at a corner and grow away from it, so the largest box contains every
//! smaller one, and a convex shape swept over a convex translation region
//! covers the convex hull of its corners shifted to the region's corners.
//! The check is therefore exact in position and size; orientations are
//! sampled every [`ANGLE_STEP_RAD`] (a point 0.5 m from the pivot is
//! always within 4.4 mm of its position at the nearest sample). [`crate::sample_scene`] additionally checks
//! every drawn scene exactly against the paddle's start footprint.

use nalgebra::{Point2, Rotation2, Vector2};
use rapier2d_f64::math::{Pose, Vector};
use rapier2d_f64::parry::query;
use rapier2d_f64::parry::shape::{ConvexPolygon, Cuboid};
use rapier2d_f64::parry::transformation::convex_hull;

use super::{Interval, ScenarioConfig};
use crate::SimError;
use crate::geometry::Rectangle;

/// Orientation sampling step of the check (rad): 1°.
pub const ANGLE_STEP_RAD: f64 = std::f64::consts::PI / 180.0;

/// The region the paddle and the laser occupy at the start: the paddle's
/// footprint extended back to the laser's origin.
pub(crate) fn start_keep_out(config: &ScenarioConfig) -> Rectangle {
    let tip = config.geometry.paddle_tip_start_m;
    let back = config
        .geometry
        .paddle_length_m
        .max(config.laser.mount_offset_m);
    let half = Vector2::new(0.5 * config.geometry.paddle_width_m, 0.5 * back);
    Rectangle::new(
        nalgebra::Isometry2::new(Vector2::new(tip.x, tip.y - 0.5 * back), 0.0),
        half,
    )
}

/// Errors naming the placement region (`easy.target`, `easy.occluder`,
/// `hard.target`) some of whose boxes come closer than
/// `geometry.start_clearance_m` to [`start_keep_out`].
pub(crate) fn check_start_clearance(config: &ScenarioConfig) -> Result<(), SimError> {
    let keep_out = start_keep_out(config);
    let clearance = config.geometry.start_clearance_m;
    let geometry = &config.geometry;
    let (w, d) = (geometry.box_width_m.max, geometry.box_depth_m.max);
    let target_local = [(0.0, 0.0), (w, 0.0), (w, d), (0.0, d)].map(|(x, y)| Vector2::new(x, y));
    let occluder_local =
        [(-w, 0.0), (0.0, 0.0), (0.0, d), (-w, d)].map(|(x, y)| Vector2::new(x, y));

    let regions = [
        ("easy", &config.easy.target, Some(&config.easy.occluder)),
        ("hard", &config.hard.target, None),
    ];
    for (name, target, occluder) in regions {
        let anchors = region_corners(
            &geometry.nominal_target_corner_m,
            &target.offset_x_m,
            &target.offset_y_m,
        );
        for theta in angle_samples(&target.angle_rad) {
            let rotation = Rotation2::new(theta);
            let points = minkowski(&anchors, &target_local.map(|p| rotation * p));
            check_hull(&points, &keep_out, clearance, &format!("{name}.target"))?;
            match occluder {
                // Hard: the occluder's front-right corner is the target's
                // front-left corner, with the target's orientation.
                None => {
                    let points = minkowski(&anchors, &occluder_local.map(|p| rotation * p));
                    check_hull(&points, &keep_out, clearance, &format!("{name}.target"))?;
                }
                Some(occ) => {
                    let relative =
                        region_corners(&Point2::origin(), &occ.offset_x_m, &occ.offset_y_m)
                            .map(|p| rotation * p.coords);
                    let occ_anchors = minkowski(&anchors, &relative);
                    for delta in angle_samples(&occ.angle_rad) {
                        let occ_rotation = Rotation2::new(theta + delta);
                        let points =
                            minkowski(&occ_anchors, &occluder_local.map(|p| occ_rotation * p));
                        check_hull(&points, &keep_out, clearance, &format!("{name}.occluder"))?;
                    }
                }
            }
        }
    }
    Ok(())
}

/// The four corners of `centre + [x] × [y]`.
fn region_corners(centre: &Point2<f64>, x: &Interval, y: &Interval) -> [Point2<f64>; 4] {
    [
        (x.min, y.min),
        (x.max, y.min),
        (x.max, y.max),
        (x.min, y.max),
    ]
    .map(|(dx, dy)| centre + Vector2::new(dx, dy))
}

/// Every sum of a point and an offset.
fn minkowski(points: &[Point2<f64>], offsets: &[Vector2<f64>]) -> Vec<Point2<f64>> {
    points
        .iter()
        .flat_map(|p| offsets.iter().map(move |o| p + o))
        .collect()
}

/// Orientations spaced at most [`ANGLE_STEP_RAD`] apart covering `range`.
fn angle_samples(range: &Interval) -> Vec<f64> {
    let n = (range.width() / ANGLE_STEP_RAD).ceil() as usize + 1;
    range.linspace(n.max(2))
}

/// The distance from the convex hull of `points` to `keep_out` is at least
/// `clearance`, else an error naming `field`.
fn check_hull(
    points: &[Point2<f64>],
    keep_out: &Rectangle,
    clearance: f64,
    field: &str,
) -> Result<(), SimError> {
    let glam_points: Vec<Vector> = points.iter().map(|p| Vector::new(p.x, p.y)).collect();
    let hull = ConvexPolygon::from_convex_polyline(convex_hull(&glam_points));
    let distance = hull.and_then(|hull| {
        let centre = keep_out.centre();
        let keep_out_pose = Pose::translation(centre.x, centre.y);
        let keep_out_shape = Cuboid::new(Vector::new(
            keep_out.half_extents.x,
            keep_out.half_extents.y,
        ));
        query::distance(&Pose::IDENTITY, &hull, &keep_out_pose, &keep_out_shape)
            .ok()
            .map(|d| d.distance)
    });
    match distance {
        Some(distance) if distance >= clearance => Ok(()),
        Some(distance) => Err(SimError::invalid_config(
            field,
            format!(
                "a box placed in this region can {} the paddle or laser at their start pose \
                 (geometry.start_clearance_m = {}; both contingencies' regions are checked, \
                 whichever a run uses)",
                if distance > 0.0 {
                    format!("come within {} m of", super::number(distance))
                } else {
                    "overlap".to_string()
                },
                super::number(clearance)
            ),
        )),
        None => Err(SimError::invalid_config(
            field,
            "its boxes' clearance from the paddle cannot be computed: their corners are not \
             finite numbers or the region's boxes have no area (check geometry.box_width_m, \
             geometry.box_depth_m and this region's offsets)",
        )),
    }
}
