//! The log-likelihood of every cell centre of the filter's grid at once,
//! without ray-casting every cell on every ray.
//!
//! **Structure used.**
//! * The target's faces depend on `s` alone (`n_s` values: its front face
//!   is the fixed fitted line, so only where a ray crosses it relative to
//!   the corner depends on `s`); the occluder's on `(u = s + dx, dy, dθ)`
//!   alone, and with commensurate bins (the default `dx` bin is four `s`
//!   bins, the paper's two) `u` takes `n_s + 4(n_dx − 1)` evenly spaced
//!   values: 76 × 10 × 11 = 8 360 occluder configurations for the default
//!   44 000 cells (38 × 10 × 10 = 3 800 for the paper's 20 000).
//! * For fixed `(dθ, dy)` and ray, the crossing coordinate on a face is
//!   affine in `u`, so the `u` values whose face can cover the ray form an
//!   index range solved for directly; and the expected range is affine in
//!   `u` with a fixed variance, so the Gaussian factors along `u` follow
//!   `g_{m+1} = g_m R_m`, `R_{m+1} = R_m e^{−Δ²/Var}`: three `exp` per ray
//!   and face instead of one per configuration (started at the `u` nearest
//!   the reading, so nothing overflows).
//!
//! **Combination.** With `ρ_r` the ray ratio of [`super::beam`] and
//! `ρ_T` (`ρ_O`) the ratio with the target (occluder) alone, a ray only one
//! box reaches has `ρ_r` equal to that box's ratio, and a ray neither
//! reaches has `ρ_r = 1`, so
//!
//! ```text
//! Σ_r ln ρ_r = Σ_r ln ρ_T,r(s) + ln Π_r ρ_O,r(o) + ln Π_{r: both reach} ρ_r / (ρ_T,r ρ_O,r)
//! ```
//!
//! The first sum is precomputed per `s` bin, the product per occluder
//! configuration (one `ln`), and only the rays both boxes reach (~1–2 per
//! cell) are combined per cell. The occluder offset's sums (see `offset`)
//! follow the same split: accumulated per occluder configuration, with the
//! paired rays' responsibilities corrected per cell, and `ln F` computed
//! once per configuration unless a cell corrects it. Every per-ray quantity
//! comes from the same
//! functions as in [`super::generic`], so the two paths agree up to
//! rounding (tested to 1e-9).

use slag_core::belief::Grid;

use super::beam::{
    BoxComponents, Component, RayReading, box_ratio, exclusive, pair_ratio, reaches,
    second_front_term,
};
use super::faces::{FaceFrame, FaceRay};
use super::far_side::FarSide;
use super::generic::Rays;
use super::offset::{Observed, OffsetMemory, OffsetPrior, OffsetSums};
use super::scene::BoxFaces;
use super::width::{OccluderRay, SharedWidth, WidthSteps, WidthUpdate};

/// The most `(occluder position, ray)` records the fast path may keep
/// (64 bytes each, see [`Kept`]): 2²⁴, 1 GiB.
pub(crate) const MAX_KEPT_RECORDS: usize = 1 << 24;

/// Two values of `s + dx` closer than this (m) are one occluder position.
const SAME_U: f64 = 1e-12;

/// Tail factors below this are beyond the hit cutoff (`exp(−32) ≈
/// 1.3e-14`), so the recurrence stops there.
const TINY_GAUSS: f64 = 1e-15;

/// Running products are folded into a log beyond `[1/LIMIT, LIMIT]`.
const PRODUCT_LIMIT: f64 = 1e150;

/// The range of the occluder's corner over a grid's cells.
pub(crate) struct OccluderExtremes<'a> {
    /// `(min, max)` of `u = s + dx` (m).
    pub u: (f64, f64),
    /// `(min, max)` of `dy` (m).
    pub dy: (f64, f64),
    /// The orientations `dθ` (rad).
    pub dtheta: &'a [f64],
}

/// The grid's bin centres per dimension and the distinct occluder
/// positions `u = s + dx` with the `(s, dx)` bin pairs giving each.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct GridLayout {
    s: Vec<f64>,
    dx: Vec<f64>,
    dy: Vec<f64>,
    dtheta: Vec<f64>,
    u: Vec<f64>,
    /// The spacing of `u` when it is even (then the fast path bounds and
    /// recurs along `u`).
    u_step: Option<f64>,
    pairs: Vec<Vec<(usize, usize)>>,
    /// Per `(s, dx)` bin pair (index `i·n_dx + j`), its place in `pairs`
    /// read in order: the fast path visits the cells of one `(dθ, dy)` in
    /// that order, and per-cell state it keeps (the offset memory) is
    /// stored in visiting order, see [`GridLayout::slot`].
    pair_rank: Vec<usize>,
    /// Per `(s, dx)` bin pair (index `i·n_dx + j`), its occluder position
    /// `m` (the index into `u`).
    pair_position: Vec<usize>,
}

impl GridLayout {
    /// The smallest and largest occluder corner coordinates `u = s + dx`
    /// and `dy` over the cells, and the cells' orientations `dθ`.
    pub fn occluder_extremes(&self) -> OccluderExtremes<'_> {
        let span = |v: &[f64]| {
            v.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                    (lo.min(x), hi.max(x))
                })
        };
        OccluderExtremes {
            u: span(&self.u),
            dy: span(&self.dy),
            dtheta: &self.dtheta,
        }
    }

    /// The layout of a 4-D grid `(s, dx, dy, dθ)`.
    pub fn new(grid: &Grid) -> slag_core::Result<Self> {
        let s = grid.axis_centres(0)?;
        let dx = grid.axis_centres(1)?;
        let dy = grid.axis_centres(2)?;
        let dtheta = grid.axis_centres(3)?;
        let mut sums: Vec<(f64, usize, usize)> = s
            .iter()
            .enumerate()
            .flat_map(|(i, si)| dx.iter().enumerate().map(move |(j, dj)| (si + dj, i, j)))
            .collect();
        sums.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut u: Vec<f64> = Vec::new();
        let mut pairs: Vec<Vec<(usize, usize)>> = Vec::new();
        for (v, i, j) in sums {
            match (u.last(), pairs.last_mut()) {
                (Some(last), Some(group)) if (v - last).abs() <= SAME_U => group.push((i, j)),
                _ => {
                    u.push(v);
                    pairs.push(vec![(i, j)]);
                }
            }
        }
        let u_step = match u.as_slice() {
            [a, b, ..] => {
                let h = b - a;
                u.windows(2)
                    .all(|w| ((w[1] - w[0]) - h).abs() <= 1e-9 * h)
                    .then_some(h)
            }
            _ => None,
        };
        let mut pair_rank = vec![0; s.len() * dx.len()];
        for (rank, &(i, j)) in pairs.iter().flatten().enumerate() {
            pair_rank[i * dx.len() + j] = rank;
        }
        let mut pair_position = vec![0; s.len() * dx.len()];
        for (m, group) in pairs.iter().enumerate() {
            for &(i, j) in group {
                pair_position[i * dx.len() + j] = m;
            }
        }
        Ok(Self {
            s,
            dx,
            dy,
            dtheta,
            u,
            u_step,
            pairs,
            pair_rank,
            pair_position,
        })
    }

    /// The place of grid cell `cell` (flat index) in the fast path's
    /// visiting order: orientation `dθ` slowest, then `dy`, then the `(s,
    /// dx)` pairs by occluder position. Per-cell state read and written
    /// once per scan is kept in this order, so that a scan walks it
    /// front to back instead of striding across it (`None` beyond the
    /// grid).
    pub fn slot(&self, cell: usize) -> Option<usize> {
        let (n_dy, n_th) = (self.dy.len(), self.dtheta.len());
        let l = cell % n_th;
        let k = (cell / n_th) % n_dy;
        let pair = cell / (n_th * n_dy);
        let rank = self.pair_rank.get(pair)?;
        Some((l * n_dy + k) * self.pair_rank.len() + rank)
    }

    /// The number of distinct occluder positions `u = s + dx`.
    pub fn occluder_positions(&self) -> usize {
        self.u.len()
    }

    /// The number of distinct occluder configurations.
    pub fn occluder_configurations(&self) -> usize {
        self.u.len() * self.dy.len() * self.dtheta.len()
    }
}

