//! The occluder's width as one unknown per cell, shared by every ray and
//! scan (`filter.beam.shared_occluder_width`).
//!
//! Taken in profile (`Extent::given`, `far_side`), the occluder's width is
//! chosen per ray at its most favourable for that ray's reading: a return
//! lets the front face reach the largest width, a no return ends it at the
//! smallest, and a far side is placed wherever a reading behind the line
//! puts it. Rays of one scan may so take widths that no one box has (a
//! return at 20 cm along the face beside a no return at 14 cm, far sides
//! at 13 and 17 cm), and no cell is ever charged for it (hard seed 8's
//! belief goes to the wrong end of the pair while the paddle is beside the
//! occluder's end, see `far_side`).
//!
//! Here the front face's end `E` — its coordinate along the face from the
//! cell's corner — is one unknown. Its prior is the width's, `U[ℓ_min,
//! ℓ_max]`, widened by the corner's own offset within the cell (its `s`
//! and `dx` bins, taken as one uniform `δ ~ U[−a, a]` of the same
//! variance: `E = ℓ − δ` has a trapezoidal prior). Given `E`, each ray's
//! ratio is a step function of `E`: a ray crossing the front line at `c`
//! meets the front face when `E ≥ c` (ratio `b`), else what lies beyond
//! (ratio `a`: nothing, or the far side, the side at `E`, which a ray
//! moving toward the corner meets at the reading's range when `E` is the
//! reading's own coordinate `E* = z (d·t) − j`: a box of the uniform with
//! the hit noise's variance, `E* ± √3 σ |d·t|`). A scan's log-likelihood
//! is therefore piecewise constant in `E`, with a step at each such
//! crossing, and its factor for the cell is the exact integral
//!
//! ```text
//! F = ∫ Π_r ρ_r(E)/ρ_r^profile p(E | earlier scans) dE
//! ```
//!
//! (dividing by the profile ratio, which the rest of the likelihood holds,
//! replaces it). **Across scans** ([`WidthMemory`], kept with the
//! occluder-offset memory) each cell keeps the interval of `E` its scans
//! since the last push allow — where their log-likelihood is within
//! [`KEEP_NATS`] of its best — and takes `p(E | earlier)` as the prior
//! restricted to it. That is exact when the pieces kept have one value
//! (readings that agree: returns below the end, no returns beyond it) and
//! an approximation otherwise: measured on the two scans of the tracking
//! model's memory test (every third cell of the default grid), the two
//! factors differ from the integral over both scans at once by a median
//! of 0.001 nats, but by 0.40 at the 90th percentile, 3.3 at the 99th and
//! 5.2 at most (a first scan whose kept pieces differ by nats, taken as
//! flat). The interval only shrinks, so a cell pays once for pinning the
//! end, not on every scan.
//!
//! **Which rays.** Only the occluder's own: a ray the target also
//! reaches in the cell (a paired ray, see `fast`) keeps the per-ray
//! profile model. The occluder's `dy`, `dθ` offset sums (see `offset`)
//! keep the profile's responsibilities, and the crossing `c` is taken at
//! the cell's `dy` and `dθ` centre. **Left out**, as in the profile model:
//! a no return that the far side at `E` would have stopped.
//!
//! Measured (docs/measurements.md, 2026-12-23): no better than the profile
//! model on held-out hard seeds (92 / 144 against 94 / 144) at 1.9× the
//! filtering, so off by default.

use super::beam::{BoxComponents, Component, RayReading, box_ratio, exclusive};
use super::faces::FaceRay;
use super::far_side::FarSide;

/// Pieces of `E` whose log-likelihood is within this many nats of the best
/// stay in a cell's remembered interval (`ln 100`: a piece left out is
/// less than 1 % as likely, per unit of prior, as the best).
pub(crate) const KEEP_NATS: f64 = 4.605_170_185_988_091;

/// The front face's end `E`'s prior and the box depth's range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SharedWidth {
    /// The width prior `[min, max]` (m).
    min: f64,
    max: f64,
    /// Half-width of the corner's offset within a cell (m).
    offset: f64,
    /// The box depth's range (m).
    depth_min: f64,
    depth_max: f64,
}

