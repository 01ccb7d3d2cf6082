//! The occluder's offset within a grid cell, marginalised once per scan.
//!
//! A cell stands for every state in it. Its occluder's depth `dy` and
//! orientation `dθ` lie somewhere within the cell's bins, at an offset
//! `δ = (δ_y, δ_θ)` from the centre that is **one unknown shared by every
//! ray** of the scan. Spreading each ray's expected range over the cell
//! (the flat top of [`super::beam`]) treats the offset as independent per
//! ray: every ray the occluder's front face explains then pays the flat
//! top's lower density (`1/(2Δ + √(2π)σ)` against `1/(√(2π)σ)`, ≈ 0.7 nats
//! for the default 2.4 cm `dy` bins and σ = 1 cm), while the target's front
//! face, the fitted line itself, pays nothing. Where the two faces are
//! flush (the hard case's pressed boxes) that charge moves the belief
//! toward the states that give the target more rays, scan after scan,
//! although the scan cannot tell them apart.
//!
//! Instead, the front face's rays use the sharp Gaussian at the cell
//! centre (`Δ` from the cell's `s`, `dx` only), and the cell's likelihood
//! is multiplied once by
//!
//! ```text
//! F = E_δ[ Π_r ρ_r(δ) / ρ_r(0) ]
//! ```
//!
//! with `δ_y ~ U[−h_y/2, h_y/2]` and `δ_θ ~ N(0, h_θ²/12)` (the uniform's
//! variance; its spread of the range is a fifth of `δ_y`'s for the default
//! bins, and a Gaussian integrates in closed form). Each ray's ratio is a
//! mixture in which only the front face's hit term moves with `δ`: its
//! range moves by `g_r·δ`, with `g_y = ∂μ/∂dy = (e₂·n)/(d·n)` and `g_θ =
//! ∂μ/∂dθ = −c/(d·n)` (`c` the crossing coordinate from the corner). By
//! Jensen's inequality over the mixture, with `w_r` the front face's share
//! of `ρ_r(0)` (its responsibility) and `e_r = z_r − μ_r`,
//!
//! ```text
//! ln ρ_r(δ) − ln ρ_r(0) ≥ w_r (2 e_r g_r·δ − (g_r·δ)²) / (2σ²)
//! ```
//!
//! (equality at `δ = 0`; the EM bound), so `ln Π_r ρ_r(δ)/ρ_r(0) ≥ Bᵀδ −
//! ½ δᵀAδ` with `A = Σ_r w_r g_r g_rᵀ/σ²`, `B = Σ_r w_r e_r g_r/σ²`, and
//! `F` is the Gaussian integral of that bound over the offset's prior:
//! closed form ([`OffsetPrior::ln_factor`]). A cell that fits the scan
//! best somewhere inside itself gets `F ≈ exp(½ BᵀA⁻¹B)·√(2π/A_y)/h_y·…`:
//! one Occam factor per scan for the whole face, not one per ray. No
//! returns are left out of the sums (their term is a tail probability,
//! nearly constant in `δ`).
//!
//! **Across scans.** The offset is also shared by every scan of a static
//! scene. Paid per scan, the Occam factor `∝ A^{−1/2}` favours, scan after
//! scan, the cells whose occluder explains fewer rays. With
//! [`OffsetMemory`] each cell keeps the sums `S` of the scans since the
//! last push (its offset's posterior, Gaussian under the bound) and a scan
//! multiplies in `F(S + s)/F(S)`, the predictive factor: the product over
//! scans is `F(ΣS)`, the marginal of all of them, with one Occam factor in
//! all (a Rao–Blackwellised histogram filter).
//!
//! **Flush occluders.** The integrated offset charges an Occam factor to
//! every cell whose occluder the scans pin down, also where the occluder's
//! face is flush with the target's (aligned and at the same depth: a pair
//! pushed together). There the seam is invisible, the cells that give the
//! whole face to the target (the occluder out of view) pay nothing, and
//! near the face, where many rays hit a small patch, the belief moves to
//! them although the scans cannot tell the two apart. Pressed boxes are a
//! configuration of positive probability, not a coincidence of measure
//! zero: with `flush > 0` the prior of the offset in a cell that holds the
//! flush pose (`dy = 0`, `dθ = 0` within its bins) is the mixture `flush ·
//! δ(flush pose) + (1 − flush) · uniform`, and `F` the same mixture of the
//! bound's value at the flush offset `δ₀` (`Bᵀδ₀ − ½δ₀ᵀAδ₀`, `0` at the
//! cell centre) and the integral above. It is exact across scans too: the
//! memory's sums give both parts.