/// An inclusive index range (`lo > hi`: empty).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Span {
    lo: usize,
    hi: usize,
}

impl Span {
    const EMPTY: Span = Span {
        lo: usize::MAX,
        hi: 0,
    };

    #[inline]
    fn add(&mut self, r: usize) {
        self.lo = self.lo.min(r);
        self.hi = self.hi.max(r);
    }

    #[inline]
    fn is_empty(&self) -> bool {
        self.lo > self.hi
    }

    #[inline]
    fn intersect(&self, other: &Span) -> Span {
        Span {
            lo: self.lo.max(other.lo),
            hi: self.hi.min(other.hi),
        }
    }

    #[inline]
    fn hull(&self, other: &Span) -> Span {
        Span {
            lo: self.lo.min(other.lo),
            hi: if self.is_empty() {
                other.hi
            } else if other.is_empty() {
                self.hi
            } else {
                self.hi.max(other.hi)
            },
        }
    }
}

/// The target's terms of every `s` bin.
struct TargetTable {
    n_rays: usize,
    comps: Vec<BoxComponents>,
    /// `1/ρ_T` per `(s bin, ray)`.
    inv_rho: Vec<f64>,
    ll: Vec<f64>,
    reach: Vec<Span>,
}

impl TargetTable {
    #[inline(never)]
    fn new(layout: &GridLayout, faces: &BoxFaces, hit_var: f64, rays: &Rays<'_>) -> Self {
        let n = rays.dirs.len();
        let [tf, ts] = faces.target_frames();
        let t_rays: Vec<[FaceRay; 2]> = rays
            .dirs
            .iter()
            .map(|d| [tf.ray(d, hit_var), ts.ray(d, hit_var)])
            .collect();
        let ns = layout.s.len();
        let mut table = Self {
            n_rays: n,
            comps: vec![[Component::NONE; 2]; ns * n],
            inv_rho: vec![1.0; ns * n],
            ll: vec![0.0; ns],
            reach: vec![Span::EMPTY; ns],
        };
        for (i, &s) in layout.s.iter().enumerate() {
            let corner = faces.target_corner(s);
            let (kf, jf) = tf.anchor(&corner, &rays.laser);
            let (ks, js) = ts.anchor(&corner, &rays.laser);
            for (r, fr) in t_rays.iter().enumerate() {
                let reading = &rays.readings[r];
                let c = exclusive([
                    fr[0].component(kf, jf, reading),
                    fr[1].component(ks, js, reading),
                ]);
                if reaches(&c) {
                    table.reach[i].add(r);
                    let rho = box_ratio(&c);
                    table.inv_rho[i * n + r] = 1.0 / rho;
                    table.ll[i] += rho.ln();
                }
                table.comps[i * n + r] = c;
            }
        }
        table
    }
}

/// One occluder face at one orientation: its per-ray constants.
struct OccluderFace {
    frame: FaceFrame,
    rays: Vec<FaceRay>,
    consts: Vec<RayConsts>,
}

/// A face's constants on one ray for the fast path.
#[derive(Debug, Clone, Copy)]
struct RayConsts {
    /// The step of `z − μ` per `u` step, and `exp(−2 step²/(2σ²))`, the
    /// flat top's tail recurrence constant.
    x_step: f64,
    c_step: f64,
    /// Crossing coordinates outside `(c_min, c_max)` have no coverage.
    c_min: f64,
    c_max: f64,
    /// `κ·norm` of the ray's reading (range readings).
    scale: f64,
    /// The two ramps of [`super::faces::coverage`] as linear functions:
    /// `q = clamp(near_1 c + ½) · clamp(far_1 (far_0 − c) + ½)` (an
    /// infinite slope is a step).
    near_1: f64,
    far_0: f64,
    far_1: f64,
}

impl RayConsts {
    fn new(fr: &FaceRay, reading: &RayReading, step_k: f64) -> Self {
        let e = fr.extent.given(reading);
        let x_step = -step_k * fr.inv;
        let m = (3.0 * fr.c_var).sqrt();
        let mid = 0.5 * (e.certain + e.max);
        let far_half = 0.5 * (e.max - e.certain).max(2.0 * m);
        Self {
            x_step,
            // (Flushed to 0 well before it would turn subnormal.)
            c_step: {
                let c = exp_or_zero(-2.0 * x_step * x_step * reading.inv_two_var);
                if c > 1e-200 { c } else { 0.0 }
            },
            c_min: -m,
            c_max: e.max.max(mid + m),
            scale: reading.hit_beta(1.0, fr.spread.norm),
            near_1: 1.0 / (2.0 * m),
            far_0: mid,
            far_1: 1.0 / (2.0 * far_half),
        }
    }