/// One ray's occluder at one cell: its front face's and side face's
/// constants (for the ray's direction) and anchors (`FaceFrame::anchor`),
/// and its far side if the reading can be the profile model's
/// (`FarSide::reachable`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct OccluderRay<'a> {
    pub front: &'a FaceRay,
    pub anchor: (f64, f64),
    pub side: &'a FaceRay,
    pub side_anchor: (f64, f64),
    pub far: Option<&'a FarSide>,
}

impl OccluderRay<'_> {
    /// The occluder's components on the ray in the profile model: its
    /// front and side faces, or the far side in their place.
    #[inline]
    pub fn profile(&self, reading: &RayReading) -> BoxComponents {
        let (k, j) = self.anchor;
        match self
            .far
            .and_then(|far| far.component(self.front, k, j, reading))
        {
            Some(far) => [Component::NONE, far],
            None => {
                let (ks, js) = self.side_anchor;
                exclusive([
                    self.front.component(k, j, reading),
                    self.side.component(ks, js, reading),
                ])
            }
        }
    }
}

/// One step of a ray's log-ratio in `E`: `+delta` from `at` on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Step {
    pub at: f64,
    pub delta: f64,
    pub ray: usize,
}

impl SharedWidth {
    /// Widths uniform over `[min, max]`, corners offset within a cell by
    /// up to `offset` either way, depths within `[depth_min, depth_max]`
    /// (the caller has checked `min ≤ max`, `offset ≥ 0`).
    pub fn new(min: f64, max: f64, offset: f64, depth_min: f64, depth_max: f64) -> Self {
        Self {
            min,
            max,
            offset,
            depth_min,
            depth_max,
        }
    }

    /// The support of `E`'s prior.
    pub fn support(&self) -> (f64, f64) {
        (self.min - self.offset, self.max + self.offset)
    }

    /// `P(E ≤ x)` under the prior.
    pub fn cdf(&self, x: f64) -> f64 {
        let span = self.max - self.min;
        if span <= 0.0 && self.offset <= 0.0 {
            return if x >= self.min { 1.0 } else { 0.0 };
        }
        if self.offset <= 0.0 {
            return ((x - self.min) / span).clamp(0.0, 1.0);
        }
        if span <= 0.0 {
            return ((x - self.min + self.offset) / (2.0 * self.offset)).clamp(0.0, 1.0);
        }
        // ∫ F_W over (−∞, y]: F_W the width's CDF.
        let g = |y: f64| {
            if y <= self.min {
                0.0
            } else if y <= self.max {
                let t = y - self.min;
                t * t / (2.0 * span)
            } else {
                0.5 * span + (y - self.max)
            }
        };
        ((g(x + self.offset) - g(x - self.offset)) / (2.0 * self.offset)).clamp(0.0, 1.0)
    }

    /// The prior's mass on `[lo, hi]`.
    #[inline]
    pub fn mass(&self, lo: f64, hi: f64) -> f64 {
        (self.cdf(hi) - self.cdf(lo)).max(0.0)
    }

