//! The exact (non-smooth) pushing model of the tracking filter's process
//! update: the paddle's front edge pushes the occluder's front face.
//!
//! **Model.** The paddle is a thin rectangle whose front edge (width
//! `geometry.paddle_width_m`, centred on the tip) leads. The occluder's
//! front face is the segment from its front-right corner `O` to
//! `O − W f₁` (`f₁` along the face to the right, `f₂` its normal into the
//! box; `W` = `filter.nominal_width_m`, the widths being unknown). When, at
//! the end of a transition, the front edge lies beyond the face line
//! (penetration `δ = (tip − O)·f₂ + (w_paddle/2)|f₂ₓ| > 0`, the deeper of
//! the edge's two corners), within the face's extent
//! (`(tip − O)·f₁ ∈ [−W − w_paddle/2, w_paddle/2]`), the paddle moved
//! into the face (`(tip_after − tip_before)·f₂ > 0`) and was not already
//! past the whole box (`δ` before the step below the nominal depth), the
//! occluder translates by `δ f₂`: its face ends at the paddle's edge (no
//! slip).
//!
//! **Side pushes** (`filter.side_pushes`). The paddle's front edge lies
//! along the world `x` axis and the boxes' line is tilted, so with its tip
//! at the line the edge's left corner is `(w_paddle/2)|sin θ|` behind it
//! (≈ 1.7 mm at the scenario's ≈ 0.34 rad): moving left along the line it
//! catches the right side face of an occluder pressed flush (the face at
//! the seam, from `O` back along `f₂`). When the paddle moved left
//! (`(tip_after − tip_before)·f₁ < 0`) and its left edge (the front-left
//! corner and the edge back from it, over the paddle's length) lies
//! beside that face (`(p − O)·f₂ ∈ [0, D]`, `D` =
//! `filter.nominal_depth_m`) and past it by `δ = max −(p − O)·f₁ ∈ (0, W]`,
//! the occluder translates by `−δ f₁`: its side face ends at the paddle's
//! edge. It takes precedence over a front push when the edge was beside
//! the side face and right of it before the step (it enters through the
//! side, however little it also moved into the front face).
//!
//! **Turning front pushes** (`filter.push_turns`). A push at a point off
//! the box's centre of friction turns it. Quasi-statically, the box's
//! twist is `(v, ω) = λ (F, τ / c²)` for the table's limit surface
//! approximated by the ellipsoid through its extremes (`f_max = μ m g`,
//! `m_max = c f_max`, `c` the footprint's mean distance from its centre
//! under uniform pressure). In the face's frame about the centre (`x`
//! along `f₁`, `y` along `f₂`) the contact is at `(b, −h)`, `h = D/2`,
//! and the force `F = F_y (f, 1)`, so `τ = F_y (b + h f)`. The contact
//! sticks, `f = −b h / (c² + h²)` (its velocity along the face then
//! vanishes), when that is within the paddle's friction cone `|f| ≤ μ_c`;
//! else it slides, `f = −μ_c sign b`. A push of depth `δ` is the contact's
//! advance along `f₂`, `λ F_y (1 + b (b + h f) / c²)`; it moves the centre
//! by `λ F_y (f, 1)` and turns the box by `λ F_y (b + h f) / c²` (towards
//! the paddle's side of the face). The nominal box (`W × D`) about its
//! centre and the nominal `μ_c` (`physics.contact_friction`'s middle);
//! the contact is the edge's deeper corner, its `b` clamped to the face.
//! Applied per control step, the contact's shift along the turning face is
//! integrated.
//!
//! **Left out, on purpose:** the side push's turn, pushes through the
//! occluder's left side face, the occluder pushing the target, and any push
//! of the target (assumed not pushed: `s` never changes).

use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};

use super::{BeliefGeometry, UNCERTAIN_DIM};
use crate::config::ScenarioConfig;

/// How far past a face (m) an edge may be and still count as at it: the
/// rounding left by a push that ended the face at the edge.
const SAME_FACE_M: f64 = 1e-9;