    /// [`super::faces::coverage`] of crossing coordinate `c`, from the
    /// precomputed ramps (equal to it up to rounding).
    #[inline(always)]
    fn coverage(&self, c: f64) -> f64 {
        let near = if self.near_1.is_finite() {
            (c * self.near_1 + 0.5).clamp(0.0, 1.0)
        } else if c >= 0.0 {
            1.0
        } else {
            0.0
        };
        let d = self.far_0 - c;
        let far = if self.far_1.is_finite() {
            (d * self.far_1 + 0.5).clamp(0.0, 1.0)
        } else if d >= 0.0 {
            1.0
        } else {
            0.0
        };
        near * far
    }
}

impl OccluderFace {
    fn new(frame: FaceFrame, hit_var: f64, u_step: Option<f64>, rays: &Rays<'_>) -> Self {
        let face_rays: Vec<FaceRay> = rays.dirs.iter().map(|d| frame.ray(d, hit_var)).collect();
        let step_k = u_step.unwrap_or(0.0) * frame.e1.dot(&frame.n);
        let consts = face_rays
            .iter()
            .zip(rays.readings)
            .map(|(fr, reading)| RayConsts::new(fr, reading, step_k))
            .collect();
        Self {
            frame,
            rays: face_rays,
            consts,
        }
    }

    /// The positions whose crossing coordinate on ray `r` can have
    /// coverage: from `c_m` affine in `m` on an even lattice, every
    /// position otherwise; empty if the ray cannot see the face.
    #[inline(never)]
    fn positions(&self, r: usize, anchors: &AffineAnchors, even: bool) -> Span {
        let fr = &self.rays[r];
        let nu = anchors.n;
        if !fr.visible || nu == 0 {
            return Span::EMPTY;
        }
        if !even {
            return Span { lo: 0, hi: nu - 1 };
        }
        let rc = &self.consts[r];
        // c_m = k_m (d·t)/(d·n) − j_m = c0 + m dc up to rounding (~1e-16 m):
        // solve c_min < c_m < c_max with 1e-9 m of slack.
        let a = fr.inv * fr.dt;
        let c0 = anchors.k0 * a - anchors.j0;
        let dc = anchors.kd * a - anchors.jd;
        let top = (nu - 1) as f64;
        if dc.abs() < 1e-15 || nu == 1 {
            let inside = c0 > rc.c_min - 1e-9 && c0 < rc.c_max + 1e-9;
            return if inside {
                Span { lo: 0, hi: nu - 1 }
            } else {
                Span::EMPTY
            };
        }
        let inv_dc = 1.0 / dc;
        let t1 = (rc.c_min - 1e-9 - c0) * inv_dc;
        let t2 = (rc.c_max + 1e-9 - c0) * inv_dc;
        let (lo, hi) = (t1.min(t2), t1.max(t2));
        if !(hi >= 0.0 && lo <= top) {
            return Span::EMPTY;
        }
        // Positions m with lo <= m <= hi: ceil(lo) .. floor(hi), clamped
        // (one position of slack against the division's rounding).
        let first = if lo <= 1.0 { 0 } else { lo as usize - 1 };
        let last = ((hi.min(top) as usize) + 1).min(nu - 1);
        Span {
            lo: first,
            hi: last,
        }
    }

    /// The face's coverage, range and term on ray `r` at the positions of
    /// `range` (anchors `(k_m, j_m)`), written into `q`, `mu`, `beta`
    /// (which the caller has zeroed). `β` is computed where `q > 0`: by
    /// the Gaussian recurrence along `m` for a range reading on an even
    /// lattice (three `exp`), by [`RayReading::no_return_beta`] for a no
    /// return.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn fill(
        &self,
        r: usize,
        range: Span,
        (k, j): (&[f64], &[f64]),
        even: bool,
        reading: &RayReading,
        q: &mut [f64],
        mu: &mut [f64],
        beta: &mut [f64],
    ) -> bool {
        if range.is_empty() {
            return false;
        }
        let fr = &self.rays[r];
        let rc = &self.consts[r];
        let (start, len) = (range.lo, range.hi + 1 - range.lo);
        let (k, j) = (&k[start..][..len], &j[start..][..len]);
        let (q, mu, beta) = (
            &mut q[start..][..len],
            &mut mu[start..][..len],
            &mut beta[start..][..len],
        );
        let (inv, dt) = (fr.inv, fr.dt);
        let (n1, f0, f1) = (rc.near_1, rc.far_0, rc.far_1);
        if n1.is_finite() && f1.is_finite() {
            for x in 0..len {
                let km = k[x];
                let mum = km * inv;
                let c = mum * dt - j[x];
                let cov = (c * n1 + 0.5).clamp(0.0, 1.0) * ((f0 - c) * f1 + 0.5).clamp(0.0, 1.0);
                mu[x] = mum;
                q[x] = if km > 0.0 { cov } else { 0.0 };
            }
        } else {
            for x in 0..len {
                let km = k[x];
                let mum = km * inv;
                mu[x] = mum;
                q[x] = if km > 0.0 {
                    rc.coverage(mum * dt - j[x])
                } else {
                    0.0
                };
            }
        }
        if reading.no_return {
            reading.no_return_betas(mu, &fr.spread, beta);
            true
        } else if even {
            flat_top(reading, mu, fr.spread.half_width, rc, beta)
        } else {
            for (b, m) in beta.iter_mut().zip(mu.iter()) {
                *b = reading.beta(*m, &fr.spread);
            }
            true
        }
    }
}

/// A face's anchors `(k_m, j_m)` as affine functions of the position
/// index `m` (exact up to rounding on an even lattice), for bounding.
#[derive(Debug, Clone, Copy, Default)]
struct AffineAnchors {
    n: usize,
    k0: f64,
    kd: f64,
    j0: f64,
    jd: f64,
}

impl AffineAnchors {
    fn of(k: &[f64], j: &[f64]) -> Self {
        let n = k.len().min(j.len());
        if n == 0 {
            return Self::default();
        }
        let steps = (n - 1).max(1) as f64;
        Self {
            n,
            k0: k[0],
            kd: (k[n - 1] - k[0]) / steps,
            j0: j[0],
            jd: (j[n - 1] - j[0]) / steps,
        }
    }
}

