//! The occluder's far side: the side face at the end of its unknown width
//! (`filter.beam.occluder_far_side`, on by default).
//!
//! The model's occluder has its front face and the side at its known
//! corner (see `scene`); the side at the other end, a width `ℓ ~ U[min,
//! max]` along the front face, is not a face with a known place. A ray that
//! passes the front line beyond the box's end, from the side the far side
//! faces, and returns from behind the line may have met that side. Left
//! out, such a reading is explained best by the cells whose occluder's
//! front face is turned to reach it, or whose target's near side lies
//! where the occluder's far side is. Measured on hard seed 8 (the paddle
//! left of the pair, updates 52–58): the cells with the occluder turned
//! by one `dθ` bin gained 0.5–1.3 nats a scan on the true corner's; on
//! hard seed 18 the cells that give the whole face to the target took the
//! belief within a dozen scans.
//!
//! As the widths are taken elsewhere in profile (`Extent::given`), the far
//! side takes the width that explains the reading best: a reading `z` is
//! met by the far side at `ℓ*` when the point at range `z` lies on a side
//! at an admissible width (`ℓ* ∈ [min, max]`), within the box's deepest
//! admissible depth, beyond the front line (so the ray passed the front
//! face's end: `ℓ* ≤ c`, the front line's crossing coordinate, which with
//! the point behind the line means the ray moves toward the corner), at
//! least `margin` (four hit σ) of range beyond the crossing, so that a
//! front-face hit's noise is not taken for it, and at least `margin`
//! behind the target's front line. The component is then certain (`q =
//! 1`) at `μ = z`: the front face is not met (its width is `ℓ* ≤ c`) and
//! neither is the near side, which lies past the far one.
//!
//! **Limits.** Placed per ray, far sides sweep a region, not a line: any
//! return from within it is explained perfectly. Without the condition on
//! the target's line, occluder cells in front of the pair explained the
//! pair's own face so (hard seed 8's belief went to `dy = −4.8 cm`); with
//! a 2σ margin, the noise tail of front-face hits did (the belief went to
//! the cells with the most face beyond `min`). A consistent model takes
//! one width per cell for every ray and scan, as the occluder's offset is
//! taken (`offset`): `width`, with `filter.beam.shared_occluder_width`,
//! which replaces this one. This one is on by default all the same: over hard
//! seeds 0–287 it leaves the successes as they were (173 against 175)
//! and takes the failures of 10 cm or more from 34 to 19 (see
//! `BeamConfig::occluder_far_side`).

use nalgebra::{Point2, Vector2};

use super::beam::{Component, RayReading, Spread};
use super::faces::{Extent, FaceRay};

/// The far side's admissible places, for the occluder's front face.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FarSide {
    /// The box's width: where along the front face the far side may be.
    pub width: Extent,
    /// The box's greatest depth (m).
    pub depth_max: f64,
    /// Least range beyond the front line's crossing, and least depth
    /// behind the target's front line (m).
    pub margin: f64,
    /// A point on the target's front line and its normal into the target
    /// (`e₂`).
    pub origin: Point2<f64>,
    pub e2: Vector2<f64>,
}

impl FarSide {
    /// Whether a reading can be the far side's at all: a return from at
    /// least `margin` behind the target's front line. (A far side placed
    /// in profile could otherwise explain any return from anywhere within
    /// the region its admissible places sweep: an occluder in front of the
    /// pair would explain the pair's own face by it.)
    #[inline]
    pub fn reachable(&self, laser: &Point2<f64>, d: &Vector2<f64>, reading: &RayReading) -> bool {
        !reading.no_return && (laser + reading.z * d - self.origin).dot(&self.e2) >= self.margin
    }