/// The front-face pushing model's parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PushModel {
    /// Width of the occluder's front face the model assumes (m).
    pub nominal_width_m: f64,
    /// Depth of the occluder the model assumes (m): a paddle that was
    /// already this far past the face line is beyond the box and does not
    /// push it.
    pub nominal_depth_m: f64,
    /// Half the paddle's width (m).
    pub paddle_half_width_m: f64,
    /// The paddle's length (m): how far back from the front edge its left
    /// edge can meet an occluder's side face.
    pub paddle_length_m: f64,
    /// Whether the paddle's left edge pushes the occluder through its
    /// right side face (see the module documentation).
    pub side_pushes: bool,
    /// With `filter.push_turns`, the nominal footprint's mean distance
    /// from its centre, `c` (m), by which a front push turns the occluder;
    /// `None`: front pushes translate it.
    pub turn_radius_m: Option<f64>,
    /// The paddle–box friction coefficient a turning push assumes.
    pub contact_friction: f64,
}

impl PushModel {
    /// The model of `config` (`filter.nominal_width_m`,
    /// `filter.nominal_depth_m`, `filter.side_pushes`,
    /// `geometry.paddle_width_m`, `geometry.paddle_length_m`).
    pub fn new(config: &ScenarioConfig) -> Self {
        let size = config.filter.nominal_size(config);
        Self {
            nominal_width_m: size.width_m,
            nominal_depth_m: size.depth_m,
            paddle_half_width_m: 0.5 * config.geometry.paddle_width_m,
            paddle_length_m: config.geometry.paddle_length_m,
            side_pushes: config.filter.side_pushes,
            turn_radius_m: config
                .filter
                .push_turns
                .then(|| mean_radius(size.width_m, size.depth_m)),
            contact_friction: config.physics.contact_friction.mid(),
        }
    }