    /// Adds ray `ray` of the occluder alone (`occluder`, with `reading`)
    /// to `out`: its log-ratio `ln ρ(E)/ρ^profile` below every step into
    /// the base, and its steps. Returns `false`, adding nothing, when `E`
    /// cannot change the ratio (the ray crosses the front line within every
    /// admissible width, or beyond every one moving away from the corner).
    #[inline]
    pub fn add_ray(
        &self,
        ray: usize,
        occluder: &OccluderRay<'_>,
        reading: &RayReading,
        out: &mut WidthSteps,
    ) -> bool {
        let (front, side) = (occluder.front, occluder.side);
        let ((k, j), (ks, js)) = (occluder.anchor, occluder.side_anchor);
        if !(front.visible && k > 0.0) {
            return false;
        }
        let mu = k * front.inv;
        let c = mu * front.dt - j;
        // The profile's coverage ramps over the cell's `Var c`: keep the
        // profile wherever it is certain the ray meets (misses) the face.
        let ramp = (12.0 * front.c_var).sqrt();
        let (lo, hi) = self.support();
        let toward = front.dt < 0.0;
        if c < lo - ramp || (!toward && c > hi + ramp) {
            return false;
        }
        let profile = box_ratio(&occluder.profile(reading));
        let side_c = side.component(ks, js, reading);
        let met = exclusive([
            Component {
                q: 1.0,
                mu,
                beta: reading.beta(mu, &front.spread),
            },
            side_c,
        ]);
        let beyond = 1.0 + side_c.q * side_c.beta;
        let la = (beyond / profile).ln();
        let lb = (box_ratio(&met) / profile).ln();
        out.base += la;
        out.sorted = false;
        out.rays.push((ray, la));
        out.steps.push(Step {
            at: c,
            delta: lb - la,
            ray,
        });
        // The far side at `E` meets the reading when `E` is its coordinate.
        let rest = 1.0 - side_c.q;
        if toward && !reading.no_return && rest > 0.0 {
            let e_star = reading.z * front.dt - j;
            let depth = reading.z / front.inv - k;
            let half = 3.0_f64.sqrt() * reading.sigma * front.dt.abs();
            let (from, to) = (e_star - half, (e_star + half).min(c));
            if depth > 0.0 && depth <= self.depth_max && from < to {
                // The uniform of the hit noise's variance: density 1/(2√3 σ).
                let density = 1.0 / (2.0 * 3.0_f64.sqrt() * reading.sigma);
                let delta = (1.0 + rest * reading.kappa * density / beyond).ln();
                out.steps.push(Step {
                    at: from,
                    delta,
                    ray,
                });
                out.steps.push(Step {
                    at: to,
                    delta: -delta,
                    ray,
                });
            }
        }
        true
    }
}

/// One position's (or state's) width evidence from a scan: the
/// log-ratio below every step, the steps, and each ray's share of the
/// base.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct WidthSteps {
    pub base: f64,
    pub steps: Vec<Step>,
    pub rays: Vec<(usize, f64)>,
    /// Whether the steps are in order.
    sorted: bool,
}

/// What [`WidthSteps::evaluate`] finds: the scan's factor and the interval
/// of `E` kept.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct WidthUpdate {
    pub ln_factor: f64,
    pub interval: (f64, f64),
}

impl WidthSteps {
    /// Forgets every ray.
    pub fn clear(&mut self) {
        self.base = 0.0;
        self.steps.clear();
        self.rays.clear();
        self.sorted = false;
    }

    /// Whether any ray depends on `E`.
    pub fn any(&self) -> bool {
        !self.rays.is_empty()
    }

    /// Puts the steps in order of `E` (ties by ray, then size: the same
    /// order whatever order the rays were added in).
    pub fn sort(&mut self) {
        self.steps.sort_by(|a, b| {
            a.at.total_cmp(&b.at)
                .then(a.ray.cmp(&b.ray))
                .then(a.delta.total_cmp(&b.delta))
        });
        self.sorted = true;
    }

