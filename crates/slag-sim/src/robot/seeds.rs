//! Starting plans for the box planner's SQP (a local method): reach the
//! hypothesis's corner straight, sweep the ray across the corner region
//! first, or push the occluder back first and then sweep.

use nalgebra::{DVector, Point2, Vector2, dvector};

use super::planning::PlanningModel;
use slag_core::planner::PlanSeeds;

/// The three templates, for a [`PlanningModel`].
pub struct BoxSeeds<'a> {
    /// The planning model (geometry, step, speed).
    pub model: &'a PlanningModel,
    /// How far the push template drives the occluder back (m);
    /// [`BoxSeeds::new`]: 0.03.
    pub push_depth_m: f64,
    /// Half-width of the sweeps across the corner region (m).
    pub sweep_half_width_m: f64,
}

impl<'a> BoxSeeds<'a> {
    /// The templates of the box planner: push 3 cm back, sweep ±6 cm
    /// (choices: a push deeper than the laser's σ opens a visible step; a
    /// sweep half a nominal width wide crosses the corner region).
    pub fn new(model: &'a PlanningModel) -> Self {
        Self {
            model,
            push_depth_m: 0.03,
            sweep_half_width_m: 0.06,
        }
    }

    /// Actions that follow `waypoints` from `start` at full speed, one
    /// planning step at a time, truncated or padded with zero motion to
    /// `steps` actions.
    fn follow(
        &self,
        start: Point2<f64>,
        waypoints: &[Point2<f64>],
        steps: usize,
    ) -> Vec<DVector<f64>> {
        let dt = self.model.step_s;
        let v = self.model.max_speed_mps;
        let mut p = start;
        let mut out = Vec::with_capacity(steps);
        for w in waypoints {
            while out.len() < steps {
                let d: Vector2<f64> = w - p;
                if d.amax() < 1e-9 {
                    break;
                }
                let u = d.map(|c| (c / dt).clamp(-v, v));
                p += u * dt;
                out.push(dvector![u.x, u.y]);
            }
        }
        out.resize(steps, dvector![0.0, 0.0]);
        out
    }
}

impl PlanSeeds for BoxSeeds<'_> {
    fn seeds(&self, samples: &[DVector<f64>], horizon: usize) -> Vec<Vec<DVector<f64>>> {
        let Some(h) = samples.first() else {
            return Vec::new();
        };
        if h.len() != 6 || horizon < 2 {
            return Vec::new();
        }
        let steps = horizon - 1;
        let start = Point2::new(h[0], h[1]);
        let w = [h[2], h[3], h[4], h[5]];
        let line = &self.model.geometry.line();
        let corner = self.model.geometry.target_corner(&w);
        let (e1, e2) = (line.along(), line.normal());
        // Stand-off: the laser (behind the tip) a comfortable range from the face.
        let standoff = corner - 0.06 * e2;
        let half = self.sweep_half_width_m;
        let sweep = [standoff - half * e1, standoff + half * e1, corner];
        let occluder = self.model.geometry.occluder_corner(&w);
        let push_at = occluder - 0.03 * e1;
        let push = [
            push_at - 0.05 * e2,
            push_at + self.push_depth_m * e2,
            push_at - 0.06 * e2,
            standoff + half * e1,
            corner,
        ];
        vec![
            self.follow(start, &[corner], steps),
            self.follow(start, &sweep, steps),
            self.follow(start, &push, steps),
        ]
    }
}