    /// How far the paddle's left edge, with the tip at `tip`, lies past the
    /// right side face of an occluder with front-right corner `corner` and
    /// face direction `along` (m, the deepest point of the edge beside the
    /// face; negative: right of it), or `None` when no part of the edge is
    /// beside the face (`(p − O)·f₂ ∈ [0, D]`).
    pub fn side_penetration(
        &self,
        corner: &Point2<f64>,
        along: &Vector2<f64>,
        tip: &Point2<f64>,
    ) -> Option<f64> {
        let normal = Vector2::new(-along.y, along.x);
        let front_left = tip - Vector2::new(self.paddle_half_width_m, 0.0);
        let (x, t) = (
            (front_left - corner).dot(along),
            (front_left - corner).dot(&normal),
        );
        // Back along the edge (world −y) by λ: x − λ sin, t − λ cos.
        let (sin, cos) = (along.y, normal.y);
        if cos.is_nan() || cos <= 0.0 {
            return None;
        }
        let lo = ((t - self.nominal_depth_m) / cos).max(0.0);
        let hi = (t / cos).min(self.paddle_length_m);
        // (NaN is no contact.)
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return None;
        }
        Some((lo * sin - x).max(hi * sin - x))
    }

    /// The side push of [`PushModel::push`] (see the module
    /// documentation), for an occluder with corner `corner` and direction
    /// `along`, `before` the edge's [`PushModel::side_penetration`] at
    /// `tip_before`: the distance it moves along `−f₁`.
    fn side_push(
        &self,
        corner: &Point2<f64>,
        along: &Vector2<f64>,
        before: Option<f64>,
        tip_before: &Point2<f64>,
        tip_after: &Point2<f64>,
    ) -> Option<f64> {
        if !self.side_pushes {
            return None;
        }
        let advance = -(tip_after - tip_before).dot(along);
        // (NaN never pushes.)
        if advance.is_nan() || advance <= 0.0 {
            return None;
        }
        let depth = self.side_penetration(corner, along, tip_after)?;
        if depth.is_nan() || depth <= 0.0 || depth > self.nominal_width_m {
            return None;
        }
        // Not when the paddle was already past the whole box.
        if before.is_some_and(|d| d >= self.nominal_width_m) {
            return None;
        }
        Some(depth)
    }

    /// How far the paddle's front edge with the tip at `tip` lies beyond
    /// the front face of an occluder with front-right corner `corner` and
    /// unit face normal `normal` (m; negative: in front of it).
    pub fn penetration(
        &self,
        corner: &Point2<f64>,
        normal: &Vector2<f64>,
        tip: &Point2<f64>,
    ) -> f64 {
        (tip - corner).dot(normal) + self.paddle_half_width_m * normal.x.abs()
    }

    /// Whether [`PushModel::push`] may push the occluder of any state whose
    /// corner coordinates lie in `u = s + dx ∈ [u.0, u.1]`, `dy ∈ [dy.0,
    /// dy.1]` and whose orientation is one of `dthetas`, for the tip moving
    /// from `tip_before` to `tip_after`. Conservative: `false` means none
    /// is pushed. Per orientation, a push needs the tip to advance along the
    /// face normal and to end past the face; the penetration is affine in
    /// `(u, dy)`, so its largest value is at a corner of the box. A side
    /// push needs the tip to move left along the face and the paddle's
    /// front-left corner not in front of every occluder's face, nor right
    /// of every occluder's side by more than the paddle's length (both
    /// affine in `(u, dy)`).
    pub(crate) fn may_push_any(
        &self,
        geometry: &BeliefGeometry,
        u: (f64, f64),
        dy: (f64, f64),
        dthetas: &[f64],
        tip_before: &Point2<f64>,
        tip_after: &Point2<f64>,
    ) -> bool {
        let line = geometry.line();
        let (e1, e2) = (geometry.along(), geometry.normal());
        let base = line.point_at(0.0);
        dthetas.iter().any(|&dtheta| {
            let angle = line.angle_rad + dtheta;
            let normal = Vector2::new(-angle.sin(), angle.cos());
            let advance = (tip_after - tip_before).dot(&normal);
            if advance.is_nan() || advance <= 0.0 {
                return false;
            }
            let (a, b) = (e1.dot(&normal), e2.dot(&normal));
            let deepest = self.penetration(&base, &normal, tip_after)
                - (u.0 * a).min(u.1 * a)
                - (dy.0 * b).min(dy.1 * b);
            // (NaN never pushes, as in `push`.)
            deepest > 0.0
        }) || (self.side_pushes
            && dthetas.iter().any(|&dtheta| {
                let angle = line.angle_rad + dtheta;
                let along = Vector2::new(angle.cos(), angle.sin());
                let normal = Vector2::new(-along.y, along.x);
                let advance = -(tip_after - tip_before).dot(&along);
                if advance.is_nan() || advance <= 0.0 {
                    return false;
                }
                let front_left = tip_after - Vector2::new(self.paddle_half_width_m, 0.0);
                let (mut t_max, mut x_min) = (f64::NEG_INFINITY, f64::INFINITY);
                for u in [u.0, u.1] {
                    for dy in [dy.0, dy.1] {
                        let corner = base + u * e1 + dy * e2;
                        t_max = t_max.max((front_left - corner).dot(&normal));
                        x_min = x_min.min((front_left - corner).dot(&along));
                    }
                }
                t_max >= 0.0 && x_min < self.paddle_length_m
            }))
    }

    /// The state after a turning front push of depth `delta` with the tip at
    /// `a` along the face (see the module documentation).
    #[allow(clippy::too_many_arguments)]
    fn turned(
        &self,
        geometry: &BeliefGeometry,
        w: &[f64],
        corner: &Point2<f64>,
        along: &Vector2<f64>,
        normal: &Vector2<f64>,
        a: f64,
        c: f64,
        delta: f64,
    ) -> [f64; UNCERTAIN_DIM] {
        let half = 0.5 * self.nominal_width_m;
        // The edge's deeper corner (as in `penetration`; the tip when the
        // edge is parallel to the face), from the centre.
        let side = if normal.x > 0.0 {
            1.0
        } else if normal.x < 0.0 {
            -1.0
        } else {
            0.0
        };
        let contact = a + self.paddle_half_width_m * side * along.x;
        let b = (contact + half).clamp(-half, half);
        let h = 0.5 * self.nominal_depth_m;
        let (c2, mu) = (c * c, self.contact_friction);
        let stick = -b * h / (c2 + h * h);
        let f = if stick.abs() <= mu {
            stick
        } else {
            -mu * b.signum()
        };
        let moment = b + h * f;
        let scale = delta / (1.0 + b * moment / c2);
        let turn = scale * moment / c2;
        let centre = corner - half * along + h * normal;
        let (sin, cos) = turn.sin_cos();
        let r = corner - centre;
        let moved = centre
            + scale * (f * along + normal)
            + Vector2::new(cos * r.x - sin * r.y, sin * r.x + cos * r.y);
        let shift = moved - corner;
        [
            w[0],
            w[1] + shift.dot(&geometry.along()),
            w[2] + shift.dot(&geometry.normal()),
            w[3] + turn,
        ]
    }

    /// The uncertain state `w = (s, dx, dy, dθ)` after the paddle tip moved
    /// from `tip_before` to `tip_after`, or `None` when the paddle does not
    /// push the occluder of `w` (see the module documentation). Pure:
    /// depends on nothing but its arguments. `w` must have length 4
    /// (`None` otherwise).
    pub fn push(
        &self,
        geometry: &BeliefGeometry,
        w: &[f64],
        tip_before: &Point2<f64>,
        tip_after: &Point2<f64>,
    ) -> Option<[f64; UNCERTAIN_DIM]> {
        let &[s, dx, dy, dtheta] = w else {
            return None;
        };
        let corner = geometry.occluder_corner(w);
        let angle = geometry.occluder_angle(w);
        let along = Vector2::new(angle.cos(), angle.sin());
        let normal = Vector2::new(-along.y, along.x);
        // Translate the corner by −δ f₁: in the target frame (e₁, e₂),
        // −δ (cos dθ, sin dθ).
        let before = if self.side_pushes {
            self.side_penetration(&corner, &along, tip_before)
        } else {
            None
        };
        let side = self
            .side_push(&corner, &along, before, tip_before, tip_after)
            .map(|d| [s, dx - d * dtheta.cos(), dy - d * dtheta.sin(), dtheta]);
        // An edge that was beside the side face and right of it (within
        // rounding of a previous side push) enters through that face, however
        // little the step also moved into the front one.
        if side.is_some() && before.is_some_and(|d| d <= SAME_FACE_M) {
            return side;
        }
        let depth_after = self.penetration(&corner, &normal, tip_after);
        let advance = (tip_after - tip_before).dot(&normal);
        // (NaN never pushes.)
        if depth_after.is_nan() || depth_after <= 0.0 || advance.is_nan() || advance <= 0.0 {
            return side;
        }
        if self.penetration(&corner, &normal, tip_before) >= self.nominal_depth_m {
            return side;
        }
        let a = (tip_after - corner).dot(&along);
        let h = self.paddle_half_width_m;
        if a < -self.nominal_width_m - h || a > h {
            return side;
        }
        if let Some(c) = self.turn_radius_m {
            return Some(self.turned(geometry, w, &corner, &along, &normal, a, c, depth_after));
        }
        // Translate the corner by δ f₂; in the target frame (e₁, e₂) that is
        // δ (f₂·e₁, f₂·e₂) = δ (−sin dθ, cos dθ).
        Some([
            s,
            dx - depth_after * dtheta.sin(),
            dy + depth_after * dtheta.cos(),
            dtheta,
        ])
    }
}

