//! The robot's smooth planning models: paddle kinematics with no-slip
//! pushing of the occluder, a single forward-pointing laser ray, and the
//! goal (the paddle tip on the target's front-left corner).
//!
//! SQP needs derivatives, so every edge and contact is softened with a
//! length scale `L` ([`PlanningModel::smoothing_m`]): a corner becomes a
//! logistic step `σ(a/L)`, the push `max(δ, 0)` becomes `L·softplus(δ/L)`.
//! As `L → 0` the models tend to the exact ones (tested); `L` can be
//! annealed between solves. The tracking model (the full scan, exact
//! geometry) is separate.

use nalgebra::{DMatrix, DVector, Point2, SVector, Vector2, dvector};
use num_dual::{Dual2SVec64, DualNum, DualSVec64};
use serde::{Deserialize, Serialize};

use super::state::BeliefGeometry;
use crate::config::ScenarioConfig;
use slag_core::Result;
use slag_core::error::check_len;
use slag_core::model::{ActionBounds, Dynamics, Goal, Observation, StateLayout};

/// The logistic step `1/(1 + e^{−s})`, of an `f64` or of a dual number.
/// Below `s = −100` it is computed as `eˢ/(1 + eˢ)`: there `e^{−s}` would
/// soon overflow the derivatives (the second derivative of `1/(1 +
/// e^{−s})` holds `e^{−3s}`, infinite for `s < −237`, i.e. a ray 1.2 m
/// from a corner at `L = 5 mm`), and `0 · ∞` is NaN. Above it the first
/// form is kept: its derivatives are finite there (`e^{−3s} ≤ e^{300}`),
/// and the two differ in rounding, which would change every plan.
fn logistic<D: DualNum<Primitive = f64> + Copy>(s: D) -> D {
    if s.re() >= -100.0 {
        (D::from(1.0) + (-s).exp()).recip()
    } else {
        let e = s.exp();
        e / (D::from(1.0) + e)
    }
}

/// `ln(1 + eˣ)` without overflow.
fn softplus(x: f64) -> f64 {
    if x > 30.0 { x } else { x.exp().ln_1p() }
}

/// Settings of the planning models that are not geometry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlanningModelConfig {
    /// Softening length `L` of edges and contacts (m). Default 0.005
    /// (choice: half the laser's σ and below the 1.2 cm target bins).
    pub smoothing_m: f64,
    /// Standard deviation of the planning ray's noise (m). Default 0.01,
    /// the laser's (choice).
    pub ray_noise_std_m: f64,
    /// Whether the planning dynamics let the paddle push the occluder.
    /// Default `true`; `false` is the ablation that shows pushing is what
    /// makes the hard contingency work.
    pub pushing: bool,
    /// Whether the planning dynamics stop the tip at the target's front
    /// face. Default `false` (measured: with `true`, plans drive the tip into
    /// the face at no cost, and the real paddle, which is not stopped,
    /// pushes the target and spoils the belief's frame). With `false` the
    /// tip moves exactly as commanded, as the world's kinematic paddle does.
    pub target_blocks_tip: bool,
}

impl Default for PlanningModelConfig {
    fn default() -> Self {
        Self {
            smoothing_m: 0.005,
            ray_noise_std_m: 0.01,
            pushing: true,
            target_blocks_tip: false,
        }
    }
}

/// The planning models over `x = (tip_x, tip_y, s, dx, dy, dθ)` with action
/// `u = (v_x, v_y)` held for one planning step of `dt` seconds.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanningModel {
    /// Converts the uncertain coordinates to world corners.
    pub geometry: BeliefGeometry,
    /// Duration of one planning step (s): the action is held this long.
    pub step_s: f64,
    /// Speed limit per axis (m/s).
    pub max_speed_mps: f64,
    /// How far behind the tip the laser sits (m), looking `+y`.
    pub laser_offset_m: f64,
    /// The laser's maximum range (m), read where the ray sees no box.
    pub max_range_m: f64,
    /// Half the paddle's width (m).
    pub paddle_half_width_m: f64,
    /// The non-geometric settings.
    pub config: PlanningModelConfig,
}

impl PlanningModel {
    /// The planning models of `scenario`'s robot on the belief frame
    /// `geometry`, each planning step holding its action for
    /// `action_repeat` control steps.
    pub fn new(
        scenario: &ScenarioConfig,
        geometry: BeliefGeometry,
        action_repeat: usize,
        config: PlanningModelConfig,
    ) -> Self {
        Self {
            geometry,
            step_s: scenario.control.dt_s * action_repeat as f64,
            max_speed_mps: scenario.control.max_speed_mps,
            laser_offset_m: scenario.laser.mount_offset_m,
            max_range_m: scenario.laser.max_range_m,
            paddle_half_width_m: 0.5 * scenario.geometry.paddle_width_m,
            config,
        }
    }