    /// The scan's factor `ln ∫_I e^{v(E)} p(E) dE / P(I)` over the
    /// remembered interval `I = interval`, leaving out the rays for which
    /// `skip` holds, and the interval kept: the hull of the pieces of `I`
    /// within [`KEEP_NATS`] of the best. `I` empty (of no prior mass) is
    /// taken as the whole support.
    pub fn evaluate(
        &mut self,
        width: &SharedWidth,
        interval: (f64, f64),
        skip: impl Fn(usize) -> bool,
    ) -> WidthUpdate {
        if !self.sorted {
            self.sort();
        }
        let (mut lo, mut hi) = interval;
        if width.mass(lo, hi) <= 0.0 {
            (lo, hi) = width.support();
        }
        let base = self.base
            - self
                .rays
                .iter()
                .filter(|(r, _)| skip(*r))
                .map(|(_, la)| la)
                .sum::<f64>();
        // The pieces of [lo, hi] between steps, with their values.
        let mut pieces: Vec<(f64, f64, f64)> = Vec::new();
        let mut v = base;
        let mut from = lo;
        for s in self.steps.iter().filter(|s| !skip(s.ray)) {
            if s.at <= lo {
                v += s.delta;
                continue;
            }
            if s.at >= hi {
                break;
            }
            if s.at > from {
                pieces.push((from, s.at, v));
                from = s.at;
            }
            v += s.delta;
        }
        pieces.push((from, hi, v));
        let best = pieces
            .iter()
            .filter(|p| width.mass(p.0, p.1) > 0.0)
            .map(|p| p.2)
            .fold(f64::NEG_INFINITY, f64::max);
        if !best.is_finite() {
            return WidthUpdate {
                ln_factor: 0.0,
                interval: (lo, hi),
            };
        }
        let mut total = 0.0;
        let (mut keep_lo, mut keep_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &(a, b, value) in &pieces {
            let mass = width.mass(a, b);
            if mass <= 0.0 {
                continue;
            }
            total += (value - best).exp() * mass;
            if value >= best - KEEP_NATS {
                keep_lo = keep_lo.min(a);
                keep_hi = keep_hi.max(b);
            }
        }
        WidthUpdate {
            ln_factor: best + (total / width.mass(lo, hi)).ln(),
            interval: (keep_lo, keep_hi),
        }
    }
}

/// Each grid cell's interval of the occluder's front-face end `E` given the
/// scans since it was cleared, indexed by the cell's slot (held and
/// cleared by `offset::OffsetMemory` with its own entries).
#[derive(Debug, Clone, Default)]
pub(crate) struct WidthMemory {
    entries: Vec<(f64, f64, u32)>,
}

impl WidthMemory {
    /// Makes room for `cells` cells (forgetting everything if the count
    /// changed); entries read as cleared unless written in `epoch`.
    pub fn ensure(&mut self, cells: usize, epoch: u32) {
        if self.entries.len() != cells {
            self.entries = vec![(0.0, 0.0, epoch.wrapping_sub(1)); cells];
        }
    }

    /// Marks every slot cleared (after the epoch counter wrapped).
    pub fn invalidate_all(&mut self, epoch: u32) {
        self.entries
            .iter_mut()
            .for_each(|e| e.2 = epoch.wrapping_sub(1));
    }

    /// Forgets slot `slot` (nothing if out of range).
    pub fn forget(&mut self, slot: usize, epoch: u32) {
        if let Some(e) = self.entries.get_mut(slot) {
            e.2 = epoch.wrapping_sub(1);
        }
    }

    /// Slot `slot`'s interval, or the whole support if cleared or out of
    /// range.
    pub fn interval(&self, slot: usize, epoch: u32, width: &SharedWidth) -> (f64, f64) {
        match self.entries.get(slot) {
            Some(&(lo, hi, e)) if e == epoch => (lo, hi),
            _ => width.support(),
        }
    }

