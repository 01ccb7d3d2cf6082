//! nalgebra ↔ glam at the rapier boundary: the crate's API speaks
//! nalgebra, rapier 0.36 and parry 0.31 speak glam. Every conversion of the
//! crate goes through these functions.

use nalgebra::{Isometry2, Point2, Vector2};
use rapier2d_f64::math::{Pose, Vector};

/// A nalgebra vector as rapier's.
pub(crate) fn to_rapier_vector(v: &Vector2<f64>) -> Vector {
    Vector::new(v.x, v.y)
}

/// A nalgebra point as rapier's (a position vector).
pub(crate) fn to_rapier_point(p: &Point2<f64>) -> Vector {
    Vector::new(p.x, p.y)
}

/// A rapier vector as nalgebra's.
pub(crate) fn from_rapier_vector(v: Vector) -> Vector2<f64> {
    Vector2::new(v.x, v.y)
}

/// A nalgebra isometry as a rapier pose.
pub(crate) fn to_rapier_pose(iso: &Isometry2<f64>) -> Pose {
    Pose::from(*iso)
}

/// A rapier pose as a nalgebra isometry.
pub(crate) fn from_rapier_pose(pose: &Pose) -> Isometry2<f64> {
    Isometry2::from(*pose)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pose_round_trips_and_agrees_on_points() {
        let iso = Isometry2::new(Vector2::new(0.3, -0.2), 0.7);
        let pose = to_rapier_pose(&iso);
        let back = from_rapier_pose(&pose);
        assert!((back.translation.vector - iso.translation.vector).norm() < 1e-15);
        assert!((back.rotation.angle() - 0.7).abs() < 1e-15);
        let p = Point2::new(0.1, 0.05);
        let via_rapier = from_rapier_vector(pose * to_rapier_point(&p));
        assert!((via_rapier - (iso * p).coords).norm() < 1e-15);
        assert_eq!(from_rapier_vector(to_rapier_vector(&p.coords)), p.coords);
    }
}