/// The mean distance from its centre of a `width × depth` rectangle's
/// points (closed form of `∫∫ |r| dA / (w d)`).
fn mean_radius(width: f64, depth: f64) -> f64 {
    let (a, b) = (0.5 * width, 0.5 * depth);
    let d = a.hypot(b);
    (2.0 * a * b * d + a.powi(3) * ((b + d) / a).ln() + b.powi(3) * ((a + d) / b).ln())
        / (6.0 * a * b)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    #[test]
    fn mean_radius_is_the_footprints_mean_distance_from_its_centre() {
        // Midpoint quadrature of |r| over the rectangle, and a square's
        // known (√2 + ln(1 + √2)) / 6 of its side.
        let (w, d, n) = (0.185, 0.15, 400);
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n {
                let x = ((i as f64 + 0.5) / n as f64 - 0.5) * w;
                let y = ((j as f64 + 0.5) / n as f64 - 0.5) * d;
                sum += x.hypot(y);
            }
        }
        let quadrature = sum / (n * n) as f64;
        // (The midpoint rule is 1.5e-7 low here: the cusp at the centre.)
        assert!((mean_radius(w, d) - quadrature).abs() < 1e-6);
        let square = (2f64.sqrt() + (1.0 + 2f64.sqrt()).ln()) / 6.0;
        assert!((mean_radius(1.0, 1.0) - square).abs() < 1e-15);
    }

    use super::*;
    use crate::robot::FrontLine;

    fn model() -> PushModel {
        PushModel {
            nominal_width_m: 0.185,
            nominal_depth_m: 0.15,
            paddle_half_width_m: 0.005,
            paddle_length_m: 0.1,
            side_pushes: true,
            turn_radius_m: None,
            contact_friction: 0.3,
        }
    }

    fn geometry(angle: f64) -> BeliefGeometry {
        BeliefGeometry::new(FrontLine {
            origin: Point2::new(0.0, 0.35),
            angle_rad: angle,
        })
    }

    #[test]
    fn a_turning_push_through_the_centre_translates_and_off_it_turns_towards_the_paddle() {
        let turning = PushModel {
            turn_radius_m: Some(mean_radius(0.185, 0.15)),
            ..model()
        };
        let g = geometry(0.0);
        // Face line y = 0.33 from x = -0.205 to -0.02; centre x = -0.1125.
        let w = [0.0, -0.02, -0.02, 0.0];
        let push_at = |x: f64| {
            let (before, after) = (Point2::new(x, 0.32), Point2::new(x, 0.335));
            (
                model().push(&g, &w, &before, &after).unwrap(),
                turning.push(&g, &w, &before, &after).unwrap(),
            )
        };
        // Through the centre (the edge parallel to the level face: the
        // contact is the tip).
        let (plain, turned) = push_at(-0.1125);
        for (p, t) in plain.iter().zip(&turned) {
            assert!((p - t).abs() < 1e-15, "{plain:?} against {turned:?}");
        }
        // Off it by ±6 cm: equal and opposite turns, towards the paddle's side
        // (left of centre turns clockwise), and the contact still ends at
        // the paddle's edge: the pushed face passes 5 mm beyond the old line
        // at the contact, to first order in the turn.
        let (_, left) = push_at(-0.1125 - 0.06);
        let (_, right) = push_at(-0.1125 + 0.06);
        assert!(
            left[3] < -0.01 && (left[3] + right[3]).abs() < 1e-12,
            "{left:?} {right:?}"
        );
        for (state, x) in [(left, -0.1125 - 0.06), (right, -0.1125 + 0.06)] {
            let corner = g.occluder_corner(&state);
            let angle = g.occluder_angle(&state);
            // The face's y at the contact's x.
            let y = corner.y + (x - corner.x) * angle.tan();
            assert!((y - 0.335).abs() < 5e-4, "face at {y} under the contact");
        }
    }

    #[test]
    fn straight_push_moves_the_face_to_the_paddle_edge() {
        let g = geometry(0.0);
        // Occluder corner at (-0.02, 0.33): face line y = 0.33, spanning
        // x in [-0.205, -0.02].
        let w = [0.0, -0.02, -0.02, 0.0];
        let before = Point2::new(-0.1, 0.328);
        let after = Point2::new(-0.1, 0.333);
        let pushed = model().push(&g, &w, &before, &after).unwrap();
        assert!((pushed[2] - (-0.017)).abs() < 1e-12, "{pushed:?}");
        assert_eq!((pushed[0], pushed[1], pushed[3]), (0.0, -0.02, 0.0));
        assert!((g.occluder_corner(&pushed).y - after.y).abs() < 1e-12);
    }

    #[test]
    fn no_push_beside_the_face_when_retreating_or_short() {
        let g = geometry(0.0);
        let w = [0.0, -0.02, -0.02, 0.0];
        let m = model();
        // Right of the corner (beyond half a paddle width).
        let (b, a) = (Point2::new(-0.01, 0.328), Point2::new(-0.01, 0.333));
        assert!(m.push(&g, &w, &b, &a).is_none());
        // Left of the nominal width.
        let (b, a) = (Point2::new(-0.22, 0.328), Point2::new(-0.22, 0.333));
        assert!(m.push(&g, &w, &b, &a).is_none());
        // Not reaching the face.
        let (b, a) = (Point2::new(-0.1, 0.32), Point2::new(-0.1, 0.325));
        assert!(m.push(&g, &w, &b, &a).is_none());
        // Moving away from it.
        let (b, a) = (Point2::new(-0.1, 0.336), Point2::new(-0.1, 0.332));
        assert!(m.push(&g, &w, &b, &a).is_none());
        assert!(m.push(&g, &w[..3], &b, &a).is_none());
    }

    #[test]
    fn tilted_face_is_pushed_along_its_normal_by_the_deeper_corner() {
        let g = geometry(0.1);
        let w = [0.01, -0.05, 0.0, 0.05];
        let m = model();
        let corner = g.occluder_corner(&w);
        let angle = g.occluder_angle(&w);
        let along = Vector2::new(angle.cos(), angle.sin());
        let normal = Vector2::new(-along.y, along.x);
        let on_face = corner - 0.06 * along;
        let before = on_face - 0.004 * Vector2::y();
        let after = on_face + 0.003 * Vector2::y();
        let pushed = m.push(&g, &w, &before, &after).unwrap();
        let moved = g.occluder_corner(&pushed) - corner;
        // Parallel to the normal, by the edge's penetration.
        assert!(moved.perp(&normal).abs() < 1e-12);
        let depth = m.penetration(&corner, &normal, &after);
        assert!((moved.norm() - depth).abs() < 1e-12);
        // Afterwards the edge touches the face.
        assert!(
            m.penetration(&g.occluder_corner(&pushed), &normal, &after)
                .abs()
                < 1e-12
        );
        assert_eq!(pushed[3], w[3]);
        assert_eq!(pushed[0], w[0]);
    }

    /// On a tilted line, the tip moving left along it from right of a
    /// flush occluder's corner: the edge's left corner, 1.5 mm behind the
    /// line, crosses the occluder's right side face, which then ends at
    /// the paddle's left edge (moved along its face, not turned).
    #[test]
    fn moving_left_along_the_line_pushes_the_side_face_to_the_paddle_edge() {
        let g = geometry(0.3);
        let w = [0.0, 0.0, 0.0, 0.0];
        let m = model();
        let corner = g.occluder_corner(&w);
        let along = Vector2::new(0.3f64.cos(), 0.3f64.sin());
        let normal = Vector2::new(-along.y, along.x);
        // (Backing out by 0.1 mm: no front push, whatever the rounding.)
        let before = corner + 0.012 * along;
        let after = corner + 0.002 * along - 1e-4 * normal;
        assert!(m.side_penetration(&corner, &along, &before).unwrap() < 0.0);
        let depth = m.side_penetration(&corner, &along, &after).unwrap();
        // Left corner x = 0.002 − 0.005 cos 0.3, depth t = 0.005 sin 0.3 −
        // 1e-4; the edge back from it is beside the face for λ ≤ t / cos.
        let (x, t) = (0.002 - 0.005 * 0.3f64.cos(), 0.005 * 0.3f64.sin() - 1e-4);
        let expected = t / 0.3f64.cos() * 0.3f64.sin() - x;
        assert!((depth - expected).abs() < 1e-12, "{depth} vs {expected}");
        let pushed = m.push(&g, &w, &before, &after).unwrap();
        let moved = g.occluder_corner(&pushed) - corner;
        assert!(moved.perp(&along).abs() < 1e-12, "{moved}");
        assert!((moved.dot(&along) + depth).abs() < 1e-12, "{moved}");
        assert_eq!((pushed[0], pushed[3]), (w[0], w[3]));
        let at = m
            .side_penetration(&g.occluder_corner(&pushed), &along, &after)
            .unwrap();
        assert!(at.abs() < 1e-12, "{at}");
        // Moving a little into the boxes as well, the edge still enters
        // through the side face (it was beside it, right of it).
        let into = corner + 0.002 * along + 1e-4 * normal;
        let pushed = m.push(&g, &w, &before, &into).unwrap();
        let moved = g.occluder_corner(&pushed) - corner;
        assert!(moved.perp(&along).abs() < 1e-12, "{moved}");
        assert!(moved.dot(&along) < -0.003, "{moved}");
    }

    #[test]
    fn no_side_push_moving_right_in_front_of_the_face_or_when_off() {
        let g = geometry(0.3);
        let w = [0.0, 0.0, 0.0, 0.0];
        let corner = g.occluder_corner(&w);
        let along = Vector2::new(0.3f64.cos(), 0.3f64.sin());
        let normal = Vector2::new(-along.y, along.x);
        let (right, left) = (
            corner + 0.012 * along,
            corner + 0.002 * along - 1e-4 * normal,
        );
        let m = model();
        assert!(m.push(&g, &w, &right, &left).is_some());
        // Moving right.
        assert!(m.push(&g, &w, &left, &right).is_none());
        // 1 cm in front of the line: no part of the edge beside the face.
        let (r, l) = (right - 0.01 * normal, left - 0.01 * normal);
        assert!(m.side_penetration(&corner, &along, &l).is_none());
        assert!(m.push(&g, &w, &r, &l).is_none());
        // Side pushes off.
        let off = PushModel {
            side_pushes: false,
            turn_radius_m: None,
            contact_friction: 0.3,
            ..m
        };
        assert!(off.push(&g, &w, &right, &left).is_none());
    }
}
