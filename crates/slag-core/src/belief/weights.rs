//! Discrete distributions held as log-weights: normalisation by log-sum-exp,
//! weighted draws, and the argument checks shared by the beliefs' `sample`.

use rand::{Rng, RngCore};

use crate::error::{Error, Result};

/// `ln Σ exp(v_i)`, without overflow or underflow; `−∞` if every value is `−∞`
/// (or `values` is empty).
pub(crate) fn log_sum_exp(values: &[f64]) -> f64 {
    let max = values.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
    if !max.is_finite() {
        return max;
    }
    max + values
        .iter()
        .map(|v| exp_or_zero(v - max))
        .sum::<f64>()
        .ln()
}

/// Normalises `log_w` in place so that `Σ exp(log_w) = 1` and writes the
/// weights `exp(log_w)` into `linear` (one `exp` per entry). The values must
/// be finite or `−∞`; errors (leaving both buffers untouched) if every one is
/// `−∞` or one is `+∞`/NaN.
pub(crate) fn normalise_log(log_w: &mut [f64], linear: &mut [f64], what: &str) -> Result<()> {
    if log_w.iter().any(|v| v.is_nan() || *v == f64::INFINITY) {
        return Err(Error::non_finite(format!("{what} (NaN or +∞)")));
    }
    let max = log_w.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
    if max == f64::NEG_INFINITY {
        return Err(Error::DegenerateBelief {
            reason: format!("{what}: every state has zero probability"),
        });
    }
    let mut sum = 0.0;
    for (l, p) in log_w.iter().zip(linear.iter_mut()) {
        *p = exp_or_zero(l - max);
        sum += *p;
    }
    let shift = max + sum.ln();
    let scale = 1.0 / sum;
    for (l, p) in log_w.iter_mut().zip(linear.iter_mut()) {
        *l -= shift;
        *p *= scale;
    }
    Ok(())
}

/// `e^x`, with the (slow, errno-setting) underflow path of libm skipped:
/// exactly 0 below `ln` of the smallest subnormal.
#[inline]
pub(crate) fn exp_or_zero(x: f64) -> f64 {
    if x < -745.2 { 0.0 } else { x.exp() }
}

/// The Bayes measurement update in log space: `log_w += ll`, normalised,
/// with `linear = exp(log_w)`, in three passes. Errors (leaving every buffer
/// untouched) if a log-likelihood is NaN or `+∞`, or if no state keeps any
/// probability.
pub(crate) fn add_and_normalise(
    log_w: &mut [f64],
    ll: &[f64],
    linear: &mut [f64],
    what: &str,
) -> Result<()> {
    let mut max = f64::NEG_INFINITY;
    let mut bad = false;
    for (l, v) in log_w.iter().zip(ll) {
        bad |= v.is_nan() || *v == f64::INFINITY;
        max = max.max(l + v);
    }
    if bad {
        return Err(Error::non_finite(
            "log-likelihood returned by the tracking model (NaN or +∞)",
        ));
    }
    if max == f64::NEG_INFINITY {
        return Err(Error::DegenerateBelief {
            reason: format!(
                "{what}: the measurement has zero likelihood wherever the belief has mass"
            ),
        });
    }
    let mut sum = 0.0;
    for ((l, v), p) in log_w.iter_mut().zip(ll).zip(linear.iter_mut()) {
        *l += v;
        *p = exp_or_zero(*l - max);
        sum += *p;
    }
    let shift = max + sum.ln();
    let scale = 1.0 / sum;
    for (l, p) in log_w.iter_mut().zip(linear.iter_mut()) {
        *l -= shift;
        *p *= scale;
    }
    Ok(())
}

/// The most states one [`Belief::sample`](crate::belief::Belief::sample)
/// call may draw (2²⁰ = 1 048 576). The draws are returned as one vector
/// each; a larger count is refused as a typo (an
/// [`Error::InvalidArgument`] naming `count`) rather than left to abort on
/// allocation. A plan takes far fewer
/// ([`MAX_SAMPLES`](crate::planner::MAX_SAMPLES)).
pub const MAX_BELIEF_SAMPLES: usize = 1 << 20;

/// Checks `1 ≤ count ≤ MAX_BELIEF_SAMPLES` and `0 < min_relative_density ≤ 1`.
pub(crate) fn check_sample_args(count: usize, min_relative_density: f64) -> Result<()> {
    if count == 0 {
        return Err(Error::invalid("count", "need at least one sample"));
    }
    if count > MAX_BELIEF_SAMPLES {
        return Err(Error::invalid(
            "count",
            format!("need at most {MAX_BELIEF_SAMPLES} samples, got {count}"),
        ));
    }
    if !(min_relative_density > 0.0 && min_relative_density <= 1.0) {
        return Err(Error::invalid(
            "min_relative_density",
            format!("need 0 < ε ≤ 1, got {min_relative_density}"),
        ));
    }
    Ok(())
}

