//! A closed interval `[min, max]` to draw a per-trial value from, and the
//! small checks every `validate()` of the configuration is made of.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::SimError;

/// A closed interval `[min, max]`; a value is drawn uniformly from it.
/// `min == max` is allowed and fixes the value. In TOML:
/// `box_width_m = { min = 0.12, max = 0.25 }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Interval {
    /// Lower bound (same unit as the field).
    pub min: f64,
    /// Upper bound (same unit as the field), `>= min`.
    pub max: f64,
}

impl Interval {
    /// The interval `[min, max]` (not checked here: `ScenarioConfig::validate`
    /// checks every interval of a configuration).
    pub const fn new(min: f64, max: f64) -> Self {
        Self { min, max }
    }

    /// The interval `[centre - half_width, centre + half_width]`.
    pub fn centred(centre: f64, half_width: f64) -> Self {
        Self::new(centre - half_width, centre + half_width)
    }

    /// `max - min`.
    pub fn width(&self) -> f64 {
        self.max - self.min
    }

    /// The midpoint.
    pub fn mid(&self) -> f64 {
        0.5 * (self.min + self.max)
    }

    /// Whether `value` lies in the closed interval.
    pub fn contains(&self, value: f64) -> bool {
        self.min <= value && value <= self.max
    }

    /// `n >= 2` evenly spaced values from `min` to `max` inclusive (`[min]`
    /// for `n < 2`).
    pub fn linspace(&self, n: usize) -> Vec<f64> {
        if n < 2 {
            return vec![self.min];
        }
        (0..n)
            .map(|i| self.min + self.width() * i as f64 / (n - 1) as f64)
            .collect()
    }

    /// A value drawn uniformly from the interval; `min` when the interval is
    /// a point (or, unchecked, empty or not finite: never a panic).
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        if self.min < self.max && self.min.is_finite() && self.max.is_finite() {
            rng.random_range(self.min..=self.max)
        } else {
            self.min
        }
    }

    /// Both bounds finite and `min <= max`; errors name `field.min`,
    /// `field.max` or `field`.
    pub(crate) fn check(&self, field: &str) -> Result<(), SimError> {
        check_finite(&format!("{field}.min"), self.min)?;
        check_finite(&format!("{field}.max"), self.max)?;
        if self.min > self.max {
            return Err(SimError::invalid_config(
                field,
                format!("min ({}) is greater than max ({})", self.min, self.max),
            ));
        }
        // Sampling draws `min + (max − min)·u`: a width beyond f64 (e.g.
        // [-1e308, 1e308]) would make rand panic.
        if !(self.max - self.min).is_finite() {
            return Err(SimError::invalid_config(
                field,
                format!(
                    "the width max − min of [{}, {}] is not a finite number",
                    self.min, self.max
                ),
            ));
        }
        Ok(())
    }

    /// [`Interval::check`] and `min > 0`.
    pub(crate) fn check_positive(&self, field: &str) -> Result<(), SimError> {
        self.check(field)?;
        check_positive(&format!("{field}.min"), self.min)
    }

    /// [`Interval::check`] and `min >= 0`.
    pub(crate) fn check_non_negative(&self, field: &str) -> Result<(), SimError> {
        self.check(field)?;
        check_non_negative(&format!("{field}.min"), self.min)
    }
}

/// `value` is finite (not NaN, not infinite).
pub(crate) fn check_finite(field: &str, value: f64) -> Result<(), SimError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(SimError::invalid_config(
            field,
            format!("must be finite, got {value}"),
        ))
    }
}

/// `value` is finite and `> 0`.
pub(crate) fn check_positive(field: &str, value: f64) -> Result<(), SimError> {
    check_finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid_config(
            field,
            format!("must be positive, got {value}"),
        ))
    }
}

/// `value` is finite and `>= 0`.
pub(crate) fn check_non_negative(field: &str, value: f64) -> Result<(), SimError> {
    check_finite(field, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid_config(
            field,
            format!("must not be negative, got {value}"),
        ))
    }
}

/// `lo <= value <= hi`, a quantity whose sensible range `why` explains
/// (beyond it the models' arithmetic overflows: a typo such as `1e-300` m
/// is a typed error, not a NaN found later).
pub(crate) fn check_within(
    field: &str,
    value: f64,
    (lo, hi): (f64, f64),
    why: &str,
) -> Result<(), SimError> {
    check_finite(field, value)?;
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(SimError::invalid_config(
            field,
            format!(
                "must lie in [{}, {}] ({why}), got {}",
                super::number(lo),
                super::number(hi),
                super::number(value)
            ),
        ))
    }
}

/// `value >= 1` (a count).
pub(crate) fn check_count(field: &str, value: usize) -> Result<(), SimError> {
    if value >= 1 {
        Ok(())
    } else {
        Err(SimError::invalid_config(field, "must be at least 1"))
    }
}

/// `1 <= value <= max` (a count that sizes an allocation: a typo such as
/// `1e12` rays is a typed error, not an aborted allocation).
pub(crate) fn check_count_at_most(field: &str, value: usize, max: usize) -> Result<(), SimError> {
    check_count(field, value)?;
    if value <= max {
        Ok(())
    } else {
        Err(SimError::invalid_config(
            field,
            format!("must be at most {max}, got {value}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn samples_stay_inside_and_degenerate_interval_is_fixed() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let range = Interval::new(-0.1, 0.3);
        assert!((0..1000).all(|_| range.contains(range.sample(&mut rng))));
        assert_eq!(Interval::new(0.2, 0.2).sample(&mut rng), 0.2);
    }

    #[test]
    fn check_names_the_bound() {
        let err = Interval::new(f64::NAN, 1.0).check("a.b");
        assert_eq!(
            err.err().as_ref().and_then(SimError::field),
            Some("a.b.min")
        );
        let err = Interval::new(2.0, 1.0).check("a.b");
        assert_eq!(err.err().as_ref().and_then(SimError::field), Some("a.b"));
        // Both ends finite, the width not: refused before sampling panics.
        let err = Interval::new(-1e308, 1e308).check("a.b");
        assert_eq!(err.err().as_ref().and_then(SimError::field), Some("a.b"));
        assert!(Interval::new(-1e307, 1e307).check("a.b").is_ok());
    }

    #[test]
    fn linspace_includes_both_ends() {
        let v = Interval::new(0.0, 1.0).linspace(5);
        assert_eq!(v, vec![0.0, 0.25, 0.5, 0.75, 1.0]);
    }
}