use super::beam::{erfc, erfc_fit};
use super::width::{SharedWidth, WidthMemory};

/// The five sums `A_yy, A_yθ, A_θθ, B_y, B_θ` of one cell (see the module
/// documentation), in units of `1/σ²`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct OffsetSums {
    pub a_yy: f64,
    pub a_yt: f64,
    pub a_tt: f64,
    pub b_y: f64,
    pub b_t: f64,
}

impl OffsetSums {
    /// Adds a ray with responsibility `w`, residual `e = z − μ` and range
    /// derivatives `g_y`, `g_θ`, scaled by `inv_var = 1/σ²`.
    #[inline(always)]
    pub fn add(&mut self, w: f64, e: f64, g_y: f64, g_t: f64, inv_var: f64) {
        let [a_yy, a_yt, a_tt, b_y, b_t] = Self::terms(w, e, g_y, g_t, inv_var);
        self.a_yy += a_yy;
        self.a_yt += a_yt;
        self.a_tt += a_tt;
        self.b_y += b_y;
        self.b_t += b_t;
    }

    /// What [`OffsetSums::add`] adds to `A_yy, A_yθ, A_θθ, B_y, B_θ` (also
    /// for sums kept as arrays, as the fast path keeps them).
    #[inline(always)]
    pub fn terms(w: f64, e: f64, g_y: f64, g_t: f64, inv_var: f64) -> [f64; 5] {
        let s = w * inv_var;
        [
            s * g_y * g_y,
            s * g_y * g_t,
            s * g_t * g_t,
            s * e * g_y,
            s * e * g_t,
        ]
    }

    /// Whether `self` and `other` are equal bit for bit.
    #[inline]
    pub fn same_bits(&self, other: &OffsetSums) -> bool {
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        same(self.a_yy, other.a_yy)
            & same(self.a_yt, other.a_yt)
            & same(self.a_tt, other.a_tt)
            & same(self.b_y, other.b_y)
            & same(self.b_t, other.b_t)
    }

    /// `self + other`.
    #[inline]
    pub fn plus(&self, other: &OffsetSums) -> OffsetSums {
        OffsetSums {
            a_yy: self.a_yy + other.a_yy,
            a_yt: self.a_yt + other.a_yt,
            a_tt: self.a_tt + other.a_tt,
            b_y: self.b_y + other.b_y,
            b_t: self.b_t + other.b_t,
        }
    }
}

/// Each grid cell's offset sums over the scans seen since it was cleared,
/// and `ln F` of them, indexed by the cell's slot (the fast path's visiting
/// order, `GridLayout::slot`). Clearing is a new epoch: an entry written in
/// an older one reads as cleared, so a push does not rewrite every cell.
#[derive(Debug, Clone, Default)]
pub(crate) struct OffsetMemory {
    entries: Vec<Entry>,
    epoch: u32,
    /// Each cell's interval of the occluder's front-face end, when the
    /// width is one unknown (see `width`): cleared with the entries.
    widths: WidthMemory,
}

/// One slot of [`OffsetMemory`].
#[derive(Debug, Clone, Copy, Default)]
struct Entry {
    sums: OffsetSums,
    ln_f: f64,
    /// The memory's epoch when this was written.
    epoch: u32,
}