    /// Records slot `slot`'s new interval (nothing if out of range).
    pub fn set(&mut self, slot: usize, epoch: u32, interval: (f64, f64)) {
        if let Some(e) = self.entries.get_mut(slot) {
            *e = (interval.0, interval.1, epoch);
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use nalgebra::{Point2, Vector2};

    use super::*;
    use crate::robot::tracking::beam::BeamParams;
    use crate::robot::tracking::faces::{CellSpread, Extent, FaceFrame};

    /// A front face along `−x` from the corner at the origin (`t = −x`,
    /// normal `+y` into the box): a box of width `ℓ` occupies `x ∈ [−ℓ,
    /// 0]`, `y ∈ [0, depth]`, and its far side is the line `x = −ℓ`.
    fn frame() -> FaceFrame {
        FaceFrame {
            t: Vector2::new(-1.0, 0.0),
            n: Vector2::new(0.0, 1.0),
            e1: Vector2::new(1.0, 0.0),
            e2: Vector2::new(0.0, 1.0),
            spread: CellSpread::default(),
            extent: Extent {
                certain: 0.12,
                max: 0.25,
                profile: true,
            },
            common_offset: false,
        }
    }

    fn params() -> BeamParams {
        BeamParams {
            hit_var: 1e-4,
            outlier_weight: 0.05,
            no_return_probability: 0.1,
            max_range: 1.5,
        }
    }

    /// The occluder's front face alone (its side faces away from the
    /// lasers of these tests; no far side in the profile).
    fn alone(front: &FaceRay, anchor: (f64, f64)) -> OccluderRay<'_> {
        OccluderRay {
            front,
            anchor,
            side: &FaceRay::INVISIBLE,
            side_anchor: (0.0, 0.0),
            far: None,
        }
    }

    /// Widths over [0.12, 0.25], corners offset by up to 1.2 cm, depths
    /// over [0.1, 0.3].
    fn width() -> SharedWidth {
        SharedWidth::new(0.12, 0.25, 0.012, 0.1, 0.3)
    }

    /// The noiseless range from `laser` along `d` to the box `ell` wide
    /// and 0.2 deep (front face `y = 0`, far side `x = −ℓ`; the side at
    /// the corner faces away from lasers on the left), or the maximum.
    fn range(laser: Point2<f64>, d: Vector2<f64>, ell: f64, max: f64) -> f64 {
        let mut best = max;
        if d.y > 0.0 {
            let t = -laser.y / d.y;
            if t > 0.0 && (-ell..=0.0).contains(&(laser.x + t * d.x)) {
                best = best.min(t);
            }
        }
        if d.x > 0.0 {
            let t = (-ell - laser.x) / d.x;
            if t > 0.0 && (0.0..=0.2).contains(&(laser.y + t * d.y)) {
                best = best.min(t);
            }
        }
        best
    }

    /// The width evidence of a fan of 60 rays from `laser` over the box
    /// `ell` wide (the profile taken without a far side); the crossings of
    /// the front line of the rays that returned from it and of those that
    /// did not.
    fn scan(laser: Point2<f64>, ell: f64) -> WidthSteps {
        let (frame, params, width) = (frame(), params(), width());
        let mut steps = WidthSteps::default();
        for i in 0..60 {
            // From straight ahead (+y) turning right (toward +x).
            let a = std::f64::consts::FRAC_PI_2 - 1.2 * i as f64 / 59.0;
            let d = Vector2::new(a.cos(), a.sin());
            let reading = params.reading(range(laser, d, ell, params.max_range));
            let front = frame.ray(&d, params.hit_var);
            let anchor = frame.anchor(&Point2::origin(), &laser);
            width.add_ray(i, &alone(&front, anchor), &reading, &mut steps);
        }
        steps
    }

    /// The prior of the front face's end is the width's uniform widened by
    /// the corner's uniform offset: against a direct double sum.
    #[test]
    fn the_end_has_the_trapezoid_prior() {
        let w = width();
        let n = 2000;
        for x in [0.1, 0.11, 0.125, 0.18, 0.245, 0.26, 0.27] {
            let mut inside = 0usize;
            for i in 0..n {
                let ell = 0.12 + 0.13 * (i as f64 + 0.5) / n as f64;
                for k in 0..n {
                    let delta = -0.012 + 0.024 * (k as f64 + 0.5) / n as f64;
                    inside += usize::from(ell - delta <= x);
                }
            }
            let direct = inside as f64 / (n * n) as f64;
            assert!(
                (w.cdf(x) - direct).abs() < 2e-3,
                "{x}: {} vs {direct}",
                w.cdf(x)
            );
        }
        assert_eq!(w.support(), (0.108, 0.262));
        assert_eq!(w.mass(0.0, 1.0), 1.0);
    }

    /// A noiseless scan that sees the front face's end and the far side
    /// keeps an interval around the true end (to a ray's spacing and the
    /// far side's noise), for widths across the prior.
    #[test]
    fn a_scan_of_the_far_end_finds_the_end() {
        let w = width();
        for ell in [0.125, 0.175, 0.205, 0.245] {
            let mut steps = scan(Point2::new(-ell - 0.15, -0.3), ell);
            assert!(steps.any());
            let update = steps.evaluate(&w, w.support(), |_| false);
            let (lo, hi) = update.interval;
            assert!(lo <= ell && ell <= hi, "{ell}: {lo}..{hi}");
            assert!(hi - lo < 0.02, "{ell}: {lo}..{hi}");
        }
    }

    /// A second scan from elsewhere narrows the interval further, and on
    /// this scene the two factors add up to the factor of both scans'
    /// evidence at once to 0.05 nats (not in general: the memory takes the
    /// first scan's posterior as flat over the interval it keeps, see the
    /// module documentation; hard constraints alone are exact, see the next
    /// test).
    #[test]
    fn scans_of_the_end_follow_the_chain_rule() {
        let w = width();
        let ell = 0.205;
        let mut first = scan(Point2::new(-0.35, -0.3), ell);
        let mut second = scan(Point2::new(-0.4, -0.25), ell);
        let one = first.evaluate(&w, w.support(), |_| false);
        let two = second.evaluate(&w, one.interval, |_| false);
        assert!(two.interval.0 >= one.interval.0 && two.interval.1 <= one.interval.1);
        let mut both = first.clone();
        both.base += second.base;
        both.steps.extend(second.steps.iter().map(|s| Step {
            ray: s.ray + 60,
            ..*s
        }));
        both.rays
            .extend(second.rays.iter().map(|&(r, la)| (r + 60, la)));
        both.sort();
        let joint = both.evaluate(&w, w.support(), |_| false);
        assert!(
            (one.ln_factor + two.ln_factor - joint.ln_factor).abs() < 0.05,
            "{} + {} vs {}",
            one.ln_factor,
            two.ln_factor,
            joint.ln_factor
        );
        // Leaving out the second scan's rays is the first scan alone.
        let alone = both.evaluate(&w, w.support(), |r| r >= 60);
        assert!((alone.ln_factor - one.ln_factor).abs() < 1e-9);
        assert_eq!(alone.interval, one.interval);
    }

    /// Hand-made hard constraints (a return at 0.15 that the front face
    /// must cover, a no return at 0.20 that it must not): the factor is the
    /// prior's mass between them, and the interval is that between them.
    #[test]
    fn hard_constraints_give_the_prior_mass_between_them() {
        let w = width();
        let mut steps = WidthSteps {
            base: -50.0,
            rays: vec![(0, -50.0), (1, 0.0)],
            steps: vec![
                Step {
                    at: 0.15,
                    delta: 50.0,
                    ray: 0,
                },
                Step {
                    at: 0.20,
                    delta: -50.0,
                    ray: 1,
                },
            ],
            ..WidthSteps::default()
        };
        let update = steps.evaluate(&w, w.support(), |_| false);
        assert!((update.ln_factor - w.mass(0.15, 0.20).ln()).abs() < 1e-12);
        assert_eq!(update.interval, (0.15, 0.20));
    }

    /// Rays that cross the front face within every admissible end, or
    /// beyond every one moving away from the corner, add nothing.
    #[test]
    fn rays_no_end_changes_add_nothing() {
        let (frame, params, w) = (frame(), params(), width());
        let mut steps = WidthSteps::default();
        // Whether the ray from `laser` toward `toward` reading `z` adds.
        let mut adds = |laser: Point2<f64>, toward: Point2<f64>, z: f64| {
            let d = (toward - laser).normalize();
            let front = frame.ray(&d, params.hit_var);
            let anchor = frame.anchor(&Point2::origin(), &laser);
            w.add_ray(0, &alone(&front, anchor), &params.reading(z), &mut steps)
        };
        // Toward x = −0.05 on the face (c = 0.05), returning from it.
        let (laser, hit) = (Point2::new(0.1, -0.3), Point2::new(-0.05, 0.0));
        assert!(!adds(laser, hit, (hit - laser).norm()));
        // From the right, moving away from the corner, past x = −0.4 (a
        // no return).
        assert!(!adds(Point2::new(0.5, -0.3), Point2::new(-0.4, 0.0), 1.5));
        // A ray whose crossing lies within the admissible ends does add.
        let (laser, hit) = (Point2::new(-0.1, -0.3), Point2::new(-0.18, 0.0));
        assert!(adds(laser, hit, (hit - laser).norm()));
        assert!(steps.any());
    }
}