    /// The softening length `L`.
    pub fn smoothing_m(&self) -> f64 {
        self.config.smoothing_m
    }

    /// The laser's origin for a tip at `tip`.
    pub fn laser_origin(&self, tip: &Point2<f64>) -> Point2<f64> {
        tip - Vector2::new(0.0, self.laser_offset_m)
    }

    /// The smooth push: the occluder's new `(dx, dy)` after the tip moves
    /// to `tip`, for uncertain state `w`.
    fn pushed(&self, tip: &Point2<f64>, w: &[f64]) -> (f64, f64) {
        if !self.config.pushing {
            return (w[1], w[2]);
        }
        let l = self.smoothing_m();
        let corner = self.geometry.occluder_corner(w);
        let angle = self.geometry.occluder_angle(w);
        let (along, normal) = (
            Vector2::new(angle.cos(), angle.sin()),
            Vector2::new(-angle.sin(), angle.cos()),
        );
        let rel = tip - corner;
        let (a, depth) = (rel.dot(&along), rel.dot(&normal));
        // On the face (left of its right corner by the paddle's half width,
        // so the paddle does not also touch the target) and past it. The far
        // edge is unknown, so the face is taken to go on.
        let gate = logistic((-self.paddle_half_width_m - a) / l);
        let push = l * softplus(depth / l) * gate;
        // The push is along the occluder's normal, i.e. turned by dθ in the
        // target frame.
        (w[1] - push * w[3].sin(), w[2] + push * w[3].cos())
    }

    /// The tip after a move, stopped at the target's front face where it is
    /// over the target (right of its corner): the planner must not count on
    /// pushing the target, whose face line is the frame of the belief.
    fn blocked_by_target(&self, tip: Point2<f64>, w: &[f64]) -> Point2<f64> {
        let l = self.smoothing_m();
        let (along, normal) = (self.geometry.along(), self.geometry.normal());
        let corner = self.geometry.target_corner(w);
        let rel = tip - corner;
        let (a, depth) = (rel.dot(&along), rel.dot(&normal));
        let over = logistic((a + self.paddle_half_width_m) / l);
        let back = over * l * softplus(depth / l);
        tip - back * normal
    }

    /// The smooth forward-ray range for tip `tip` and uncertain state `w`.
    pub fn ray_range(&self, tip: &Point2<f64>, w: &[f64]) -> f64 {
        self.ray_range_of([tip.x, tip.y], [w[0], w[1], w[2], w[3]])
    }

    /// [`PlanningModel::ray_range`] of `x = (tip, w)` in any dual-number
    /// type, for its exact derivatives (`f64` itself for the value).
    fn ray_range_of<D: DualNum<Primitive = f64> + Copy>(&self, tip: [D; 2], w: [D; 4]) -> D {
        let l = self.smoothing_m();
        let (ox, oy) = (tip[0], tip[1] - self.laser_offset_m);
        let r_max = self.max_range_m;
        let line = self.geometry.line();
        let (e1, e2) = (self.geometry.along(), self.geometry.normal());
        // Where the vertical ray x = o.x meets a face line through `corner`
        // at `angle` (`cos`, `sin`): the coordinate along it and the range.
        let face = |cx: D, cy: D, cos: D, sin: D| {
            let a = (ox - cx) / cos;
            (a, cy + a * sin - oy)
        };
        let (tcx, tcy) = (w[0] * e1.x + line.origin.x, w[0] * e1.y + line.origin.y);
        let angle = line.angle_rad;
        let (a_t, r_t) = face(tcx, tcy, D::from(e1.x), D::from(e1.y));
        let (ocx, ocy) = (
            tcx + w[1] * e1.x + w[2] * e2.x,
            tcy + w[1] * e1.y + w[2] * e2.y,
        );
        let occ_angle = w[3] + angle;
        let (a_o, r_o) = face(ocx, ocy, occ_angle.cos(), occ_angle.sin());
        // Each face runs from its known corner away from the other box; its
        // far end (the unknown width) is not modelled, so it cannot inform
        // a plan (docs/spec/SCENARIO.md: a box's far edge says nothing of the corner).
        // The ray sees the occluder left of its corner, the target right of
        // its corner, and the far background in a gap between them. The
        // gap's weight also fades with the gap's width, so boxes pressed
        // together (hard case) show one continuous face instead of a spike
        // at the shared corner; weights are normalised, so where the faces
        // overlap under the ray the range is their average (rare: the
        // placements keep the occluder left of the target).
        let w_t = logistic(a_t / l);
        let w_o = logistic(-a_o / l);
        let gap = tcx - ocx;
        let one = D::from(1.0);
        let w_gap = (one - w_t) * (one - w_o) * logistic((gap - 3.0 * l) / l);
        (w_o * r_o + w_t * r_t + w_gap * r_max) / (w_o + w_t + w_gap)
    }
}

