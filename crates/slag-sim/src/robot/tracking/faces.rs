//! One face of a box met by one ray: the expected range, where along the
//! face the ray crosses it, how both spread over a grid cell, and the
//! probability that the ray enters the box through the face.
//!
//! A face is anchored at the box's known corner `C` and runs along the
//! unit `t` (away from the corner) for an unknown length `ℓ ~ U[ℓ_min,
//! ℓ_max]` (the box's width or depth); `n` is its unit normal into the box.
//! A ray from the laser `L` along the unit `d` meets the face's line, when
//! `d·n > 0` and `L` is outside (`(C − L)·n > 0`), at
//!
//! ```text
//! μ = (C − L)·n / (d·n),       c = (L + μ d − C)·t     (range, face coordinate).
//! ```
//!
//! **Cell spread.** Within a grid cell the anchor moves along the target's
//! `e₁` and `e₂` and (for the occluder) the face turns about `C`; to first
//! order `μ` and `c` move by
//!
//! ```text
//! ∂μ/∂v = (v·n)/(d·n),  ∂c/∂v = ∂μ/∂v (d·t) − v·t   (anchor moved by v)
//! ∂μ/∂φ = ±c/(d·n),     ∂c/∂φ = ∂μ/∂φ (d·t)         (turned by φ about C)
//! ```
//!
//! and a coordinate uniform over a cell of width `h` has variance `h²/12`,
//! so the range spreads over the cell with `Var μ = Σ_j (∂μ/∂w_j)² h_j²/12`
//! (taken as a uniform `μ ± Δ`, `Δ = √(3 Var μ)`, in the beam model), and
//! likewise `Var c`. Two
//! simplifications keep both fixed per ray direction (so the fast path can
//! share them across cells): the turn's lever arm `c` in `Var μ` is the
//! face's RMS lever arm `ℓ̄/√3` (`ℓ̄` the middle of its length range; the
//! turn's share of `σ` is below 2 % for the default grid), and `Var c` omits
//! the turn, which does not move the crossing point at the corner `c = 0`,
//! the only place where `Var c` matters (the far end's ramp is the size
//! prior's, ten times wider).
//!
//! **Coverage.** The ray enters through the face when `0 ≤ c ≤ ℓ`. Over a
//! cell, `c` is taken as uniform with variance `Var c` (exact when one
//! coordinate dominates): `P(c ≥ 0)` is a linear ramp of width
//! `√(12 Var c)` around 0. Over the size prior, `P(c ≤ ℓ)` falls linearly
//! from 1 at `ℓ_min` to 0 at `ℓ_max` (widened to the cell ramp's width if
//! that is larger). The product is the face's `q`.

use nalgebra::{Point2, Vector2};

use super::beam::{Component, RayReading, Spread};

/// Rays this close to parallel to a face (`d·n`) do not see it.
const GRAZING: f64 = 1e-9;

/// The unknown length of a face: uniform over `[certain, max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Extent {
    /// Length the face certainly has (m).
    pub certain: f64,
    /// Length it has at most (m).
    pub max: f64,
    /// Whether a ray takes the length at its most favourable for its own
    /// reading ([`Extent::given`]) instead of averaging over the prior.
    pub profile: bool,
}

impl Extent {
    /// A face of length uniform over `[certain, max]`, averaged over.
    pub const fn uniform(certain: f64, max: f64) -> Self {
        Self {
            certain,
            max,
            profile: false,
        }
    }

    /// The length a ray with `reading` uses. Averaged over the prior, each
    /// ray and each scan multiplies in its own `P(ℓ ≥ c)`, although `ℓ` is
    /// one unknown shared by all of them: the product sharpens scan after
    /// scan into a preference for the shortest box the readings allow,
    /// where the evidence only says which lengths are possible. With
    /// `profile`, a ray that returns takes the face as long as it can be
    /// (`max`), a no return as short as it can be (`certain`): the reading
    /// decides where the face ends, so a state is never favoured for where
    /// its far edge falls between `certain` and `max`, only ruled out when
    /// no admissible length explains a ray.
    #[inline]
    pub fn given(&self, reading: &RayReading) -> Extent {
        if !self.profile {
            return *self;
        }
        let length = if reading.no_return {
            self.certain
        } else {
            self.max
        };
        Extent {
            certain: length,
            max: length,
            profile: true,
        }
    }
}

/// Variances of the face anchor's moves within one grid cell.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct CellSpread {
    /// Of its coordinate along the target's `e₁` (m²).
    pub along: f64,
    /// Of its coordinate along the target's `e₂` (m²).
    pub normal: f64,
    /// Of the face's orientation (rad²).
    pub rotation: f64,
}

/// A face's directions, the target frame and the cell spread.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FaceFrame {
    /// Along the face, away from the anchor corner.
    pub t: Vector2<f64>,
    /// Normal into the box.
    pub n: Vector2<f64>,
    /// The target's `e₁`, `e₂` (the directions the anchor moves along).
    pub e1: Vector2<f64>,
    /// See `e1`.
    pub e2: Vector2<f64>,
    /// Cell spread of the anchor.
    pub spread: CellSpread,
    /// The face's unknown length.
    pub extent: Extent,
    /// Whether the cell's `dy` and `dθ` offsets are marginalised once per
    /// scan (see `offset`) instead of spreading this face's range per ray:
    /// then only the `e₁` spread widens the range (the coverage keeps all).
    pub common_offset: bool,
}