    /// The far side's component on a ray whose front-face constants are
    /// `front` (anchor `(k, j)`, see `FaceFrame::anchor`), or `None` when no
    /// admissible far side meets the reading ([`FarSide::reachable`] is
    /// checked by the caller, once per ray). Its term is the hit density's
    /// peak (the width is taken where the reading is; no cell spread).
    #[inline]
    pub fn component(
        &self,
        front: &FaceRay,
        k: f64,
        j: f64,
        reading: &RayReading,
    ) -> Option<Component> {
        if reading.no_return || !front.visible || k <= 0.0 || front.dt >= 0.0 {
            return None;
        }
        let z = reading.z;
        let crossing = k * front.inv;
        // Depth behind the front line and place along it of the point at z.
        let dn = 1.0 / front.inv;
        let depth = z * dn - k;
        let along = z * front.dt - j;
        let inside = z - crossing >= self.margin
            && depth <= self.depth_max
            && along >= self.width.certain
            && along <= self.width.max;
        inside.then(|| Component {
            q: 1.0,
            mu: z,
            beta: reading.beta(z, &Spread::new(0.0, reading.sigma)),
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::robot::tracking::beam::BeamParams;
    use crate::robot::tracking::faces::{CellSpread, FaceFrame};

    /// A front face along `−x` from the corner at the origin (`t = −x`,
    /// normal `+y` into the box), so the box occupies `x ∈ [−ℓ, 0]`,
    /// `y ∈ [0, depth]`, and its far side is the line `x = −ℓ`.
    fn setup() -> (FaceFrame, FarSide, BeamParams) {
        let frame = FaceFrame {
            t: Vector2::new(-1.0, 0.0),
            n: Vector2::new(0.0, 1.0),
            e1: Vector2::new(1.0, 0.0),
            e2: Vector2::new(0.0, 1.0),
            spread: CellSpread::default(),
            extent: Extent::uniform(0.12, 0.25),
            common_offset: false,
        };
        let far = FarSide {
            width: Extent::uniform(0.12, 0.25),
            depth_max: 0.2,
            margin: 0.02,
            origin: Point2::new(0.3, 0.0),
            e2: Vector2::new(0.0, 1.0),
        };
        let params = BeamParams {
            hit_var: 1e-4,
            outlier_weight: 0.05,
            no_return_probability: 0.1,
            max_range: 1.0,
        };
        (frame, far, params)
    }

    /// The far side's component for a ray from `laser` toward `target`
    /// that reads the distance to `hit`.
    fn component(laser: [f64; 2], target: [f64; 2], hit: [f64; 2]) -> Option<Component> {
        let (frame, far, params) = setup();
        let laser = Point2::new(laser[0], laser[1]);
        let d = (Point2::new(target[0], target[1]) - laser).normalize();
        let z = (Point2::new(hit[0], hit[1]) - laser).norm();
        let fr = frame.ray(&d, params.hit_var);
        let (k, j) = frame.anchor(&Point2::origin(), &laser);
        let reading = params.reading(z);
        far.reachable(&laser, &d, &reading)
            .then(|| far.component(&fr, k, j, &reading))
            .flatten()
    }

    #[test]
    fn a_return_from_a_far_side_at_an_admissible_width_is_met() {
        // From the left front, toward the side x = −0.2 at depth 0.08.
        let c = component([-0.35, -0.3], [-0.2, 0.08], [-0.2, 0.08]).unwrap();
        assert_eq!(c.q, 1.0);
        assert!((c.mu - (0.15_f64.hypot(0.38))).abs() < 1e-12);
        // The peak of the hit density: κ/(√(2π) σ).
        let reading = setup().2.reading(c.mu);
        let peak = reading.kappa / ((std::f64::consts::TAU).sqrt() * reading.sigma);
        assert!((c.beta - peak).abs() < 1e-9 * peak);
    }

    #[test]
    fn other_returns_are_not() {
        // A side at 0.30 is wider than any box.
        assert!(component([-0.45, -0.3], [-0.3, 0.08], [-0.3, 0.08]).is_none());
        // At 0.10, narrower than any box.
        assert!(component([-0.25, -0.3], [-0.1, 0.08], [-0.1, 0.08]).is_none());
        // Deeper than any box.
        assert!(component([-0.35, -0.3], [-0.2, 0.25], [-0.2, 0.25]).is_none());
        // On the front line (a front-face hit), and 1 cm behind it.
        assert!(component([-0.35, -0.3], [-0.2, 0.0], [-0.2, 0.0]).is_none());
        assert!(component([-0.35, -0.3], [-0.2, 0.01], [-0.2, 0.01]).is_none());
        // A ray moving away from the corner cannot meet the far side from
        // outside the box.
        assert!(component([0.05, -0.3], [-0.2, 0.08], [-0.2, 0.08]).is_none());
    }

    #[test]
    fn only_returns_from_behind_the_target_line_can_be_the_far_side() {
        // The same far-side hit, with the target's line 7 cm further back
        // (the occluder in front of it): 1 cm behind the line, not enough.
        let (frame, mut far, params) = setup();
        far.origin = Point2::new(0.3, 0.07);
        let laser = Point2::new(-0.35, -0.3);
        let d = (Point2::new(-0.2, 0.08) - laser).normalize();
        let reading = params.reading(0.15_f64.hypot(0.38));
        assert!(!far.reachable(&laser, &d, &reading));
        let fr = frame.ray(&d, params.hit_var);
        let (k, j) = frame.anchor(&Point2::origin(), &laser);
        assert!(far.component(&fr, k, j, &reading).is_some());
        far.origin = Point2::new(0.3, 0.05);
        assert!(far.reachable(&laser, &d, &reading));
        // No return is never the far side's.
        assert!(!far.reachable(&laser, &d, &params.reading(1.0)));
    }
}