/// `out[m] = β` of a range reading for `μ_m` affine in `m` (`z − μ_{m+1} =
/// z − μ_m + x_step`), as [`RayReading::beta`] computes it: `κ·norm` on the
/// flat top `|z − μ| ≤ Δ`, `κ·norm·exp(−d²/(2σ²))` in the tails (`d = |z −
/// μ| − Δ`), 0 beyond the cutoff. Each tail's factors follow a recurrence
/// from its position nearest the top outwards (`g_{m+1} = g_m R_m`, `R_{m+1}
/// = R_m e^{−2w·step²}`, two `exp` per tail), stopped at the cutoff so
/// nothing is computed with subnormal numbers. Returns `false` when every
/// term is 0.
#[inline(never)]
fn flat_top(reading: &RayReading, mu: &[f64], delta: f64, rc: &RayConsts, out: &mut [f64]) -> bool {
    let n = mu.len();
    if n == 0 {
        return false;
    }
    let z = reading.z;
    // x = z − μ is monotone in m: its least |x| is at an end or 0 between.
    let (x_first, x_last) = (z - mu[0], z - mu[n - 1]);
    let least = if x_first.signum() != x_last.signum() {
        -delta
    } else {
        x_first.abs().min(x_last.abs()) - delta
    };
    if least > 0.0 && least * least > reading.cutoff {
        out.iter_mut().for_each(|o| *o = 0.0);
        return false;
    }
    if x_last >= x_first {
        flat_top_along::<true>(reading, mu, delta, rc, out)
    } else {
        flat_top_along::<false>(reading, mu, delta, rc, out)
    }
}

/// [`flat_top`]'s terms with `x = z − μ` non-decreasing along `k`, where
/// `k` is the position (`INCREASING`) or the position counted from the end.
#[inline(always)]
fn flat_top_along<const INCREASING: bool>(
    reading: &RayReading,
    mu: &[f64],
    delta: f64,
    rc: &RayConsts,
    out: &mut [f64],
) -> bool {
    let n = mu.len();
    let z = reading.z;
    let index = |k: usize| if INCREASING { k } else { n - 1 - k };
    let x_at = |k: usize| z - mu[index(k)];
    // The flat top [a, b) (empty if a = b); the tail with x < −Δ lies
    // before it, the tail with x > Δ after it.
    let mut a = 0;
    while a < n && x_at(a) < -delta {
        a += 1;
    }
    let mut b = n;
    while b > a && x_at(b - 1) > delta {
        b -= 1;
    }
    let mut any = a < b;
    for k in a..b {
        out[index(k)] = rc.scale;
    }
    let w = reading.inv_two_var;
    let step = rc.x_step.abs();
    // Each tail outwards from the top: y = |x| − Δ grows by `step`.
    let mut tail = |k: usize, t: usize, y: f64, g: &mut f64, ratio: &mut f64| {
        if t == 0 {
            *g = (-w * y * y).exp();
            *ratio = exp_or_zero(-w * step * (2.0 * y + step));
        } else {
            *g = if *g > TINY_GAUSS { *g * *ratio } else { 0.0 };
            *ratio = if *ratio > TINY_GAUSS {
                *ratio * rc.c_step
            } else {
                0.0
            };
        }
        let v = if y * y > reading.cutoff {
            0.0
        } else {
            rc.scale * *g
        };
        out[index(k)] = v;
        any |= v != 0.0;
    };
    let (mut g, mut ratio) = (0.0, 0.0);
    for (t, k) in (0..a).rev().enumerate() {
        tail(k, t, -x_at(k) - delta, &mut g, &mut ratio);
    }
    let (mut g, mut ratio) = (0.0, 0.0);
    for (t, k) in (b..n).enumerate() {
        tail(k, t, x_at(k) - delta, &mut g, &mut ratio);
    }
    any
}

/// `e^x`, 0 below `−700` (skipping libm's slow underflow path).
#[inline]
fn exp_or_zero(x: f64) -> f64 {
    if x < -700.0 { 0.0 } else { x.exp() }
}

/// Per-position arrays of one face on the current ray.
struct FaceColumn {
    q: Vec<f64>,
    mu: Vec<f64>,
    beta: Vec<f64>,
}

impl FaceColumn {
    fn new(nu: usize) -> Self {
        Self {
            q: vec![0.0; nu],
            mu: vec![0.0; nu],
            beta: vec![0.0; nu],
        }
    }

    /// Zeroes `q` on `all` outside `span` (`β` may hold any finite value
    /// where `q = 0`).
    #[inline(never)]
    fn clear_outside(&mut self, all: Span, span: Span) {
        if span.is_empty() {
            self.q[all.lo..=all.hi].fill(0.0);
            return;
        }
        self.q[all.lo..span.lo].fill(0.0);
        self.q[span.hi + 1..=all.hi].fill(0.0);
    }
}

/// What one ray left at one position for the cells that pair it with a
/// target bin: both faces' coverage, range and term, the ratio, and the
/// `(dθ, dy)` it was written for (64 bytes: one cache line).
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
struct Kept {
    front: [f64; 3],
    side: [f64; 3],
    rho: f64,
    stamp: u32,
}

/// The occluder configurations of one `(dθ, dy)`: per position `u_m`, the
/// components on the rays it reaches, their product, and the rays.
struct Occluders {
    /// Anchors `(k, j)` of the front face and of the side face per position.
    k: [Vec<f64>; 2],
    j: [Vec<f64>; 2],
    affine: [AffineAnchors; 2],
    column: [FaceColumn; 2],
    /// Per `(position, ray)` (index `m·n_rays + r`): what the ray kept
    /// there, so that a cell's paired rays are read from consecutive
    /// records (one cache line each).
    store: Vec<Kept>,
    n_rays: usize,
    current: u32,
    product: Vec<f64>,
    /// The current ray's ratio per position.
    rho: Vec<f64>,
    log: Vec<f64>,
    foot: Vec<Span>,
    /// Per ray, the positions some of whose paired target bins reach it
    /// (a hull): only there are the components kept.
    need_m: Vec<Span>,
    /// Whether a product over the scan's rays can leave `[1/LIMIT, LIMIT]`
    /// (else the running products are never checked).
    fold: bool,
    /// The offset's sums per position (when it is marginalised), and
    /// `1/σ²`.
    sums: [Vec<f64>; 5],
    inv_var: f64,
    /// Per position, whether the far side meets the current ray.
    far_hit: Vec<bool>,
}

impl Occluders {
    fn new(nu: usize, n_rays: usize, fold: bool, inv_var: f64) -> Self {
        Self {
            k: [vec![0.0; nu], vec![0.0; nu]],
            j: [vec![0.0; nu], vec![0.0; nu]],
            affine: [AffineAnchors::default(); 2],
            column: [FaceColumn::new(nu), FaceColumn::new(nu)],
            store: vec![Kept::default(); nu * n_rays],
            n_rays,
            current: 0,
            product: vec![1.0; nu],
            rho: vec![1.0; nu],
            log: vec![0.0; nu],
            foot: vec![Span::EMPTY; nu],
            need_m: vec![Span::EMPTY; n_rays],
            fold,
            sums: std::array::from_fn(|_| vec![0.0; nu]),
            inv_var,
            far_hit: vec![false; nu],
        }
    }