impl Dynamics for PlanningModel {
    fn layout(&self) -> StateLayout {
        StateLayout::new(2, 4)
    }

    fn action_dim(&self) -> usize {
        2
    }

    fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> Result<DVector<f64>> {
        check_len("box state", 6, x.len())?;
        check_len("box action", 2, u.len())?;
        let w = [x[2], x[3], x[4], x[5]];
        let moved = Point2::new(x[0] + u[0] * self.step_s, x[1] + u[1] * self.step_s);
        let tip = if self.config.target_blocks_tip {
            self.blocked_by_target(moved, &w)
        } else {
            moved
        };
        let (dx, dy) = self.pushed(&tip, &w);
        Ok(dvector![tip.x, tip.y, x[2], dx, dy, x[5]])
    }

    fn action_bounds(&self) -> ActionBounds {
        ActionBounds::symmetric(2, self.max_speed_mps)
    }
}

impl Observation for PlanningModel {
    fn observation_dim(&self) -> usize {
        1
    }

    fn observe(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        check_len("box state", 6, x.len())?;
        let tip = Point2::new(x[0], x[1]);
        Ok(dvector![self.ray_range(&tip, &[x[2], x[3], x[4], x[5]])])
    }

    /// Exact, by forward-mode dual numbers (`num_dual::gradient`).
    fn jacobian(&self, x: &DVector<f64>) -> Result<DMatrix<f64>> {
        check_len("box state", 6, x.len())?;
        let v = SVector::<f64, 6>::from_column_slice(x.as_slice());
        let (_, g) = num_dual::gradient(
            |v: SVector<DualSVec64<6>, 6>| {
                self.ray_range_of([v[0], v[1]], [v[2], v[3], v[4], v[5]])
            },
            &v,
        );
        Ok(DMatrix::from_row_slice(1, 6, g.as_slice()))
    }

    /// Exact: the rows of the range's Hessian (`num_dual::hessian`).
    fn jacobian_derivatives(&self, x: &DVector<f64>) -> Result<Vec<DMatrix<f64>>> {
        check_len("box state", 6, x.len())?;
        let v = SVector::<f64, 6>::from_column_slice(x.as_slice());
        let (_, _, h) = num_dual::hessian(
            |v: SVector<Dual2SVec64<6>, 6>| {
                self.ray_range_of([v[0], v[1]], [v[2], v[3], v[4], v[5]])
            },
            &v,
        );
        Ok((0..6)
            .map(|j| DMatrix::from_fn(1, 6, |_, k| h[(k, j)]))
            .collect())
    }

    fn noise_covariance(&self) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, self.config.ray_noise_std_m.powi(2))
    }
}

impl PlanningModel {
    /// The goal residual's components: the tip less the target's corner.
    fn tip_from_corner(&self, x: &DVector<f64>) -> Result<[f64; 2]> {
        check_len("box state", 6, x.len())?;
        let corner = self.geometry.target_corner(&[x[2], x[3], x[4], x[5]]);
        Ok([x[0] - corner.x, x[1] - corner.y])
    }
}

impl Goal for PlanningModel {
    fn dim(&self) -> usize {
        2
    }

    fn residual(&self, x: &DVector<f64>) -> Result<DVector<f64>> {
        let [gx, gy] = self.tip_from_corner(x)?;
        Ok(dvector![gx, gy])
    }

    /// [`Goal::residual`]'s squared norm, without allocating it (`Θ` asks
    /// for it once per cell after every filter update).
    fn residual_norm_squared(&self, x: &DVector<f64>) -> Result<f64> {
        let [gx, gy] = self.tip_from_corner(x)?;
        Ok(gx * gx + gy * gy)
    }

    fn jacobian(&self, _x: &DVector<f64>) -> Result<DMatrix<f64>> {
        let along = self.geometry.along();
        let mut j = DMatrix::zeros(2, 6);
        j[(0, 0)] = 1.0;
        j[(1, 1)] = 1.0;
        j[(0, 2)] = -along.x;
        j[(1, 2)] = -along.y;
        Ok(j)
    }
}
