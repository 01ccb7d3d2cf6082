//! The robust beam likelihood of one ray, as a ratio to the likelihood of
//! "the ray hits nothing".
//!
//! A ray's reading `z` (a range below `max`, or a *no return*, exactly
//! `max`) has the likelihood
//!
//! ```text
//! L(z) = ε·U(z) + (1 − ε)·[ Σ_k π_k·N_k(z) + π_miss·[z is a no return] ]
//! U(z) = (1 − ε_nr)/max  for a range,   ε_nr  for a no return
//! ```
//!
//! where `π_k` is the probability that surface `k` is the first one the ray
//! meets, `π_miss = 1 − Σ π_k`, `ε` the outlier weight and `ε_nr` the
//! outliers' no-return probability. A surface's reading density `N_k` is
//! that of a range uniform over `μ_k ± Δ_k` (the spread of the expected
//! range over a grid cell, see `faces`) plus Gaussian noise `σ`, taken as
//! a flat top with Gaussian tails (the exact convolution to within 3 % for
//! `Δ ≤ σ`, with the same mass and flat top):
//!
//! ```text
//! N_k(z) = exp(−d²/(2σ²)) / (2Δ_k + √(2π) σ),   d = max(0, |z − μ_k| − Δ_k)
//! ```
//!
//! and for a no return its upper-tail mass `P(z ≥ max)`. Within `μ ± Δ`
//! every reading is equally likely: a truth anywhere in a cell explains a
//! reading as well as the cell's centre does, on every ray and every scan,
//! so no offset inside the cell accumulates evidence against it (a
//! Gaussian with the spread added to its variance charges such an offset on
//! every ray: measured, it moved the MAP orientation 1–3 bins for truths a
//! quarter to half a bin off in depth). With `Δ = 0` (no cell spread) `N_k`
//! is the Gaussian `𝒩(z; μ_k, σ²)`.
//!
//! Dividing by `L_miss` (all `π_k = 0`), which depends on the reading only,
//!
//! ```text
//! ρ = L / L_miss = 1 + Σ_k π_k β_k,   β_k = κ (N_k − [z is a no return]),
//! κ = (1 − ε) / L_miss
//! ```
//!
//! so `ln ρ` summed over the scan is the log-likelihood up to a constant
//! shared by all states, and `ρ > 0` always (an unexplained ray costs at
//! most `ln(ε U / (ε U + (1 − ε)·peak))`).

use crate::config::ScenarioConfig;

/// Squared standardised distance `d/σ` beyond which a hit term is taken as
/// 0: `exp(−32) ≈ 1e-14` of its peak, below `1e-10` of the outlier term.
pub(crate) const HIT_CUTOFF_SQ: f64 = 64.0;

/// The beam model's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BeamParams {
    /// Variance of the hit term (m²).
    pub hit_var: f64,
    /// Outlier weight `ε`.
    pub outlier_weight: f64,
    /// Outliers' no-return probability `ε_nr`.
    pub no_return_probability: f64,
    /// Maximum range (m).
    pub max_range: f64,
}

impl BeamParams {
    /// The parameters of a (validated) configuration.
    pub fn new(config: &ScenarioConfig) -> Self {
        let filter = &config.filter;
        let sigma = filter.hit_sigma_m(config);
        Self {
            hit_var: sigma * sigma,
            outlier_weight: filter.beam.outlier_weight,
            no_return_probability: filter.beam.outlier_no_return_probability,
            max_range: filter.max_range_m(config),
        }
    }

    /// The per-reading constants of reading `z`.
    pub fn reading(&self, z: f64) -> RayReading {
        let no_return = z >= self.max_range;
        let eps = self.outlier_weight;
        let outlier = if no_return {
            eps * self.no_return_probability
        } else {
            eps * (1.0 - self.no_return_probability) / self.max_range
        };
        let miss = outlier + if no_return { 1.0 - eps } else { 0.0 };
        RayReading {
            z,
            no_return,
            kappa: (1.0 - eps) / miss,
            max_range: self.max_range,
            sigma: self.hit_var.sqrt(),
            inv_two_var: 0.5 / self.hit_var,
            cutoff: HIT_CUTOFF_SQ * self.hit_var,
        }
    }
}