/// Draws `count` entries of `candidates` independently, each with
/// probability proportional to `weights[candidate]` (inverse CDF). Returns
/// the drawn candidates. `candidates` must be non-empty with indices valid
/// for `weights` and a positive total weight.
pub(crate) fn draw_weighted(
    weights: &[f64],
    candidates: &[usize],
    count: usize,
    rng: &mut dyn RngCore,
) -> Vec<usize> {
    let mut cumulative = Vec::with_capacity(candidates.len());
    let mut total = 0.0;
    for &c in candidates {
        total += weights.get(c).copied().unwrap_or(0.0);
        cumulative.push(total);
    }
    let last = candidates.len().saturating_sub(1);
    (0..count)
        .map(|_| {
            let u = rng.random::<f64>() * total;
            let k = cumulative.partition_point(|&c| c <= u).min(last);
            candidates.get(k).copied().unwrap_or(0)
        })
        .collect()
}

/// The distinctness rule of `Belief::sample`: if every draw `is_mode`, and
/// an `alternative` exists, the last draw is replaced by it.
pub(crate) fn ensure_distinct(
    draws: &mut [usize],
    is_mode: impl Fn(usize) -> bool,
    alternative: Option<usize>,
) {
    if draws.iter().all(|&i| is_mode(i))
        && let (Some(alt), Some(last)) = (alternative, draws.last_mut())
    {
        *last = alt;
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)] // a failed unwrap is a failed test
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn log_sum_exp_is_stable() {
        assert!((log_sum_exp(&[-1000.0, -1000.0]) - (-1000.0 + 2f64.ln())).abs() < 1e-12);
        assert!((log_sum_exp(&[1000.0, 1000.0]) - (1000.0 + 2f64.ln())).abs() < 1e-12);
        assert_eq!(log_sum_exp(&[f64::NEG_INFINITY; 3]), f64::NEG_INFINITY);
        let mut lw = vec![-800.0, -800.0 + 3f64.ln()]; // exp(-800) underflows
        let mut w = vec![0.0; 2];
        normalise_log(&mut lw, &mut w, "test").unwrap();
        assert!((w[0] - 0.25).abs() < 1e-13 && (w[1] - 0.75).abs() < 1e-13);
        let mut dead = vec![f64::NEG_INFINITY; 2];
        assert!(normalise_log(&mut dead, &mut w, "test").is_err());
    }

    #[test]
    fn draws_follow_the_weights() {
        let weights = [0.1, 0.0, 0.6, 0.3];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let draws = draw_weighted(&weights, &[0, 2, 3], 30_000, &mut rng);
        let freq = |k| draws.iter().filter(|&&d| d == k).count() as f64 / 30_000.0;
        // Binomial standard error ≤ 0.003; allow 5 of them.
        assert!((freq(0) - 0.1).abs() < 0.015);
        assert!((freq(2) - 0.6).abs() < 0.015);
        assert!((freq(3) - 0.3).abs() < 0.015);
        assert_eq!(freq(1), 0.0);
    }

    #[test]
    fn sample_arguments_are_checked() {
        assert!(check_sample_args(0, 0.5).is_err());
        assert!(check_sample_args(1, 0.0).is_err());
        assert!(check_sample_args(1, 1.5).is_err());
        assert!(check_sample_args(1, f64::NAN).is_err());
        assert!(check_sample_args(1, 1.0).is_ok());
        assert!(check_sample_args(MAX_BELIEF_SAMPLES, 1.0).is_ok());
        assert!(check_sample_args(MAX_BELIEF_SAMPLES + 1, 1.0).is_err());
        let (mut lw, mut w) = (vec![0.0, 0.0], vec![0.5, 0.5]);
        assert!(add_and_normalise(&mut lw, &[0.0, f64::NAN], &mut w, "t").is_err());
        assert!(add_and_normalise(&mut lw, &[f64::INFINITY, 0.0], &mut w, "t").is_err());
        let all_out = [f64::NEG_INFINITY; 2];
        assert!(add_and_normalise(&mut lw, &all_out, &mut w, "t").is_err());
        assert_eq!(
            (lw.as_slice(), w.as_slice()),
            (&[0.0, 0.0][..], &[0.5, 0.5][..])
        );
        add_and_normalise(&mut lw, &[f64::NEG_INFINITY, -3.0], &mut w, "t").unwrap();
        assert_eq!((lw[0], w[0], w[1]), (f64::NEG_INFINITY, 0.0, 1.0));
        assert!(lw[1].abs() < 1e-15);
    }
}
