//! The robot's guard on its own motion: the paddle does not cross the
//! target's fitted front line where the belief gives the target's face a
//! real chance of being under it.
//!
//! The tracking model holds the target fixed on the line it fitted at the
//! start, so a paddle driven into the target's face (by a plan made for a
//! hypothesis the belief has since left, or a push of "the occluder" next
//! to a misplaced corner) moves the target where the model cannot follow.
//! Before each control step the guard takes the belief's current marginal
//! over `s` (the target's corner along the line) and, if the step would
//! put the paddle past the line with `P(s ≤ x + w/2) > p_max` (`x` the
//! tip's coordinate along the line, `w` the paddle's width: the target's
//! face runs right of its corner), stops the motion into the boxes at the
//! line (and, past it, the motion toward the target).
//!
//! It also keeps the tip within `max_depth_m` of the line: a step that
//! would take it deeper goes no deeper than that. The filter's grid holds
//! the occluder's corner only up to `filter.grid.dy_m.max` behind the
//! line, and its push model translates the occluder without turning it; a
//! push driven deeper than the grid leaves the belief no cell for the
//! occluder, and one driven deep at the occluder's end turns it beyond the
//! grid's `dθ` (hard seed 5, unlimited: the tip went 19.6 cm deep, the
//! occluder turned 0.42 rad against the grid's ±0.2, and the belief,
//! localised to 3 mm mid-push, lost the corner).

use std::cell::RefCell;
use std::rc::Rc;

use nalgebra::{Point2, Vector2};

use crate::robot::FrontLine;

/// The guard, with the belief's latest `P(s)` shared by the trial's
/// recorder.
pub(crate) struct TargetGuard {
    origin: Point2<f64>,
    e1: Vector2<f64>,
    e2: Vector2<f64>,
    half_width: f64,
    /// `(lower bound, bin width)` of the `s` axis.
    s_axis: (f64, f64),
    p_max: f64,
    dt: f64,
    marginal: Rc<RefCell<Vec<f64>>>,
    max_depth_m: f64,
}

impl TargetGuard {
    /// `p_max = 0` never stops a step for the target's face (only for
    /// the depth); `max_depth_m = ∞` never for the depth.
    pub fn new(
        line: &FrontLine,
        paddle_width_m: f64,
        s_axis: (f64, f64),
        p_max: f64,
        dt: f64,
        marginal: Rc<RefCell<Vec<f64>>>,
        max_depth_m: f64,
    ) -> Self {
        Self {
            origin: line.origin,
            e1: line.along(),
            e2: line.normal(),
            half_width: 0.5 * paddle_width_m,
            s_axis,
            p_max,
            dt,
            marginal,
            max_depth_m,
        }
    }

    /// `P(s ≤ a)` under the latest marginal (uniform within a bin).
    fn below(&self, a: f64) -> f64 {
        let (lo, w) = self.s_axis;
        self.marginal
            .try_borrow()
            .map(|m| {
                m.iter()
                    .enumerate()
                    .map(|(i, p)| p * ((a - lo - i as f64 * w) / w).clamp(0.0, 1.0))
                    .sum()
            })
            .unwrap_or(0.0)
    }