/// A surface's expected range spread over a grid cell: the reading is
/// uniform over `μ ± half_width` plus the hit noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Spread {
    /// `Δ` (m).
    pub half_width: f64,
    /// `1/(2Δ + √(2π) σ)`, the flat top's density (1/m).
    pub norm: f64,
}

impl Spread {
    /// The spread of half-width `half_width` with hit noise `sigma`.
    pub fn new(half_width: f64, sigma: f64) -> Self {
        Self {
            half_width,
            norm: 1.0 / (2.0 * half_width + (std::f64::consts::TAU).sqrt() * sigma),
        }
    }
}

/// One reading and the constants of its ratio `ρ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RayReading {
    /// The reading (m).
    pub z: f64,
    /// Whether it is a no return (`z >= max`).
    pub no_return: bool,
    /// `κ = (1 − ε)/L_miss`.
    pub kappa: f64,
    /// Maximum range (m).
    pub max_range: f64,
    /// The hit noise `σ` (m), `1/(2σ²)` and the cutoff `64 σ²` on `d²`.
    pub sigma: f64,
    pub inv_two_var: f64,
    pub cutoff: f64,
}

impl RayReading {
    /// `β = κ (N − [no return])` of a surface at expected range `mu` with
    /// cell spread `spread`.
    #[inline]
    pub fn beta(&self, mu: f64, spread: &Spread) -> f64 {
        if self.no_return {
            self.no_return_beta(mu, spread)
        } else {
            let d = (self.z - mu).abs() - spread.half_width;
            if d <= 0.0 {
                self.kappa * spread.norm
            } else if d * d > self.cutoff {
                0.0
            } else {
                self.kappa * spread.norm * (-d * d * self.inv_two_var).exp()
            }
        }
    }

    /// `β` of a no return: `κ (P(reading ≥ max) − 1)` for the flat top with
    /// Gaussian tails, `P` from its upper tail beyond `a = max − μ`:
    /// `norm·G·erfc((a − Δ)/(σ√2))` for `a ≥ Δ`, `norm·(Δ − a + G)` on the
    /// flat top and `1 − norm·G·erfc((−a − Δ)/(σ√2))` below it, with
    /// `G = σ√(2π)/2` one tail's mass. Exactly `−κ` (or 0) once the erfc
    /// term is below 1e-17.
    #[inline]
    pub fn no_return_beta(&self, mu: f64, spread: &Spread) -> f64 {
        let a = self.max_range - mu;
        let delta = spread.half_width;
        let tail = 0.5 * (std::f64::consts::TAU).sqrt() * self.sigma * spread.norm;
        let scale = std::f64::consts::SQRT_2 * self.sigma;
        let p = if a >= delta {
            let t = a - delta;
            if t * t > 72.0 * self.sigma * self.sigma {
                return -self.kappa;
            }
            tail * erfc(t / scale)
        } else if a >= -delta {
            spread.norm * (delta - a) + tail
        } else {
            let t = -a - delta;
            if t * t > 72.0 * self.sigma * self.sigma {
                return 0.0;
            }
            1.0 - tail * erfc(t / scale)
        };
        self.kappa * (p - 1.0)
    }

    /// [`RayReading::no_return_beta`] of every expected range in `mu`,
    /// into `out`, answering the common case inline: a surface whose
    /// upper tail ends well before the maximum range has exactly `−κ`.
    pub fn no_return_betas(&self, mu: &[f64], spread: &Spread, out: &mut [f64]) {
        let delta = spread.half_width;
        let far = 72.0 * self.sigma * self.sigma;
        for (b, &m) in out.iter_mut().zip(mu) {
            // `no_return_beta`'s first test, term for term.
            let a = self.max_range - m;
            let t = a - delta;
            *b = if a >= delta && t * t > far {
                -self.kappa
            } else {
                self.no_return_beta(m, spread)
            };
        }
    }