    /// Starts a new `(dθ, dy)`: forgets every stored component.
    fn begin(&mut self) {
        self.current = self.current.wrapping_add(1);
        if self.current == 0 {
            self.store.iter_mut().for_each(|k| k.stamp = 0);
            self.current = 1;
        }
        self.product.iter_mut().for_each(|p| *p = 1.0);
        self.log.iter_mut().for_each(|l| *l = 0.0);
        self.foot.iter_mut().for_each(|f| *f = Span::EMPTY);
        self.sums.iter_mut().for_each(|s| s.fill(0.0));
    }

    /// Evaluates both faces on ray `r` at every position and records the
    /// positions reached.
    /// `far`: the occluder's far side, if the reading can be its
    /// (`FarSide::reachable`). Only the positions in `window` are evaluated
    /// (the others' state is left as `begin` set it).
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    fn ray(
        &mut self,
        faces: &[OccluderFace; 2],
        far: Option<&FarSide>,
        r: usize,
        even: bool,
        reading: &RayReading,
        offset: bool,
        window: Span,
    ) {
        let spans = [
            faces[0]
                .positions(r, &self.affine[0], even)
                .intersect(&window),
            faces[1]
                .positions(r, &self.affine[1], even)
                .intersect(&window),
        ];
        // The positions whose far side meets the reading (its component is
        // the same at every one of them).
        let mut far_span = Span::EMPTY;
        let mut far_component = Component::NONE;
        if let Some(far) = far {
            let front = &faces[0].rays[r];
            if front.visible && front.dt < 0.0 && !window.is_empty() {
                for (m, hit) in self
                    .far_hit
                    .iter_mut()
                    .enumerate()
                    .take(window.hi + 1)
                    .skip(window.lo)
                {
                    *hit = match far.component(front, self.k[0][m], self.j[0][m], reading) {
                        Some(c) => {
                            far_span.add(m);
                            far_component = c;
                            true
                        }
                        None => false,
                    };
                }
            }
        }
        let all = spans[0].hull(&spans[1]).hull(&far_span);
        if all.is_empty() {
            return;
        }
        let mut any = !far_span.is_empty();
        for (f, face) in faces.iter().enumerate() {
            let col = &mut self.column[f];
            // `fill` writes `q` over its span; zero the rest of the hull.
            col.clear_outside(all, spans[f]);
            any |= face.fill(
                r,
                spans[f],
                (&self.k[f], &self.j[f]),
                even,
                reading,
                &mut col.q,
                &mut col.mu,
                &mut col.beta,
            );
        }
        if !far_span.is_empty() {
            let [front, side] = &mut self.column;
            for m in far_span.lo..=far_span.hi {
                if self.far_hit[m] {
                    front.q[m] = 0.0;
                    side.q[m] = far_component.q;
                    side.mu[m] = far_component.mu;
                    side.beta[m] = far_component.beta;
                }
            }
        }
        // With every term 0 the ray leaves the products at 1: it matters
        // only where a paired target bin may reach it (for `both`).
        let all = if any {
            all
        } else {
            all.intersect(&self.need_m[r])
        };
        if all.is_empty() {
            return;
        }
        let current = self.current;
        let (start, len) = (all.lo, all.hi + 1 - all.lo);
        let [front, side] = &mut self.column;
        let (fq, fmu, fb) = (
            &mut front.q[start..][..len],
            &front.mu[start..][..len],
            &front.beta[start..][..len],
        );
        let (sq, smu, sb) = (
            &mut side.q[start..][..len],
            &side.mu[start..][..len],
            &side.beta[start..][..len],
        );
        let rho = &mut self.rho[start..][..len];
        let product = &mut self.product[start..][..len];
        // `exclusive` (rarely renormalising: only where both faces have
        // coverage) and `box_ratio`, the shares written over the coverages
        // (a loop without branches, for the compiler to vectorise).
        for x in 0..len {
            let total = fq[x] + sq[x];
            let (qf, qs) = if total > 1.0 {
                (fq[x] / total, sq[x] / total)
            } else {
                (fq[x], sq[x])
            };
            fq[x] = qf;
            sq[x] = qs;
            rho[x] = 1.0 + qf * fb[x] + qs * sb[x];
            product[x] *= rho[x];
        }
        // Rays come in ascending order.
        for ((f, qf), qs) in self.foot[start..][..len].iter_mut().zip(&*fq).zip(&*sq) {
            if *qf > 0.0 || *qs > 0.0 {
                if f.lo == usize::MAX {
                    f.lo = r;
                }
                f.hi = r;
            }
        }
        // Kept where a paired target bin may need them (`both`): every
        // position some paired bin's rays include this one lies in
        // `need_m[r]` (the others' are never read).
        let keep = all.intersect(&self.need_m[r]);
        if !keep.is_empty() {
            let n_rays = self.n_rays;
            for m in keep.lo..=keep.hi {
                let x = m - start;
                if let Some(kept) = self.store.get_mut(m * n_rays + r) {
                    *kept = Kept {
                        front: [fq[x], fmu[x], fb[x]],
                        side: [sq[x], smu[x], sb[x]],
                        rho: rho[x],
                        stamp: current,
                    };
                }
            }
        }
        // The front face's share of the offset sums (range readings only).
        // Over the front face's own positions (elsewhere its coverage is 0
        // and its range stale), without branches: a position the face does
        // not explain adds exact zeros (its sums are never −0), so the sums
        // are those of adding only the explained rays.
        let front_span = spans[0].intersect(&all);
        if offset && !reading.no_return && !front_span.is_empty() {
            let front_ray = &faces[0].rays[r];
            let g_y = front_ray.dmu_dy;
            let (z, inv_var) = (reading.z, self.inv_var);
            let (lo, n) = (front_span.lo - start, front_span.hi + 1 - front_span.lo);
            let (fq, fmu, fb, rho) = (
                &fq[lo..][..n],
                &fmu[lo..][..n],
                &fb[lo..][..n],
                &rho[lo..][..n],
            );
            let j_front = &self.j[0][front_span.lo..][..n];
            let [a_yy, a_yt, a_tt, b_y, b_t] = &mut self.sums;
            let (a_yy, a_yt, a_tt, b_y, b_t) = (
                &mut a_yy[front_span.lo..][..n],
                &mut a_yt[front_span.lo..][..n],
                &mut a_tt[front_span.lo..][..n],
                &mut b_y[front_span.lo..][..n],
                &mut b_t[front_span.lo..][..n],
            );
            for x in 0..n {
                let term = fq[x] * fb[x];
                let w = if fq[x] > 0.0 && term > 0.0 {
                    term / rho[x]
                } else {
                    0.0
                };
                let g_t = front_ray.dmu_dtheta(fmu[x], j_front[x]);
                let [t_yy, t_yt, t_tt, t_y, t_t] =
                    OffsetSums::terms(w, z - fmu[x], g_y, g_t, inv_var);
                a_yy[x] += t_yy;
                a_yt[x] += t_yt;
                a_tt[x] += t_tt;
                b_y[x] += t_y;
                b_t[x] += t_t;
            }
        }
        if self.fold {
            for (p, l) in product.iter_mut().zip(&mut self.log[start..][..len]) {
                if !(*p > 1.0 / PRODUCT_LIMIT && *p < PRODUCT_LIMIT) {
                    *l += p.ln();
                    *p = 1.0;
                }
            }
        }
    }