    /// The velocity to command for one control step from `tip` instead of
    /// `u`.
    pub fn clip(&self, tip: Point2<f64>, u: Vector2<f64>) -> Vector2<f64> {
        let next = tip + u * self.dt;
        let depth = (tip - self.origin).dot(&self.e2);
        let depth_next = (next - self.origin).dot(&self.e2);
        if depth_next <= 0.0 {
            return u;
        }
        let (mut along, mut normal) = (u.dot(&self.e1), u.dot(&self.e2));
        // No deeper than the limit (or than the tip is now).
        if depth_next > self.max_depth_m && normal > 0.0 {
            normal = ((self.max_depth_m - depth) / self.dt).clamp(0.0, normal);
        }
        // The motion along the line is untouched by the depth limit.
        let x_next = (next - self.origin).dot(&self.e1);
        if self.below(x_next + self.half_width) <= self.p_max {
            return along * self.e1 + normal * self.e2;
        }
        // Into the boxes no further than the line (or than it is now).
        normal = normal.min((depth.max(0.0) - depth) / self.dt);
        if depth > 0.0 {
            along = along.min(0.0);
        }
        along * self.e1 + normal * self.e2
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A line along `x` at `y = 0.35` (into the boxes is `+y`), a 1 cm
    /// paddle, `s` bins of 1.2 cm from −0.12, 0.1 s steps, and a belief
    /// with all its mass in the bin `[0.0, 0.012)`.
    fn guard() -> TargetGuard {
        let line = FrontLine {
            origin: Point2::new(0.0, 0.35),
            angle_rad: 0.0,
        };
        let mut marginal = vec![0.0; 20];
        marginal[10] = 1.0;
        TargetGuard::new(
            &line,
            0.01,
            (-0.12, 0.012),
            0.05,
            0.1,
            Rc::new(RefCell::new(marginal)),
            0.108,
        )
    }

    #[test]
    fn motion_that_stays_in_front_of_the_line_is_untouched() {
        let g = guard();
        let u = Vector2::new(0.03, 0.05);
        assert_eq!(g.clip(Point2::new(0.05, 0.30), u), u);
    }

    #[test]
    fn crossing_over_the_target_stops_at_the_line() {
        let g = guard();
        // From 2 mm in front of the line at x = 0.05 (the target's face
        // surely covers it): only 2 mm of the 5 mm step into the boxes.
        let tip = Point2::new(0.05, 0.348);
        let v = g.clip(tip, Vector2::new(0.01, 0.05));
        assert!((v.y - 0.02).abs() < 1e-12, "{v}");
        assert!((v.x - 0.01).abs() < 1e-12, "{v}");
        let next = tip + v * 0.1;
        assert!((next.y - 0.35).abs() < 1e-12);
    }

    #[test]
    fn crossing_where_the_target_cannot_be_is_allowed() {
        let g = guard();
        // At x = −0.05 the paddle's right edge (−0.045) is left of every
        // corner the belief allows (s ≥ 0).
        let u = Vector2::new(0.0, 0.05);
        assert_eq!(g.clip(Point2::new(-0.05, 0.348), u), u);
        // Half a bin's mass to the left of x + w/2 is over the limit.
        assert!((g.below(0.006) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn past_the_line_the_paddle_does_not_move_toward_the_target() {
        let g = guard();
        // 1 cm deep at x = −0.004 (pushing what must be the occluder), a
        // step right would put the paddle's edge over the target's bin.
        let v = g.clip(Point2::new(-0.004, 0.36), Vector2::new(0.05, 0.02));
        assert_eq!(v, Vector2::new(0.0, 0.0));
        // Backing out is always allowed.
        let back = Vector2::new(-0.05, -0.02);
        assert_eq!(g.clip(Point2::new(-0.004, 0.36), back), back);
    }

    #[test]
    fn the_tip_goes_no_deeper_than_the_limit() {
        let g = guard();
        // Left of every corner (the target's face cannot be there), 2 mm
        // short of the 0.108 m limit, a 5 mm step into the boxes moves
        // 2 mm deeper; the motion along the line is kept.
        let tip = Point2::new(-0.05, 0.35 + 0.106);
        let v = g.clip(tip, Vector2::new(-0.01, 0.05));
        assert!((v.x + 0.01).abs() < 1e-12, "{v}");
        assert!(((tip.y + v.y * 0.1) - (0.35 + 0.108)).abs() < 1e-12, "{v}");
        // At the limit, no deeper; backing out and moving along are free.
        let at = tip + v * 0.1;
        let v = g.clip(at, Vector2::new(-0.01, 0.05));
        assert!((v - Vector2::new(-0.01, 0.0)).norm() < 1e-12, "{v}");
        let back = Vector2::new(0.0, -0.05);
        assert_eq!(g.clip(at, back), back);
        // Beyond it (a new line after a re-localisation), no deeper either.
        let beyond = Point2::new(-0.05, 0.35 + 0.15);
        assert_eq!(g.clip(beyond, Vector2::new(0.0, 0.05)).y, 0.0);
    }

    #[test]
    fn an_infinite_limit_never_stops_a_step() {
        let line = FrontLine {
            origin: Point2::new(0.0, 0.35),
            angle_rad: 0.0,
        };
        let g = TargetGuard::new(
            &line,
            0.01,
            (-0.12, 0.012),
            0.0,
            0.1,
            Rc::new(RefCell::new(Vec::new())),
            f64::INFINITY,
        );
        let u = Vector2::new(0.05, 0.05);
        assert_eq!(g.clip(Point2::new(0.05, 0.6), u), u);
    }
}