    /// `β` of a range reading from the flat top's factor `g` (1 on the top,
    /// `exp(−d²/(2σ²))` in the tails) and the density `norm`.
    #[inline]
    pub fn hit_beta(&self, gauss: f64, norm: f64) -> f64 {
        self.kappa * gauss * norm
    }
}

/// One surface of one box on one ray: the probability `q` that the ray
/// enters the box through it (given nothing in front), its expected range
/// `mu` and its term `beta`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Component {
    /// Probability that the ray enters the box through this face.
    pub q: f64,
    /// Expected range (m); `+∞` for no surface.
    pub mu: f64,
    /// `β` of the face (0 for no surface).
    pub beta: f64,
}

impl Component {
    /// No surface.
    pub const NONE: Component = Component {
        q: 0.0,
        mu: f64::INFINITY,
        beta: 0.0,
    };
}

/// A box's two visible faces on one ray (front face, near side face).
pub(crate) type BoxComponents = [Component; 2];

/// Makes the two faces' probabilities a distribution (the ray enters a
/// convex box through one face; the bin-averaged edge ramps may overlap
/// near the corner).
#[inline]
pub(crate) fn exclusive(mut c: BoxComponents) -> BoxComponents {
    let total = c[0].q + c[1].q;
    if total > 1.0 {
        c[0].q /= total;
        c[1].q /= total;
    }
    c
}

/// `ρ` of a ray that only one box can reach.
#[inline]
pub(crate) fn box_ratio(c: &BoxComponents) -> f64 {
    1.0 + c[0].q * c[0].beta + c[1].q * c[1].beta
}

/// Whether the box reaches the ray at all.
#[inline]
pub(crate) fn reaches(c: &BoxComponents) -> bool {
    c[0].q > 0.0 || c[1].q > 0.0
}

/// Ranges closer than this (m) are one surface met at once: coincident
/// faces (a flush occluder's side face on the target's, at `dx = 0`, `dθ =
/// 0`) give ranges that differ by rounding only, and by different
/// rounding on the grid's fast path and the state-by-state path.
const TIE_M: f64 = 1e-12;

/// Whether a face of `a` at range `a_mu` is met before (or with) one of
/// `b` at `b_mu`: ties, to [`TIE_M`], go to `a`.
#[inline(always)]
fn a_first(a_mu: f64, b_mu: f64) -> bool {
    a_mu <= b_mu + TIE_M
}

/// `ρ` of a ray both boxes may reach: a box's face is the first surface
/// when the ray enters that box through it and the other box is not met
/// earlier (the two boxes' sizes are independent). Ties (to [`TIE_M`]) go
/// to `a`.
#[inline]
pub(crate) fn pair_ratio(a: &BoxComponents, b: &BoxComponents) -> f64 {
    let [a0, a1] = a;
    let [b0, b1] = b;
    if a1.q == 0.0 && b1.q == 0.0 {
        // One face each (the common case): the nearer one first.
        return if a_first(a0.mu, b0.mu) {
            1.0 + a0.q * a0.beta + b0.q * b0.beta * (1.0 - a0.q)
        } else {
            1.0 + a0.q * a0.beta * (1.0 - b0.q) + b0.q * b0.beta
        };
    }
    // A face of `a` is met first unless a face of `b` is strictly nearer;
    // a face of `b` unless a face of `a` is as near or nearer.
    let before_a = |k: &Component| {
        (if a_first(k.mu, b0.mu) { 0.0 } else { b0.q })
            + (if a_first(k.mu, b1.mu) { 0.0 } else { b1.q })
    };
    let before_b = |k: &Component| {
        (if a_first(a0.mu, k.mu) { a0.q } else { 0.0 })
            + (if a_first(a1.mu, k.mu) { a1.q } else { 0.0 })
    };
    1.0 + a0.q * a0.beta * (1.0 - before_a(a0))
        + a1.q * a1.beta * (1.0 - before_a(a1))
        + b0.q * b0.beta * (1.0 - before_b(b0))
        + b1.q * b1.beta * (1.0 - before_b(b1))
}