    /// What position `m` kept of ray `r`, if it is paired for a target
    /// bin whose components on the ray are `t`: both boxes reach it (see
    /// [`Occluders::both`]).
    #[inline(always)]
    fn paired(&self, t: &BoxComponents, m: usize, r: usize) -> Option<&Kept> {
        self.store.get(m * self.n_rays + r).filter(|k| {
            k.stamp == self.current && reaches(t) && (k.front[0] > 0.0 || k.side[0] > 0.0)
        })
    }

    /// The rays paired for target bin `i` and position `m` (see
    /// [`Occluders::paired`]), into `out`.
    fn paired_rays(&self, target: &TargetTable, i: usize, m: usize, out: &mut Vec<usize>) {
        out.clear();
        let span = target.reach[i].intersect(&self.foot[m]);
        if span.is_empty() {
            return;
        }
        let nt = target.n_rays;
        let t_comps = &target.comps[i * nt..][..nt];
        out.extend(
            (span.lo..=span.hi.min(nt - 1)).filter(|&r| self.paired(&t_comps[r], m, r).is_some()),
        );
    }

    /// Position `m`'s evidence on the occluder's width over every ray (see
    /// `width`), into `steps`.
    fn width_steps(
        &self,
        m: usize,
        (width, faces, rays, far): (
            &SharedWidth,
            &[OccluderFace; 2],
            &Rays<'_>,
            &[Option<&FarSide>],
        ),
        steps: &mut WidthSteps,
    ) {
        steps.clear();
        for (r, reading) in rays.readings.iter().enumerate() {
            let occluder = OccluderRay {
                front: &faces[0].rays[r],
                anchor: (self.k[0][m], self.j[0][m]),
                side: &faces[1].rays[r],
                side_anchor: (self.k[1][m], self.j[1][m]),
                far: far.get(r).copied().flatten(),
            };
            width.add_ray(r, &occluder, reading, steps);
        }
        steps.sort();
    }

    /// The offset's sums of position `m`.
    fn sums_at(&self, m: usize) -> OffsetSums {
        let [a_yy, a_yt, a_tt, b_y, b_t] = &self.sums;
        OffsetSums {
            a_yy: a_yy[m],
            a_yt: a_yt[m],
            a_tt: a_tt[m],
            b_y: b_y[m],
            b_t: b_t[m],
        }
    }

    /// `ln Π_r ρ_O,r` of position `m`.
    fn log_likelihood(&self, m: usize) -> f64 {
        self.log[m] + self.product[m].ln()
    }