impl OffsetMemory {
    /// Forgets every scan.
    pub fn clear(&mut self) {
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            // Wrapped: no entry may look current.
            self.entries.fill(Entry::default());
            self.epoch = 1;
            self.widths.invalidate_all(self.epoch);
        }
    }

    /// Makes room for `cells` cells' width intervals.
    pub fn ensure_widths(&mut self, cells: usize) {
        self.widths.ensure(cells, self.epoch);
    }

    /// Slot `slot`'s remembered interval of the occluder's front-face end
    /// (the whole support of `width` if cleared).
    #[inline]
    pub fn width_interval(&self, slot: usize, width: &SharedWidth) -> (f64, f64) {
        self.widths.interval(slot, self.epoch, width)
    }

    /// Records slot `slot`'s interval of the occluder's front-face end.
    #[inline]
    pub fn set_width_interval(&mut self, slot: usize, interval: (f64, f64)) {
        self.widths.set(slot, self.epoch, interval);
    }

    /// Makes room for `cells` cells (forgetting everything if the count
    /// changed).
    pub fn ensure(&mut self, cells: usize) {
        if self.entries.len() != cells {
            self.entries = vec![
                Entry {
                    epoch: self.epoch,
                    ..Entry::default()
                };
                cells
            ];
        }
    }

    /// Slot `slot`'s sums and `ln F` (zero if cleared or out of range).
    fn get(&self, slot: usize) -> (OffsetSums, f64) {
        match self.entries.get(slot) {
            Some(e) if e.epoch == self.epoch => (e.sums, e.ln_f),
            _ => (OffsetSums::default(), 0.0),
        }
    }

    /// Forgets the scans recorded for slot `slot` (nothing if out of range).
    pub fn forget_slot(&mut self, slot: usize) {
        let epoch = self.epoch;
        self.widths.forget(slot, epoch);
        if let Some(e) = self.entries.get_mut(slot) {
            *e = Entry {
                epoch,
                ..Entry::default()
            };
        }
    }

    /// Records a scan's sums `scan` for `slot` (in range after
    /// [`OffsetMemory::ensure`]) and returns its predictive factor `ln
    /// F(S + s) − ln F(S)`. `flush` is the cell's offset to the flush pose, if it holds it (see
    /// [`OffsetPrior::flush_offset`]). (The fast path calls
    /// [`OffsetMemory::observe_reusing`].)
    #[cfg(test)]
    pub fn observe(
        &mut self,
        prior: &OffsetPrior,
        slot: usize,
        scan: &OffsetSums,
        flush: Option<[f64; 2]>,
    ) -> f64 {
        self.observe_reusing(prior, slot, scan, flush, &mut None)
    }

    /// [`OffsetMemory::observe`], reusing `last`'s answer when this slot
    /// holds the same sums and `ln F` as `last`'s did before and `scan` is
    /// the same (bit for bit, so the result is exactly `observe`'s). The
    /// cells of one occluder configuration that no paired ray corrects
    /// share their sums, so most cells are answered so. `last` must have
    /// been recorded with the same `prior` and `flush` (the caller clears
    /// it when they change); it is updated to this call's.
    #[inline]
    pub fn observe_reusing(
        &mut self,
        prior: &OffsetPrior,
        slot: usize,
        scan: &OffsetSums,
        flush: Option<[f64; 2]>,
        last: &mut Option<Observed>,
    ) -> f64 {
        if *scan == OffsetSums::default() {
            // Nothing on the occluder's front face: F(S + 0)/F(S) = 1.
            return 0.0;
        }
        if slot >= self.entries.len() {
            return prior.ln_factor_in(scan, flush);
        }
        let (sums, ln_f) = self.get(slot);
        let (after, next) = match last.as_ref().filter(|seen| {
            seen.ln_f_before.to_bits() == ln_f.to_bits()
                && seen.before.same_bits(&sums)
                && seen.scan.same_bits(scan)
        }) {
            Some(seen) => (seen.after, seen.ln_f_after),
            None => {
                let after = sums.plus(scan);
                let next = prior.ln_factor_in(&after, flush);
                *last = Some(Observed {
                    before: sums,
                    ln_f_before: ln_f,
                    scan: *scan,
                    after,
                    ln_f_after: next,
                });
                (after, next)
            }
        };
        let epoch = self.epoch;
        if let Some(e) = self.entries.get_mut(slot) {
            *e = Entry {
                sums: after,
                ln_f: next,
                epoch,
            };
        }
        next - ln_f
    }
}

impl PartialEq for OffsetMemory {
    /// Equal when every slot reads the same (whatever the epochs).
    fn eq(&self, other: &Self) -> bool {
        self.entries.len() == other.entries.len()
            && (0..self.entries.len()).all(|slot| self.get(slot) == other.get(slot))
    }
}

/// One [`OffsetMemory::observe_reusing`] call's inputs and result.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Observed {
    before: OffsetSums,
    ln_f_before: f64,
    scan: OffsetSums,
    after: OffsetSums,
    ln_f_after: f64,
}

/// An [`OffsetMemory`] behind a lock, for a model used through `&self`,
/// with a flag that a push has made it stale (it is cleared before the
/// next scan is recorded). Cloning copies the memory.
#[derive(Debug, Default)]
pub(crate) struct SharedOffsetMemory {
    memory: std::sync::Mutex<OffsetMemory>,
    stale: std::sync::atomic::AtomicBool,
}