impl FaceFrame {
    /// The anchor's coordinates `(k, j) = ((C − L)·n, (C − L)·t)`.
    #[inline]
    pub fn anchor(&self, corner: &Point2<f64>, laser: &Point2<f64>) -> (f64, f64) {
        let v = corner - laser;
        (v.dot(&self.n), v.dot(&self.t))
    }

    /// The constants of ray direction `d`.
    pub fn ray(&self, d: &Vector2<f64>, hit_var: f64) -> FaceRay {
        let dn = d.dot(&self.n);
        if dn.is_nan() || dn <= GRAZING {
            return FaceRay::INVISIBLE;
        }
        let inv = 1.0 / dn;
        let dt = d.dot(&self.t);
        let sp = &self.spread;
        let g1 = self.e1.dot(&self.n) * inv;
        let g2 = self.e2.dot(&self.n) * inv;
        let c1 = g1 * dt - self.e1.dot(&self.t);
        let c2 = g2 * dt - self.e2.dot(&self.t);
        // |∂μ/∂φ| = |c|/(d·n) with the RMS lever arm c² = ℓ̄²/3.
        let lever = 0.5 * (self.extent.certain + self.extent.max);
        let lever2 = lever * lever / 3.0;
        let range_var = if self.common_offset {
            g1 * g1 * sp.along
        } else {
            g1 * g1 * sp.along + g2 * g2 * sp.normal + inv * inv * lever2 * sp.rotation
        };
        FaceRay {
            visible: true,
            inv,
            dt,
            dmu_dy: g2,
            // The uniform with the spread's variance: half-width √(3 Var).
            spread: Spread::new((3.0 * range_var).sqrt(), hit_var.sqrt()),
            c_var: c1 * c1 * sp.along + c2 * c2 * sp.normal,
            extent: self.extent,
        }
    }
}

/// A face's constants for one ray direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FaceRay {
    /// Whether the ray can see the face (`d·n > 0`).
    pub visible: bool,
    /// `1/(d·n)`.
    pub inv: f64,
    /// `d·t`.
    pub dt: f64,
    /// `∂μ/∂dy = (e₂·n)/(d·n)`: how the range moves with the anchor's
    /// offset along the target's `e₂`.
    pub dmu_dy: f64,
    /// The range's spread over a cell (a uniform of the spread's variance).
    pub spread: Spread,
    /// `Var c` (m²): the crossing coordinate's cell spread.
    pub c_var: f64,
    /// The face's unknown length.
    pub extent: Extent,
}

impl FaceRay {
    /// A face the ray cannot see.
    pub const INVISIBLE: FaceRay = FaceRay {
        visible: false,
        inv: 0.0,
        dt: 0.0,
        dmu_dy: 0.0,
        spread: Spread {
            half_width: 0.0,
            norm: 0.0,
        },
        c_var: 0.0,
        extent: Extent::uniform(0.0, 0.0),
    };

    /// The face's component for the anchor `(k, j)` (see
    /// [`FaceFrame::anchor`]) and the ray's reading.
    #[inline]
    pub fn component(&self, k: f64, j: f64, reading: &RayReading) -> Component {
        if !(self.visible && k > 0.0) {
            return Component::NONE;
        }
        let mu = k * self.inv;
        let q = coverage(mu * self.dt - j, self.c_var, &self.extent.given(reading));
        if q <= 0.0 || q.is_nan() {
            return Component::NONE;
        }
        Component {
            q,
            mu,
            beta: reading.beta(mu, &self.spread),
        }
    }

    /// `∂μ/∂dθ` at range `mu` for the anchor coordinate `j` (see
    /// [`FaceFrame::anchor`]) of a face whose `t` turns toward `−n` as `dθ`
    /// grows (the occluder's front face, `t = −f₁`, `n = f₂`): the crossing
    /// point `c = μ (d·t) − j` moves by `−c dθ` along `n`.
    #[inline]
    pub fn dmu_dtheta(&self, mu: f64, j: f64) -> f64 {
        -(mu * self.dt - j) * self.inv
    }

    /// The range `μ`, its spread's half-width `Δ` and the coverage `q` for
    /// the anchor `(k, j)`, or `None` if the ray cannot see the face.
    pub fn range(&self, k: f64, j: f64) -> Option<(f64, f64, f64)> {
        if !(self.visible && k > 0.0) {
            return None;
        }
        let mu = k * self.inv;
        let q = coverage(mu * self.dt - j, self.c_var, &self.extent);
        Some((mu, self.spread.half_width, q))
    }
}