/// The occluder's front-face term `π β` within [`pair_ratio`]`(a, b)`
/// (`b` the occluder): what its hit contributes to `ρ`.
#[inline]
pub(crate) fn second_front_term(a: &BoxComponents, b: &BoxComponents) -> f64 {
    let b0 = &b[0];
    if b0.q == 0.0 {
        return 0.0;
    }
    let before: f64 = a.iter().filter(|k| a_first(k.mu, b0.mu)).map(|k| k.q).sum();
    b0.q * b0.beta * (1.0 - before)
}

/// The first-hit probabilities `π` of the four faces (as in
/// [`pair_ratio`]), for diagnostics.
pub(crate) fn first_hit_probabilities(a: &BoxComponents, b: &BoxComponents) -> [f64; 4] {
    let pa = |ka: &Component| {
        ka.q * (1.0
            - b.iter()
                .filter(|kb| !a_first(ka.mu, kb.mu))
                .map(|kb| kb.q)
                .sum::<f64>())
    };
    let pb = |kb: &Component| {
        kb.q * (1.0
            - a.iter()
                .filter(|ka| a_first(ka.mu, kb.mu))
                .map(|ka| ka.q)
                .sum::<f64>())
    };
    [pa(&a[0]), pa(&a[1]), pb(&b[0]), pb(&b[1])]
}

/// The complementary error function, `erfc(x) = 1 − erf(x)` (Numerical
/// Recipes' Chebyshev fit, fractional error below 1.2e-7 everywhere).
pub(crate) fn erfc(x: f64) -> f64 {
    let z = x.abs();
    if z > 26.0 {
        // erfc(26) ≈ 6e-296: 0 (or 2) to f64's precision, without computing
        // with subnormal numbers.
        return if x >= 0.0 { 0.0 } else { 2.0 };
    }
    let ans = erfc_fit(z, -z * z);
    if x >= 0.0 { ans } else { 2.0 - ans }
}