impl SharedOffsetMemory {
    /// The memory, cleared first if a push made it stale (a lock poisoned
    /// by a panic elsewhere is taken over: the memory is plain data).
    pub fn lock(&self) -> std::sync::MutexGuard<'_, OffsetMemory> {
        let mut guard = self
            .memory
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if self.stale.swap(false, std::sync::atomic::Ordering::Relaxed) {
            guard.clear();
        }
        guard
    }

    /// Marks the memory stale: the cells' occluders have moved.
    pub fn invalidate(&self) {
        self.stale.store(true, std::sync::atomic::Ordering::Relaxed);
    }

    /// Forgets the scans recorded for `slots` only.
    pub fn forget_slots(&self, slots: impl IntoIterator<Item = usize>) {
        let mut memory = self.lock();
        for slot in slots {
            memory.forget_slot(slot);
        }
    }
}

impl Clone for SharedOffsetMemory {
    fn clone(&self) -> Self {
        let stale = self.stale.load(std::sync::atomic::Ordering::Relaxed);
        let memory = self
            .memory
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .clone();
        Self {
            memory: std::sync::Mutex::new(memory),
            stale: std::sync::atomic::AtomicBool::new(stale),
        }
    }
}

/// The prior of a cell's occluder offset: `δ_y` uniform over `±half_dy`,
/// `δ_θ` Gaussian with variance `var_dtheta`; in a cell that holds the
/// flush pose, that with weight `1 − flush` and the flush pose itself with
/// weight `flush` (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct OffsetPrior {
    /// Half the `dy` bin width (m).
    pub half_dy: f64,
    /// Variance of `δ_θ`: the `dθ` bin's `h²/12` (rad²).
    pub var_dtheta: f64,
    /// Half the `dθ` bin width (rad): which cells hold the flush pose.
    pub half_dtheta: f64,
    /// Prior probability of the flush pose in a cell that holds it, in
    /// `[0, 1)`.
    pub flush: f64,
}

impl OffsetPrior {
    /// The prior of a grid with bin widths `h_dy` (m) and `h_dtheta` (rad),
    /// and prior probability `flush` of the flush pose in the cells that
    /// hold it.
    pub fn new(h_dy: f64, h_dtheta: f64, flush: f64) -> Self {
        Self {
            half_dy: 0.5 * h_dy,
            var_dtheta: h_dtheta * h_dtheta / 12.0,
            half_dtheta: 0.5 * h_dtheta,
            flush,
        }
    }

    /// The offset `δ₀ = (−dy, −dθ)` from a cell centred at occluder depth
    /// `dy` and orientation `dθ` to the flush pose, if the cell holds it
    /// (within half a bin, edges included: a flush pose on a bin edge
    /// belongs to both cells) and the flush prior is on.
    #[inline]
    pub fn flush_offset(&self, dy: f64, dtheta: f64) -> Option<[f64; 2]> {
        let tol = 1e-12;
        (self.flush > 0.0
            && dy.abs() <= self.half_dy + tol
            && dtheta.abs() <= self.half_dtheta + tol)
            .then_some([-dy, -dtheta])
    }

    /// `ln F` of a cell: [`OffsetPrior::ln_factor`], mixed with the bound's
    /// value at `flush` (the offset to the flush pose) if the cell holds it.
    #[inline]
    pub fn ln_factor_in(&self, s: &OffsetSums, flush: Option<[f64; 2]>) -> f64 {
        let slab = self.ln_factor(s);
        let Some([y, t]) = flush else {
            return slab;
        };
        let spike =
            s.b_y * y + s.b_t * t - 0.5 * (s.a_yy * y * y + 2.0 * s.a_yt * y * t + s.a_tt * t * t);
        let (a, b) = (self.flush.ln() + spike, (-self.flush).ln_1p() + slab);
        let hi = a.max(b);
        hi + ((a - hi).exp() + (b - hi).exp()).ln()
    }

