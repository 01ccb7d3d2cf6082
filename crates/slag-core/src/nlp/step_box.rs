//! The box of the QP step: variable bounds intersected with the
//! infinity-norm trust region.

use crate::nlp::eval::Bounds;

/// The box `lo ≤ Δ ≤ hi`: variable bounds intersected with `‖Δ‖∞ ≤ radius`.
#[derive(Clone, Debug)]
pub(crate) struct StepBox {
    /// Lower limits (`≤ 0`).
    pub lower: Vec<f64>,
    /// Upper limits (`≥ 0`).
    pub upper: Vec<f64>,
    /// The trust radius.
    pub radius: f64,
}

impl StepBox {
    /// The box at `y` (which lies within `bounds`) for trust radius `radius`.
    pub fn new(y: &[f64], bounds: &Bounds, radius: f64) -> Self {
        let lower = y
            .iter()
            .zip(&bounds.lower)
            .map(|(v, lo)| (lo - v).max(-radius).min(0.0));
        let upper = y
            .iter()
            .zip(&bounds.upper)
            .map(|(v, hi)| (hi - v).min(radius).max(0.0));
        Self {
            lower: lower.collect(),
            upper: upper.collect(),
            radius,
        }
    }

    /// Whether the trust region (not a variable bound) limits `delta`.
    pub fn limits(&self, delta: &[f64]) -> bool {
        let edge = (1.0 - 1e-3) * self.radius;
        delta
            .iter()
            .zip(self.lower.iter().zip(&self.upper))
            .any(|(&d, (&lo, &hi))| {
                (d >= edge && hi >= self.radius) || (d <= -edge && lo <= -self.radius)
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_box_respects_bounds() {
        let bounds = Bounds {
            lower: vec![0.0, f64::NEG_INFINITY],
            upper: vec![0.5, f64::INFINITY],
            fixed: vec![false, false],
        };
        let bx = StepBox::new(&[0.25, 3.0], &bounds, 1.0);
        assert_eq!(bx.lower, vec![-0.25, -1.0]);
        assert_eq!(bx.upper, vec![0.25, 1.0]);
        assert!(
            !bx.limits(&[0.25, 0.0]),
            "a variable bound is not the trust region"
        );
    }
}