/// The fit `t·exp(shift + P(t))`, `t = 1/(1 + z/2)`, with Numerical
/// Recipes' Chebyshev coefficients, for `z ≥ 0`: `erfc(z)` with `shift =
/// −z²`, the scaled `e^{z²} erfc(z)` with `shift = 0`.
#[inline]
pub(crate) fn erfc_fit(z: f64, shift: f64) -> f64 {
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = shift - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    t * poly.exp()
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn coincident_faces_go_to_the_first_box_whatever_the_rounding() {
        // A face of each box at the same range up to rounding (1e-15 m
        // either way): the first box's face is met, as at an exact tie.
        let face = |mu: f64| Component {
            q: 1.0,
            mu,
            beta: 2.0,
        };
        let a = [face(0.4), Component::NONE];
        for eps in [0.0, 1e-15, -1e-15] {
            let b = [face(0.4 + eps), Component::NONE];
            assert_eq!(pair_ratio(&a, &b), 3.0, "{eps}");
            assert_eq!(first_hit_probabilities(&a, &b), [1.0, 0.0, 0.0, 0.0]);
            assert_eq!(second_front_term(&a, &b), 0.0);
        }
        // A real gap (1 µm) is no tie.
        let b = [face(0.4 - 1e-6), Component::NONE];
        assert_eq!(first_hit_probabilities(&a, &b), [0.0, 0.0, 1.0, 0.0]);
    }

    fn params() -> BeamParams {
        BeamParams {
            hit_var: 1e-4,
            outlier_weight: 0.05,
            no_return_probability: 0.1,
            max_range: 1.0,
        }
    }

    #[test]
    fn erfc_matches_known_values() {
        for (x, v) in [
            (0.0, 1.0),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_1),
            (2.0, 0.004_677_734_981_047_266),
            (-1.0, 1.842_700_792_949_715),
        ] {
            assert!((erfc(x) - v).abs() <= 1.2e-7 * v, "erfc({x}) = {}", erfc(x));
        }
    }

    #[test]
    fn without_spread_the_hit_term_is_the_gaussian() {
        let p = params();
        let eps = p.outlier_weight;
        let reading = p.reading(0.51);
        let surface = [
            Component {
                q: 1.0,
                mu: 0.5,
                beta: reading.beta(0.5, &Spread::new(0.0, 0.01)),
            },
            Component::NONE,
        ];
        let gauss = (-0.5f64).exp() / (0.01 * std::f64::consts::TAU.sqrt());
        let u = eps * 0.9 / 1.0;
        let expected = (u + (1.0 - eps) * gauss) / u;
        assert!((box_ratio(&surface) / expected - 1.0).abs() < 1e-12);
        // A no return where a hit at 0.5 m was expected: only the outlier.
        let nr = p.reading(1.0);
        let b = nr.beta(0.5, &Spread::new(0.0, 0.01));
        let expected = (eps * 0.1) / (eps * 0.1 + 1.0 - eps);
        assert!(((1.0 + b) / expected - 1.0).abs() < 1e-9);
    }

    #[test]
    fn flat_top_is_a_density_with_the_right_tails() {
        let p = params();
        let spread = Spread::new(0.012, 0.01);
        // Integrate N over z (range readings) numerically: mass 1.
        let n = 20_000;
        let (lo, hi) = (0.2, 0.8);
        let dz = (hi - lo) / n as f64;
        let mass: f64 = (0..n)
            .map(|i| {
                let r = p.reading(lo + (i as f64 + 0.5) * dz);
                r.beta(0.5, &spread) / r.kappa
            })
            .sum::<f64>()
            * dz;
        assert!((mass - 1.0).abs() < 1e-6, "mass {mass}");
        // Flat inside μ ± Δ, Gaussian beyond.
        let at = |z: f64| {
            let r = p.reading(z);
            r.beta(0.5, &spread) / r.kappa
        };
        assert_eq!(at(0.5), at(0.511));
        let g = (-0.5f64).exp();
        assert!((at(0.522) / at(0.5) - g).abs() < 1e-12);
        // A no return's probability is the upper tail beyond the maximum:
        // continuous in μ through the flat top's ends.
        let nr = p.reading(1.0);
        let prob = |mu: f64| 1.0 + nr.beta(mu, &spread) / nr.kappa;
        for mu in [
            0.95,
            0.988 - 1e-12,
            0.988 + 1e-12,
            1.0,
            1.012 - 1e-12,
            1.012 + 1e-12,
            1.05,
        ] {
            let v = prob(mu);
            assert!((0.0..=1.0).contains(&v), "P({mu}) = {v}");
        }
        assert!((prob(0.988 - 1e-12) - prob(0.988 + 1e-12)).abs() < 1e-7);
        assert!((prob(1.012 - 1e-12) - prob(1.012 + 1e-12)).abs() < 1e-7);
        assert!((prob(1.0) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn nearer_box_hides_the_farther_one() {
        let near = [
            Component {
                q: 0.3,
                mu: 0.4,
                beta: 2.0,
            },
            Component::NONE,
        ];
        let far = [
            Component {
                q: 1.0,
                mu: 0.5,
                beta: 5.0,
            },
            Component::NONE,
        ];
        // 0.3 × 2 + 0.7 × 5.
        assert!((pair_ratio(&far, &near) - (1.0 + 0.6 + 3.5)).abs() < 1e-12);
        assert!((pair_ratio(&near, &far) - (1.0 + 0.6 + 3.5)).abs() < 1e-12);
        let pi = first_hit_probabilities(&far, &near);
        assert!((pi[0] - 0.7).abs() < 1e-12 && (pi[2] - 0.3).abs() < 1e-12);
        // With no second box the pair ratio is the box ratio.
        let none = [Component::NONE; 2];
        assert_eq!(pair_ratio(&far, &none), box_ratio(&far));
        assert_eq!(pair_ratio(&none, &near), box_ratio(&near));
        // Two faces each: the general form.
        let a = [
            near[0],
            Component {
                q: 0.5,
                mu: 0.6,
                beta: 1.0,
            },
        ];
        let b = [
            far[0],
            Component {
                q: 0.0,
                mu: 0.45,
                beta: 9.0,
            },
        ];
        let general = 1.0 + 0.3 * 2.0 + 0.5 * 1.0 * (1.0 - 1.0) + 1.0 * 5.0 * (1.0 - 0.3);
        assert!((pair_ratio(&a, &b) - general).abs() < 1e-12);
    }
}