    /// `ln E_δ[exp(Bᵀδ − ½ δᵀAδ)]` over the prior.
    ///
    /// `δ_θ` is integrated first (Gaussian against Gaussian), leaving
    /// `exp(c₀ + B′δ_y − ½A′δ_y²)` with `a = A_θθ + 1/p_θ`, `A′ = A_yy −
    /// A_yθ²/a`, `B′ = B_y − B_θ A_yθ/a` and `c₀ = B_θ²/(2a) − ½ ln(p_θ a)`;
    /// then `δ_y` over its interval ([`ln_uniform_gaussian_scaled`]).
    pub fn ln_factor(&self, s: &OffsetSums) -> f64 {
        if self.var_dtheta > 0.0 {
            let a = s.a_tt + 1.0 / self.var_dtheta;
            let a_y = (s.a_yy - s.a_yt * s.a_yt / a).max(0.0);
            let b_y = s.b_y - s.b_t * s.a_yt / a;
            // e^{c₀} = e^{B_θ²/(2a)} / √(p_θ a), the root folded into the
            // one logarithm taken below.
            0.5 * s.b_t * s.b_t / a
                + ln_uniform_gaussian_scaled(
                    a_y,
                    b_y,
                    self.half_dy,
                    1.0 / (self.var_dtheta * a).sqrt(),
                )
        } else {
            ln_uniform_gaussian_scaled(s.a_yy, s.b_y, self.half_dy, 1.0)
        }
    }
}

/// `ln[(1/2H) ∫_{−H}^{H} exp(Bδ − ½Aδ²) dδ]` for `A ≥ 0`, stable for every
/// `A`, `B` (0 for `H = 0`).
///
/// With `t = √(A/2)`, `x± = ±tH − B/(2t)` the integral is `exp(B²/(2A))
/// (√π/2t)(erf(x₊) − erf(x₋))`; for `B ≥ 0` (the integral is even in `B`)
/// and `x₊ < 0` (the peak `B/A` beyond `H`) it is written with the scaled
/// `erfcx` from the value at `δ = H`. For `tH < 0.1` the curvature is taken
/// to first order: `ln sinhc(BH) − ½A E[δ²]` under the density `∝ e^{Bδ}`
/// (error below `(AH²)²/8 ≈ 5e-5`). Plus `ln scale` (`scale > 0`), folded
/// into the one logarithm taken.
#[inline]
fn ln_uniform_gaussian_scaled(a: f64, b: f64, half: f64, scale: f64) -> f64 {
    if half <= 0.0 {
        return scale.ln();
    }
    let b = b.abs();
    let t = (0.5 * a.max(0.0)).sqrt();
    let th = t * half;
    if th < 0.1 {
        let x = b * half;
        return ln_sinhc(x) - 0.5 * a * half * half * tilted_second_moment(x) + scale.ln();
    }
    let shift = b / (2.0 * t);
    let (upper, lower) = (th - shift, -th - shift);
    // (√π/2t)/(2H), the integral's factor and the uniform's density.
    let common = scale * 0.25 * std::f64::consts::PI.sqrt() / th;
    if upper >= 0.0 {
        // The peak within the interval: B²/(2A) ≤ AH²/2.
        0.5 * b * b / a + ((erf_nonneg(upper) + erf_nonneg(-lower)) * common).ln()
    } else {
        // Beyond it: erf(x₊) − erf(x₋) = erfc(p) − erfc(m), p = −x₊ < m.
        let (p, m) = (-upper, -lower);
        let gap = (m - p) * (m + p);
        let at_edge = b * half - 0.5 * a * half * half;
        // (e^{−gap} erfcx(m) < e^{−40} of erfcx(p): below rounding.)
        let far = if gap > 40.0 {
            0.0
        } else {
            (-gap).exp() * erfcx(m)
        };
        at_edge + ((erfcx(p) - far) * common).ln()
    }
}

/// `ln(sinh x / x)`.
fn ln_sinhc(x: f64) -> f64 {
    let x = x.abs();
    if x < 1e-3 {
        x * x / 6.0
    } else if x < 20.0 {
        (x.sinh() / x).ln()
    } else {
        x - (2.0 * x).ln() + (-2.0 * x).exp().ln_1p()
    }
}

/// `E[δ²]/H²` under the density `∝ e^{Bδ}` on `[−H, H]`, `x = BH`: `1 −
/// 2 coth(x)/x + 2/x²` (its series near 0).
fn tilted_second_moment(x: f64) -> f64 {
    let x = x.abs();
    if x < 0.1 {
        let x2 = x * x;
        1.0 / 3.0 + 2.0 * x2 / 45.0 - 4.0 * x2 * x2 / 945.0
    } else {
        1.0 - 2.0 / (x * x.tanh()) + 2.0 / (x * x)
    }
}

