//! An oriented rectangle with closed-form queries: corners, containment,
//! ray distance (slab method) and separating-axis overlap.

use nalgebra::{Isometry2, Point2, Vector2};

/// An oriented rectangle: a centre frame and half extents along its axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rectangle {
    /// Pose of the rectangle's centre frame in the world; the rectangle is
    /// `[-half_extents.x, half_extents.x] × [-half_extents.y, half_extents.y]`
    /// in that frame.
    pub world_from_centre: Isometry2<f64>,
    /// Half the side lengths along the centre frame's `x` and `y` axes (m).
    pub half_extents: Vector2<f64>,
}

impl Rectangle {
    /// A rectangle from its centre frame and half extents.
    pub fn new(world_from_centre: Isometry2<f64>, half_extents: Vector2<f64>) -> Self {
        Self {
            world_from_centre,
            half_extents,
        }
    }

    /// The centre in world coordinates.
    pub fn centre(&self) -> Point2<f64> {
        Point2::from(self.world_from_centre.translation.vector)
    }

    /// The four corners in world coordinates, counter-clockwise starting at
    /// the corner with the most negative local coordinates.
    pub fn corners(&self) -> [Point2<f64>; 4] {
        let h = self.half_extents;
        [
            Point2::new(-h.x, -h.y),
            Point2::new(h.x, -h.y),
            Point2::new(h.x, h.y),
            Point2::new(-h.x, h.y),
        ]
        .map(|p| self.world_from_centre * p)
    }

    /// Whether `point` lies in the closed rectangle.
    pub fn contains_point(&self, point: &Point2<f64>) -> bool {
        let local = self.world_from_centre.inverse_transform_point(point);
        local.x.abs() <= self.half_extents.x && local.y.abs() <= self.half_extents.y
    }

    /// The distance along the ray from `origin` in direction `direction`
    /// (need not be unit length; the result is in units of its length) to the
    /// rectangle, or `None` if the ray misses it within `max_distance`.
    ///
    /// Slab method: intersect the parameter intervals in which the ray lies
    /// between each pair of parallel sides. A ray starting inside the
    /// (solid) rectangle has distance 0.
    pub fn ray_distance(
        &self,
        origin: &Point2<f64>,
        direction: &Vector2<f64>,
        max_distance: f64,
    ) -> Option<f64> {
        let o = self.world_from_centre.inverse_transform_point(origin);
        let d = self.world_from_centre.inverse_transform_vector(direction);
        let mut t_enter = f64::NEG_INFINITY;
        let mut t_exit = f64::INFINITY;
        for axis in 0..2 {
            let (o_i, d_i, h_i) = (o[axis], d[axis], self.half_extents[axis]);
            if d_i == 0.0 {
                if o_i.abs() > h_i {
                    return None;
                }
                continue;
            }
            let t1 = (-h_i - o_i) / d_i;
            let t2 = (h_i - o_i) / d_i;
            t_enter = t_enter.max(t1.min(t2));
            t_exit = t_exit.min(t1.max(t2));
        }
        let t = t_enter.max(0.0);
        (t <= t_exit && t <= max_distance).then_some(t)
    }

    /// Separating-axis overlap of two rectangles: the smallest, over the four
    /// edge normals, of how much their projections overlap (m).
    ///
    /// Positive: the interiors intersect (and this is how far one must move
    /// along the best axis to separate them). Zero: they touch. Negative:
    /// they are apart, by at least the magnitude.
    pub fn overlap_depth(&self, other: &Rectangle) -> f64 {
        let axes = [
            self.world_from_centre.rotation * Vector2::x(),
            self.world_from_centre.rotation * Vector2::y(),
            other.world_from_centre.rotation * Vector2::x(),
            other.world_from_centre.rotation * Vector2::y(),
        ];
        let between = other.centre() - self.centre();
        axes.iter()
            .map(|n| self.projected_radius(n) + other.projected_radius(n) - between.dot(n).abs())
            .fold(f64::INFINITY, f64::min)
    }

    /// Half the length of the rectangle's projection onto the unit `axis`.
    fn projected_radius(&self, axis: &Vector2<f64>) -> f64 {
        let u = self.world_from_centre.rotation * Vector2::x();
        let v = self.world_from_centre.rotation * Vector2::y();
        self.half_extents.x * u.dot(axis).abs() + self.half_extents.y * v.dot(axis).abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_4;

    fn unit_square_at(x: f64, y: f64, angle: f64) -> Rectangle {
        Rectangle::new(
            Isometry2::new(Vector2::new(x, y), angle),
            Vector2::new(0.5, 0.5),
        )
    }

    #[test]
    fn ray_hits_front_face_at_known_distance() {
        let r = unit_square_at(0.0, 2.0, 0.0);
        let t = r.ray_distance(&Point2::origin(), &Vector2::y(), 10.0);
        assert_eq!(t, Some(1.5));
    }

    #[test]
    fn ray_hits_rotated_square_at_its_corner() {
        // A square rotated by 45° presents a corner at distance 2 - sqrt(0.5).
        let r = unit_square_at(0.0, 2.0, FRAC_PI_4);
        let t = r.ray_distance(&Point2::origin(), &Vector2::y(), 10.0);
        let expected = 2.0 - 0.5_f64.sqrt();
        assert!(t.is_some_and(|t| (t - expected).abs() < 1e-12), "{t:?}");
    }

    #[test]
    fn ray_misses_behind_beside_and_beyond_range() {
        let r = unit_square_at(0.0, 2.0, 0.0);
        assert_eq!(
            r.ray_distance(&Point2::origin(), &-Vector2::y(), 10.0),
            None
        );
        assert_eq!(
            r.ray_distance(&Point2::new(0.6, 0.0), &Vector2::y(), 10.0),
            None
        );
        assert_eq!(r.ray_distance(&Point2::origin(), &Vector2::y(), 1.0), None);
    }

    #[test]
    fn ray_from_inside_has_zero_distance() {
        let r = unit_square_at(0.0, 0.0, 0.3);
        assert_eq!(
            r.ray_distance(&Point2::origin(), &Vector2::x(), 1.0),
            Some(0.0)
        );
    }

    #[test]
    fn overlap_depth_is_signed_gap() {
        let a = unit_square_at(0.0, 0.0, 0.0);
        assert!((a.overlap_depth(&unit_square_at(0.8, 0.0, 0.0)) - 0.2).abs() < 1e-12);
        assert!(a.overlap_depth(&unit_square_at(1.0, 0.0, 0.0)).abs() < 1e-12);
        assert!((a.overlap_depth(&unit_square_at(1.3, 0.0, 0.0)) + 0.3).abs() < 1e-12);
        // Diagonal neighbours that only look close on one axis are apart.
        assert!(a.overlap_depth(&unit_square_at(1.1, 1.1, FRAC_PI_4)) < 0.0);
    }

    #[test]
    fn corners_are_counter_clockwise() {
        let c = unit_square_at(1.0, 1.0, 0.0).corners();
        let area2: f64 = (0..4)
            .map(|i| {
                let (p, q) = (c[i], c[(i + 1) % 4]);
                p.x * q.y - q.x * p.y
            })
            .sum();
        assert!((area2 - 2.0).abs() < 1e-12);
    }
}