    /// `ln Π ρ_r / (ρ_T,r ρ_O,r)` over the rays both the target at bin `i`
    /// and the occluder at position `m` reach; with `offset` (the faces'
    /// per-ray constants and the rays), the change those rays make to the
    /// position's offset sums is added to `delta`. (Inline: most cells
    /// share no ray, and are answered without a call.)
    #[inline(always)]
    fn both(
        &self,
        target: &TargetTable,
        i: usize,
        m: usize,
        offset: Option<(&OccluderFace, &Rays<'_>)>,
        delta: &mut OffsetSums,
    ) -> f64 {
        let span = target.reach[i].intersect(&self.foot[m]);
        if span.is_empty() {
            return 0.0;
        }
        self.both_on(target, i, m, span, offset, delta)
    }

    /// [`Occluders::both`] over the rays of `span` (not empty).
    #[inline(never)]
    fn both_on(
        &self,
        target: &TargetTable,
        i: usize,
        m: usize,
        span: Span,
        offset: Option<(&OccluderFace, &Rays<'_>)>,
        delta: &mut OffsetSums,
    ) -> f64 {
        let nt = target.n_rays;
        let t_comps = &target.comps[i * nt..][..nt];
        let t_inv = &target.inv_rho[i * nt..][..nt];
        let mut log = 0.0;
        let mut product = 1.0;
        for r in span.lo..=span.hi.min(nt - 1) {
            let t = &t_comps[r];
            let Some(kept) = self.paired(t, m, r) else {
                continue;
            };
            let ([qf, muf, bf], [qs, mus, bs], rho) = (kept.front, kept.side, kept.rho);
            let o = [
                Component {
                    q: qf,
                    mu: muf,
                    beta: bf,
                },
                Component {
                    q: qs,
                    mu: mus,
                    beta: bs,
                },
            ];
            let pair = pair_ratio(t, &o);
            product *= pair * t_inv[r] / rho;
            if let Some((front, rays)) = offset {
                let reading = &rays.readings[r];
                if !reading.no_return && qf > 0.0 {
                    // The front face's responsibility alone (as added in
                    // `ray`) and beside the target.
                    let alone = qf * o[0].beta;
                    let paired = second_front_term(t, &o);
                    let (w_alone, w_pair) = (
                        if alone > 0.0 { alone / rho } else { 0.0 },
                        if paired > 0.0 { paired / pair } else { 0.0 },
                    );
                    if w_alone != w_pair {
                        let fr = &front.rays[r];
                        let mu = o[0].mu;
                        let g_t = fr.dmu_dtheta(mu, self.j[0][m]);
                        delta.add(
                            w_pair - w_alone,
                            reading.z - mu,
                            fr.dmu_dy,
                            g_t,
                            self.inv_var,
                        );
                    }
                }
            }
            if self.fold && !(product > 1.0 / PRODUCT_LIMIT && product < PRODUCT_LIMIT) {
                log += product.ln();
                product = 1.0;
            }
        }
        if product == 1.0 {
            log
        } else {
            log + product.ln()
        }
    }
}

/// Forgets the offset memory of `slots` (of skipped cells), if there is one.
fn forget(memory: Option<&mut OffsetMemory>, slots: std::ops::Range<usize>) {
    if let Some(mem) = memory {
        slots.for_each(|s| mem.forget_slot(s));
    }
}

/// Writes the log-likelihood of every cell centre of `layout`'s grid into
/// `out` (flat-index order; `out.len()` must be the cell count). With
/// `memory` (and an offset prior in `faces`), each cell's offset factor is
/// the predictive one given the scans `memory` holds, and this scan is
/// added to it (`memory` is indexed by [`GridLayout::slot`]). With
/// `selected` (one per cell), only the selected cells are written, and the
/// memory of the others is forgotten: an orientation and depth `(dθ, dy)`
/// none of whose cells is selected is skipped whole, and in the others only
/// the occluder positions from the first to the last holding a selected
/// cell are evaluated.
#[allow(clippy::too_many_arguments)]
pub(crate) fn log_likelihoods(
    layout: &GridLayout,
    faces: &BoxFaces,
    hit_var: f64,
    rays: &Rays<'_>,
    out: &mut [f64],
    mut memory: Option<&mut OffsetMemory>,
    selected: Option<&[bool]>,
) {
    let is_selected = |cell: usize| selected.is_none_or(|s| s.get(cell).copied().unwrap_or(true));
    if let Some(m) = memory.as_deref_mut() {
        m.ensure(out.len());
    }
    let n = rays.dirs.len();
    let target = TargetTable::new(layout, faces, hit_var, rays);
    let (n_dx, n_dy, n_th) = (layout.dx.len(), layout.dy.len(), layout.dtheta.len());
    let even = layout.u_step.is_some();
    // ρ of a ray lies in [1 − κ, 1] for a no return and in [1, 1 + κ/√(2π
    // σ_hit²)] for a range: a product over rays lies in [e^−neg, e^pos], and
    // need not be checked while both stay far inside f64's range.
    let (mut pos, mut neg) = (0.0_f64, 0.0_f64);
    for rd in rays.readings {
        if rd.no_return {
            neg -= (1.0 - rd.kappa).max(f64::MIN_POSITIVE).ln();
        } else {
            pos += (1.0 + rd.hit_beta(1.0, 1.0 / (std::f64::consts::TAU * hit_var).sqrt())).ln();
        }
    }
    // NaN folds too: only a finite, small exponent skips the check.
    let fold = pos.max(neg).partial_cmp(&600.0) != Some(std::cmp::Ordering::Less);
    let prior: Option<&OffsetPrior> = faces.offset();
    let width = faces.shared_width();
    if let (Some(m), Some(_)) = (memory.as_deref_mut(), width) {
        m.ensure_widths(out.len());
    }
    // Per position, its evidence on the occluder's width; a cell's paired
    // rays.
    let mut position_widths =
        vec![WidthSteps::default(); if width.is_some() { layout.u.len() } else { 0 }];
    let mut paired_rays = Vec::new();
    let mut occ = Occluders::new(layout.u.len(), n, fold, 1.0 / hit_var);
    // Per position, the rays some paired target bin reaches.
    let mut need = vec![Span::EMPTY; layout.u.len()];
    for (need, pairs) in need.iter_mut().zip(&layout.pairs) {
        for &(i, _) in pairs {
            *need = need.hull(&target.reach[i]);
        }
    }
    for (m, need) in need.iter().enumerate() {
        if !need.is_empty() {
            for r in need.lo..=need.hi.min(n.saturating_sub(1)) {
                occ.need_m[r].add(m);
            }
        }
    }
    // Whether each reading can be the occluder's far side's (see
    // `far_side`): a property of the ray alone.
    let far_sides: Vec<Option<&FarSide>> = rays
        .dirs
        .iter()
        .zip(rays.readings)
        .map(|(d, reading)| {
            faces
                .far_side()
                .filter(|far| far.reachable(&rays.laser, d, reading))
        })
        .collect();
    // Per `(dy, dθ)` (index `k·n_θ + l`), the positions holding a selected
    // cell (every position without a selection).
    let every = Span {
        lo: 0,
        hi: layout.u.len().saturating_sub(1),
    };
    let windows = selected.map(|sel| {
        let position = &layout.pair_position;
        let slices = n_dy * n_th;
        let mut windows = vec![Span::EMPTY; slices];
        for (c, _) in sel.iter().enumerate().filter(|(_, keep)| **keep) {
            if let (Some(w), Some(&m)) = (windows.get_mut(c % slices), position.get(c / slices)) {
                w.add(m);
            }
        }
        windows
    });
    for (l, &dtheta) in layout.dtheta.iter().enumerate() {
        if windows
            .as_ref()
            .is_some_and(|w| (0..n_dy).all(|k| w[k * n_th + l].is_empty()))
        {
            // No selected cell at this orientation: forget its cells' memory.
            let first = l * n_dy * layout.pair_rank.len();
            forget(
                memory.as_deref_mut(),
                first..first + n_dy * layout.pair_rank.len(),
            );
            continue;
        }
        let occ_faces = faces
            .occluder_frames(dtheta)
            .map(|frame| OccluderFace::new(frame, hit_var, layout.u_step, rays));
        for (k, &dy) in layout.dy.iter().enumerate() {
            // This `(dθ, dy)`'s first slot (see `GridLayout::slot`).
            let mut slot = (l * n_dy + k) * layout.pair_rank.len();
            let cell_of = |i: usize, j: usize| ((i * n_dx + j) * n_dy + k) * n_th + l;
            let window = windows.as_ref().map_or(every, |w| w[k * n_th + l]);
            if window.is_empty() {
                forget(memory.as_deref_mut(), slot..slot + layout.pair_rank.len());
                continue;
            }
            occ.begin();
            for (m, &u) in layout.u.iter().enumerate() {
                let corner = faces.occluder_corner(u, dy);
                for (f, face) in occ_faces.iter().enumerate() {
                    let (a, b) = face.frame.anchor(&corner, &rays.laser);
                    occ.k[f][m] = a;
                    occ.j[f][m] = b;
                }
            }
            for f in 0..2 {
                occ.affine[f] = AffineAnchors::of(&occ.k[f], &occ.j[f]);
            }
            for (r, (reading, &far)) in rays.readings.iter().zip(&far_sides).enumerate() {
                occ.ray(&occ_faces, far, r, even, reading, prior.is_some(), window);
            }
            let offset = prior.map(|_| (&occ_faces[0], rays));
            let width_model = width.map(|w| (w, &occ_faces, rays, far_sides.as_slice()));
            if let Some(model) = width_model {
                for m in window.lo..=window.hi.min(layout.u.len().saturating_sub(1)) {
                    if let Some(steps) = position_widths.get_mut(m) {
                        occ.width_steps(m, model, steps);
                    }
                }
            }
            let flush = prior.and_then(|p| p.flush_offset(dy, dtheta));
            // The last memory update of this `(dθ, dy)` (same `flush`).
            let mut last: Option<Observed> = None;
            for (m, pairs) in layout.pairs.iter().enumerate() {
                // The last width update at this position without paired
                // rays, and the interval it started from.
                let mut last_width: Option<((u64, u64), WidthUpdate)> = None;
                let o_ll = occ.log_likelihood(m);
                let sums = occ.sums_at(m);
                let o_factor = match (prior, &memory) {
                    (Some(p), None) => p.ln_factor_in(&sums, flush),
                    _ => 0.0,
                };
                for &(i, j) in pairs {
                    let cell = cell_of(i, j);
                    if !is_selected(cell) {
                        forget(memory.as_deref_mut(), slot..slot + 1);
                        slot += 1;
                        continue;
                    }
                    let mut delta = OffsetSums::default();
                    let paired = occ.both(&target, i, m, offset, &mut delta);
                    let corrected = delta != OffsetSums::default();
                    let factor = match (prior, memory.as_deref_mut()) {
                        (Some(p), Some(mem)) => mem.observe_reusing(
                            p,
                            slot,
                            &if corrected { sums.plus(&delta) } else { sums },
                            flush,
                            &mut last,
                        ),
                        (Some(p), None) if corrected => p.ln_factor_in(&sums.plus(&delta), flush),
                        _ => o_factor,
                    };
                    let width_factor = match (width, position_widths.get_mut(m)) {
                        (Some(w), Some(steps)) if steps.any() => {
                            let interval = memory
                                .as_deref()
                                .map_or(w.support(), |mem| mem.width_interval(slot, w));
                            occ.paired_rays(&target, i, m, &mut paired_rays);
                            let key = (interval.0.to_bits(), interval.1.to_bits());
                            let update = match last_width {
                                Some((seen, update)) if paired_rays.is_empty() && seen == key => {
                                    update
                                }
                                _ => {
                                    let update =
                                        steps.evaluate(w, interval, |r| paired_rays.contains(&r));
                                    last_width = paired_rays.is_empty().then_some((key, update));
                                    update
                                }
                            };
                            if let Some(mem) = memory.as_deref_mut() {
                                mem.set_width_interval(slot, update.interval);
                            }
                            update.ln_factor
                        }
                        _ => 0.0,
                    };
                    slot += 1;
                    let value = target.ll[i] + o_ll + paired + factor + width_factor;
                    if let Some(o) = out.get_mut(cell) {
                        *o = value;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn commensurate_bins_share_occluder_positions() {
        let grid = Grid::new(
            vec![-0.12, -0.228, -0.12, -0.18],
            vec![0.12, 0.012, 0.12, 0.18],
            vec![20, 10, 10, 10],
        )
        .unwrap();
        let layout = GridLayout::new(&grid).unwrap();
        assert_eq!(layout.u.len(), 20 + 2 * 9);
        assert_eq!(layout.occluder_configurations(), 3_800);
        let pairs: usize = layout.pairs.iter().map(Vec::len).sum();
        assert_eq!(pairs, 200);
        // Incommensurate bins: every pair is its own position.
        let grid = Grid::new(vec![0.0; 4], vec![1.0, 0.7, 1.0, 1.0], vec![3, 3, 2, 2]).unwrap();
        assert_eq!(GridLayout::new(&grid).unwrap().u.len(), 9);
    }

    #[test]
    fn flat_top_recurrence_matches_the_direct_terms() {
        use super::super::beam::{BeamParams, Spread};
        let params = BeamParams {
            hit_var: 1e-4,
            outlier_weight: 0.05,
            no_return_probability: 0.1,
            max_range: 1.0,
        };
        let spread = Spread::new(0.013, 0.01);
        for (z, mu0, dmu) in [
            (0.47, 0.40, 0.0024),
            (0.47, 0.52, -0.003),
            (0.47, 0.30, 0.024),
            (0.6, 0.5, 0.0),
        ] {
            let reading = params.reading(z);
            let mu: Vec<f64> = (0..38).map(|k| mu0 + k as f64 * dmu).collect();
            let x_step = -dmu;
            let rc = RayConsts {
                x_step,
                c_step: (-2.0 * x_step * x_step * reading.inv_two_var).exp(),
                c_min: 0.0,
                c_max: 0.0,
                scale: reading.hit_beta(1.0, spread.norm),
                near_1: 0.0,
                far_0: 0.0,
                far_1: 0.0,
            };
            let mut out = vec![f64::NAN; 38];
            flat_top(&reading, &mu, spread.half_width, &rc, &mut out);
            for (o, m) in out.iter().zip(&mu) {
                let direct = reading.beta(*m, &spread);
                assert!(
                    (o - direct).abs() <= 1e-12 * direct.abs().max(1e-300),
                    "z {z} μ {m}: {o} vs {direct}"
                );
            }
        }
    }

    #[test]
    fn slots_number_the_cells_in_visiting_order() {
        let grid = Grid::new(
            vec![-0.12, -0.228, -0.12, -0.18],
            vec![0.12, 0.012, 0.12, 0.18],
            vec![4, 3, 2, 3],
        )
        .unwrap();
        let layout = GridLayout::new(&grid).unwrap();
        let n = grid.cell_count();
        let mut seen = vec![false; n];
        for cell in 0..n {
            let slot = layout.slot(cell).unwrap();
            assert!(!seen[slot], "slot {slot} given twice");
            seen[slot] = true;
        }
        assert_eq!(layout.slot(n), None);
        // The visiting order of `log_likelihoods`.
        let mut expected = 0;
        for l in 0..3 {
            for k in 0..2 {
                for &(i, j) in layout.pairs.iter().flatten() {
                    let cell = ((i * 3 + j) * 2 + k) * 3 + l;
                    assert_eq!(layout.slot(cell), Some(expected));
                    expected += 1;
                }
            }
        }
    }

    #[test]
    fn span_hull_and_intersection() {
        let a = Span { lo: 2, hi: 5 };
        let b = Span { lo: 4, hi: 9 };
        assert_eq!(a.hull(&b), Span { lo: 2, hi: 9 });
        assert_eq!(a.intersect(&b), Span { lo: 4, hi: 5 });
        assert_eq!(Span::EMPTY.hull(&a), a);
        assert_eq!(a.hull(&Span::EMPTY), a);
        assert!(a.intersect(&Span { lo: 6, hi: 7 }).is_empty());
    }
}