/// `P(0 ≤ c ≤ ℓ)` with `c` spread uniformly with variance `c_var` and
/// `ℓ ~ U[certain, max]` (see the module documentation).
#[inline]
pub(crate) fn coverage(c: f64, c_var: f64, extent: &Extent) -> f64 {
    let w2 = 12.0 * c_var;
    let near = if c * c >= 0.25 * w2 {
        if c >= 0.0 { 1.0 } else { 0.0 }
    } else {
        c / w2.sqrt() + 0.5
    };
    if near == 0.0 {
        return 0.0;
    }
    let span = extent.max - extent.certain;
    let d = 0.5 * (extent.certain + extent.max) - c;
    let span2 = span * span;
    let width2 = span2.max(w2);
    let far = if d * d >= 0.25 * width2 {
        if d >= 0.0 { 1.0 } else { 0.0 }
    } else {
        let width = if span2 >= w2 { span } else { w2.sqrt() };
        d / width + 0.5
    };
    near * far
}

#[cfg(test)]
mod tests {
    use super::*;

    const EXTENT: Extent = Extent::uniform(0.12, 0.25);

    /// With `profile`, a return lets the face reach `max` and a no return
    /// ends it at `certain`: a ray between them is explained either way,
    /// so its coverage no longer depends on where in `[certain, max]` the
    /// crossing falls; outside, nothing changes.
    #[test]
    fn a_profiled_width_follows_the_reading() {
        let config = crate::ScenarioConfig::default();
        let beam = super::super::beam::BeamParams::new(&config);
        let (hit, miss) = (beam.reading(0.5), beam.reading(10.0));
        assert!(!hit.no_return && miss.no_return);
        let profiled = Extent {
            profile: true,
            ..EXTENT
        };
        assert_eq!(EXTENT.given(&hit), EXTENT);
        for c in [0.13, 0.185, 0.24] {
            assert_eq!(coverage(c, 0.0, &profiled.given(&hit)), 1.0, "c = {c}");
            assert_eq!(coverage(c, 0.0, &profiled.given(&miss)), 0.0, "c = {c}");
            let averaged = coverage(c, 0.0, &EXTENT);
            assert!(averaged > 0.0 && averaged < 1.0);
        }
        for (c, q) in [(0.05, 1.0), (0.3, 0.0)] {
            assert_eq!(coverage(c, 0.0, &profiled.given(&hit)), q);
            assert_eq!(coverage(c, 0.0, &profiled.given(&miss)), q);
        }
    }

    #[test]
    fn coverage_is_the_cell_ramp_times_the_size_prior() {
        let h = 0.012; // a cell 1.2 cm wide
        let var = h * h / 12.0;
        assert_eq!(coverage(-0.007, var, &EXTENT), 0.0);
        assert!((coverage(0.0, var, &EXTENT) - 0.5).abs() < 1e-12);
        assert!((coverage(0.003, var, &EXTENT) - 0.75).abs() < 1e-12);
        assert_eq!(coverage(0.1, var, &EXTENT), 1.0);
        // Half way through the unknown width.
        assert!((coverage(0.185, var, &EXTENT) - 0.5).abs() < 1e-12);
        assert!((coverage(0.22, var, &EXTENT) - 0.03 / 0.13).abs() < 1e-12);
        assert_eq!(coverage(0.26, var, &EXTENT), 0.0);
        // No spread: a step at 0.
        assert_eq!(coverage(0.0, 0.0, &EXTENT), 1.0);
        assert_eq!(coverage(-1e-12, 0.0, &EXTENT), 0.0);
        // A fixed size: a step at it, ramped over the cell.
        let fixed = Extent::uniform(0.2, 0.2);
        assert!((coverage(0.2, var, &fixed) - 0.5).abs() < 1e-12);
        assert_eq!(coverage(0.2 + 1e-12, 0.0, &fixed), 0.0);
    }

    #[test]
    fn range_and_spread_of_a_face_straight_ahead() {
        // A face along x at y = 0.5, anchored at the origin's x, seen from
        // (0.1, 0) along a ray 10° to the left.
        let frame = FaceFrame {
            t: Vector2::x(),
            n: Vector2::y(),
            e1: Vector2::x(),
            e2: Vector2::y(),
            spread: CellSpread {
                along: 1e-4 / 12.0,
                normal: 4e-4 / 12.0,
                rotation: 0.0,
            },
            extent: EXTENT,
            common_offset: false,
        };
        let a = 10f64.to_radians();
        let d = Vector2::new(-a.sin(), a.cos());
        let laser = Point2::new(0.1, 0.0);
        let ray = frame.ray(&d, 1e-4);
        let (k, j) = frame.anchor(&Point2::new(0.0, 0.5), &laser);
        let (mu, half_width, q) = ray.range(k, j).unwrap_or((0.0, 0.0, 0.0));
        assert!((mu - 0.5 / a.cos()).abs() < 1e-12);
        // A cell 2 cm deep spreads the range over 2 cm / cos a.
        let expected = 0.01 / a.cos();
        assert!(
            (half_width - expected).abs() < 1e-12,
            "{half_width} vs {expected}"
        );
        assert_eq!(q, 1.0); // crosses at c = 0.1 − 0.5 tan 10° = 0.012 > ramp
        // The ray cannot see the face from behind it.
        assert!(frame.ray(&-d, 1e-4).range(k, j).is_none());
    }
}