/// `erf(x)` for `x ≥ 0`: its Taylor series below 0.5 (to 1e-10), else `1 −
/// erfc(x)`.
fn erf_nonneg(x: f64) -> f64 {
    if x > 6.0 {
        // erfc(6) ≈ 2e-17: 1 to f64's precision.
        return 1.0;
    }
    if x < 0.5 {
        let x2 = x * x;
        let mut term = x;
        let mut sum = x;
        for n in 1..10 {
            term *= -x2 / n as f64;
            sum += term / (2 * n + 1) as f64;
        }
        sum * std::f64::consts::FRAC_2_SQRT_PI
    } else {
        1.0 - erfc(x)
    }
}

/// The scaled complementary error function `erfcx(x) = e^{x²} erfc(x)`
/// for `x ≥ 0` (the Chebyshev fit of [`erfc`] without its `e^{−x²}`).
fn erfcx(x: f64) -> f64 {
    let z = x.max(0.0);
    if z < 1.0 {
        return (z * z).exp() * erfc(z);
    }
    erfc_fit(z, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `ln[(1/2H)∫ exp(Bδ − ½Aδ²)]` by the composite Simpson rule on a
    /// fine grid, scaled by its maximum so that nothing overflows.
    fn quadrature(a: f64, b: f64, half: f64) -> f64 {
        let n = 200_000;
        let h = 2.0 * half / n as f64;
        let f = |d: f64| b * d - 0.5 * a * d * d;
        let peak = (0..=n)
            .map(|i| f(-half + i as f64 * h))
            .fold(f64::NEG_INFINITY, f64::max);
        let sum: f64 = (0..=n)
            .map(|i| {
                let w = if i == 0 || i == n {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                w * (f(-half + i as f64 * h) - peak).exp()
            })
            .sum();
        peak + (sum * h / 3.0 / (2.0 * half)).ln()
    }

    #[test]
    fn the_interval_integral_matches_quadrature_in_every_regime() {
        let half = 0.012;
        // A from "no ray" to "60 rays at σ = 1 cm", B from 0 to far beyond
        // the interval on both sides.
        for a in [0.0, 1.0, 100.0, 3e3, 1e4, 1e5, 6e5] {
            for b in [0.0, 1.0, -30.0, 200.0, 2e3, -1e4, 5e4] {
                let got = ln_uniform_gaussian_scaled(a, b, half, 1.0);
                let want = quadrature(a, b, half);
                let tol = if a * half * half < 0.02 { 1e-4 } else { 1e-6 };
                assert!(
                    (got - want).abs() <= tol * want.abs().max(1.0),
                    "A {a} B {b}: {got} vs {want}"
                );
            }
        }
        assert_eq!(ln_uniform_gaussian_scaled(5.0, 3.0, 0.0, 1.0), 0.0);
        // The scale is the logarithm's own.
        for (a, b) in [(0.0, 1.0), (1e4, 2e3), (6e5, 5e4)] {
            let shifted = ln_uniform_gaussian_scaled(a, b, half, 0.3) - 0.3f64.ln();
            assert!((shifted - quadrature(a, b, half)).abs() < 1e-6);
        }
    }

    /// Sums like those of a scan whose occluder explains a few dozen rays.
    fn typical_sums() -> OffsetSums {
        OffsetSums {
            a_yy: 2.5e5,
            a_yt: 1.5e4,
            a_tt: 2.0e3,
            b_y: 1.2e3,
            b_t: -60.0,
        }
    }

    #[test]
    fn the_two_dimensional_factor_matches_quadrature() {
        // δ_θ ~ N(0, p) by Gauss–Hermite-free brute force: a fine grid
        // over ±8 standard deviations, δ_y over its interval.
        let prior = OffsetPrior::new(0.024, 0.036, 0.0);
        let sums = typical_sums();
        let sd = prior.var_dtheta.sqrt();
        let n = 4000;
        let h = 16.0 * sd / n as f64;
        let mut terms = Vec::new();
        for i in 0..=n {
            let dt = -8.0 * sd + i as f64 * h;
            let density = (-0.5 * dt * dt / prior.var_dtheta).exp()
                / (std::f64::consts::TAU * prior.var_dtheta).sqrt();
            let inner = ln_uniform_gaussian_scaled(
                sums.a_yy,
                sums.b_y - sums.a_yt * dt,
                prior.half_dy,
                1.0,
            ) + sums.b_t * dt
                - 0.5 * sums.a_tt * dt * dt;
            terms.push(inner + density.ln());
        }
        let peak = terms.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let want = peak + (terms.iter().map(|t| (t - peak).exp()).sum::<f64>() * h).ln();
        let got = prior.ln_factor(&sums);
        assert!((got - want).abs() < 1e-6, "{got} vs {want}");
        // No rays: no information, F = 1.
        assert!(prior.ln_factor(&OffsetSums::default()).abs() < 1e-15);
    }

    #[test]
    fn the_flush_mixture_is_the_prior_mixture_of_both_parts() {
        let sums = typical_sums();
        let (h_y, h_t) = (0.024, 0.036);
        let off = OffsetPrior::new(h_y, h_t, 0.0);
        let on = OffsetPrior::new(h_y, h_t, 0.3);
        // Which cells hold the flush pose: within half a bin, edges
        // included, and only with the prior on.
        assert_eq!(on.flush_offset(0.0, 0.0), Some([0.0, 0.0]));
        assert_eq!(on.flush_offset(0.012, -0.018), Some([-0.012, 0.018]));
        assert_eq!(on.flush_offset(0.0121, 0.0), None);
        assert_eq!(on.flush_offset(0.0, 0.019), None);
        assert_eq!(off.flush_offset(0.0, 0.0), None);
        // The mixture, from the integrand at the flush offset written out.
        let d = [0.004, -0.01];
        let integrand = |y: f64, t: f64| {
            let quad = sums.a_yy * y * y + 2.0 * sums.a_yt * y * t + sums.a_tt * t * t;
            sums.b_y * y + sums.b_t * t - 0.5 * quad
        };
        let slab = off.ln_factor(&sums);
        for delta in [[0.0, 0.0], d] {
            let want = (0.3 * integrand(delta[0], delta[1]).exp() + 0.7 * slab.exp()).ln();
            let got = on.ln_factor_in(&sums, Some(delta));
            assert!((got - want).abs() < 1e-9, "{delta:?}: {got} vs {want}");
        }
        assert_eq!(on.ln_factor_in(&sums, None), slab);
        // Many rays pinning the occluder at the flush pose: the integral
        // pays an Occam factor, the mixture only ln(flush).
        let pinned = OffsetSums {
            a_yy: 1e9,
            a_tt: 1e7,
            ..OffsetSums::default()
        };
        assert!(off.ln_factor(&pinned) < -8.0);
        assert!((on.ln_factor_in(&pinned, Some([0.0, 0.0])) - 0.3f64.ln()).abs() < 0.01);
        // Across scans the predictive factors multiply to the mixture of
        // the sums (no rays: F = 1 as before).
        let mut memory = OffsetMemory::default();
        memory.ensure(1);
        let half = OffsetSums {
            a_yy: 0.5 * sums.a_yy,
            a_yt: 0.5 * sums.a_yt,
            a_tt: 0.5 * sums.a_tt,
            b_y: 0.5 * sums.b_y,
            b_t: 0.5 * sums.b_t,
        };
        let total = memory.observe(&on, 0, &half, Some(d)) + memory.observe(&on, 0, &half, Some(d));
        let want =
            on.ln_factor_in(&sums, Some(d)) - on.ln_factor_in(&OffsetSums::default(), Some(d));
        assert!((total - want).abs() < 1e-9, "{total} vs {want}");
        assert!(on.ln_factor_in(&OffsetSums::default(), Some(d)).abs() < 1e-15);
    }

    #[test]
    fn reusing_the_last_update_gives_each_slots_own_answer_bit_for_bit() {
        let prior = OffsetPrior::new(0.024, 0.036, 0.3);
        let flush = Some([0.004, -0.01]);
        let scan = typical_sums();
        let other = OffsetSums {
            b_y: scan.b_y + 1.0,
            ..scan
        };
        // Each slot's sums kept by hand; a scan's factor is then `ln F(S +
        // s) − ln F(S)` straight from the prior (`ln F` of a new slot 0).
        let mut sums = [OffsetSums::default(); 4];
        let ln_f = |s: &OffsetSums| {
            if *s == OffsetSums::default() {
                0.0
            } else {
                prior.ln_factor_in(s, flush)
            }
        };
        let mut memory = OffsetMemory::default();
        memory.ensure(4);
        let mut last = None;
        // Slot 1 repeats slot 0's first update and the last call slot 0's
        // second (both answered from `last`); the others differ from the
        // call before in their sums or their scan.
        let order = [
            (3, other),
            (0, scan),
            (1, scan),
            (2, other),
            (3, scan),
            (0, scan),
            (1, scan),
        ];
        for (slot, s) in order {
            let got = memory.observe_reusing(&prior, slot, &s, flush, &mut last);
            let after = sums[slot].plus(&s);
            let want = ln_f(&after) - ln_f(&sums[slot]);
            sums[slot] = after;
            assert_eq!(got.to_bits(), want.to_bits(), "slot {slot}");
            assert_eq!(memory.get(slot), (after, ln_f(&after)), "slot {slot}");
        }
    }

    #[test]
    fn a_matching_last_update_is_reused_and_any_difference_is_recomputed() {
        let prior = OffsetPrior::new(0.024, 0.036, 0.0);
        let scan = typical_sums();
        let marked = Observed {
            before: OffsetSums::default(),
            ln_f_before: 0.0,
            scan,
            after: scan,
            ln_f_after: 7.0,
        };
        let mut memory = OffsetMemory::default();
        memory.ensure(1);
        // The record's answer is taken as is (a value `ln F` never gives
        // here), stored, and the record kept.
        let mut last = Some(marked);
        assert_eq!(
            memory.observe_reusing(&prior, 0, &scan, None, &mut last),
            7.0
        );
        assert_eq!(memory.get(0), (scan, 7.0));
        // A scan that differs in one bit is computed afresh.
        let mut memory = OffsetMemory::default();
        memory.ensure(1);
        let nudged = OffsetSums {
            b_t: f64::from_bits(scan.b_t.to_bits() + 1),
            ..scan
        };
        let mut last = Some(marked);
        let got = memory.observe_reusing(&prior, 0, &nudged, None, &mut last);
        assert_eq!(got.to_bits(), prior.ln_factor_in(&nudged, None).to_bits());
        assert!(last.is_some_and(|seen| seen.scan.same_bits(&nudged)));
    }

    #[test]
    fn a_cleared_memory_reads_as_new_also_when_its_epoch_wraps() {
        let prior = OffsetPrior::new(0.024, 0.036, 0.0);
        let scan = typical_sums();
        let mut fresh = OffsetMemory::default();
        fresh.ensure(2);
        let first = fresh.observe(&prior, 0, &scan, None);
        for epoch in [0, u32::MAX - 1, u32::MAX] {
            let mut memory = OffsetMemory {
                epoch,
                ..OffsetMemory::default()
            };
            memory.ensure(2);
            memory.observe(&prior, 0, &scan, None);
            memory.observe(&prior, 1, &scan, None);
            memory.clear();
            assert_ne!(
                memory,
                fresh.clone(),
                "epoch {epoch}: cleared, fresh has slot 0"
            );
            let again = memory.observe(&prior, 0, &scan, None);
            assert_eq!(again.to_bits(), first.to_bits(), "epoch {epoch}");
            assert_eq!(memory, fresh, "epoch {epoch}: slot 1 reads as cleared");
        }
    }

    #[test]
    fn special_functions_match_known_values() {
        assert!((erf_nonneg(0.3) - 0.328_626_759_459_127_4).abs() < 1e-12);
        assert!((erf_nonneg(1.5) - 0.966_105_146_475_310_7).abs() < 1.2e-7);
        assert!((erfcx(3.0) - 0.179_001_151_181_389_9).abs() < 1.2e-7 * 0.18);
        assert!((erfcx(0.5) - 0.615_690_344_192_925_9).abs() < 1e-7);
        // The series and the closed form meet at the switch.
        assert!((tilted_second_moment(0.1 - 1e-12) - tilted_second_moment(0.1)).abs() < 1e-9);
        // E[δ²] of the tilted density on [−1, 1], by the midpoint rule.
        for x in [0.05, 0.5, 3.0, 30.0] {
            let n = 100_000;
            let (mut m0, mut m2) = (0.0, 0.0);
            for i in 0..n {
                let d = -1.0 + (i as f64 + 0.5) * 2.0 / n as f64;
                let w = (x * (d - 1.0)).exp();
                m0 += w;
                m2 += w * d * d;
            }
            assert!((tilted_second_moment(x) - m2 / m0).abs() < 1e-6, "x = {x}");
        }
    }
}
