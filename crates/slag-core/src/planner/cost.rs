//! The plan cost of docs/spec/ALGORITHM.md §3: the observation distance `φ`, its
//! weighting matrix `Γ`, the sample weights and the objective `J`.
//!
//! ```text
//! φ(x, y) = ½ (h(x) − h(y))ᵀ Γ(x, y)⁻¹ (h(x) − h(y))
//! Γ(x, y) = 2Q + H(x) H(x)ᵀ + H(y) H(y)ᵀ
//! w^i_1 = 1,  w^i_{t+1} = w^i_t exp(−φ(x^i_{t+1}, x^1_{t+1}))
//! J = (1/k) Σ_i (w^i_T)² + α Σ_t u_tᵀ u_t
//! ```
//!
//! `Γ`'s `H Hᵀ` terms implicitly give the region around each sample a unit
//! covariance in the state's units. [`ObservationDistance::with_region_scale`]
//! makes that region explicit, `Γ = 2Q + H S² Hᵀ + …` with `S` a diagonal of
//! per-component lengths: the paper's formula is `S = I`; a range sensor
//! over metre-scale states needs `S` of the belief's resolution, or `H Hᵀ`
//! (≥ 1 for a range that moves one-for-one with a box) swamps `Q` and no
//! plan looks informative. A known component (the robot's own state) gets
//! length 0: there is no region to discount along it.
//!
//! Weights are carried as logarithms (`ℓ = ln w`) so that a sample that a
//! plan separates well (`w ≈ 10⁻³⁰⁰`) does not underflow to an exact zero.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result, check_len};
use crate::model::{
    Dynamics, Observation, checked_observation_jacobian, checked_observe, checked_step,
    validate_covariance,
};

/// What a `region_scale` of the wrong length is named in errors.
pub(crate) const REGION_SCALE_LENGTH: &str = "region_scale (one per state component)";

/// Checks region lengths `S` (see [`ObservationDistance::with_region_scale`]):
/// each `≥ 0` with a finite square, else an error naming `region_scale[j]`.
pub(crate) fn check_region_scale(scale: &[f64]) -> Result<()> {
    match scale
        .iter()
        .position(|v| !((v * v).is_finite() && *v >= 0.0))
    {
        Some(j) => Err(Error::invalid(
            format!("region_scale[{j}]"),
            format!("need a length ≥ 0 whose square is finite, got {}", scale[j]),
        )),
        None => Ok(()),
    }
}

/// `h`, `H` and optionally `∂H/∂x_j` at one state: what `φ` and its
/// gradient need, computed once per state and shared by every pair the
/// state takes part in.
#[derive(Clone, Debug)]
pub struct ObservationPoint {
    /// `h(x)`.
    pub h: DVector<f64>,
    /// `H(x) = ∂h/∂x`.
    pub jacobian: DMatrix<f64>,
    /// `∂H/∂x_j` for each `j`, when requested.
    pub jacobian_derivatives: Option<Vec<DMatrix<f64>>>,
}

impl ObservationPoint {
    /// Evaluates the observation model at `x`; `with_derivatives` also
    /// computes `∂H/∂x_j` (needed for gradients of `φ`).
    pub fn at<O: Observation + ?Sized>(
        obs: &O,
        x: &DVector<f64>,
        with_derivatives: bool,
    ) -> Result<Self> {
        let h = checked_observe(obs, x)?;
        let jacobian = checked_observation_jacobian(obs, x)?;
        let jacobian_derivatives = if with_derivatives {
            let d = obs.jacobian_derivatives(x)?;
            check_len("observation Jacobian derivatives ∂H/∂x_j", x.len(), d.len())?;
            for dj in &d {
                if dj.shape() != jacobian.shape() {
                    return Err(Error::dimension(
                        "observation Jacobian derivative ∂H/∂x_j (entries)",
                        jacobian.len(),
                        dj.len(),
                    ));
                }
                crate::error::check_finite("observation Jacobian derivative", dj.as_slice())?;
            }
            Some(d)
        } else {
            None
        };
        Ok(Self {
            h,
            jacobian,
            jacobian_derivatives,
        })
    }
}

/// The observation distance `φ` for one observation model: holds `2Q`,
/// validated once.
#[derive(Clone, Debug)]
pub struct ObservationDistance {
    two_q: DMatrix<f64>,
    /// `S²` per state component; `None` is `S = I`.
    region_scale2: Option<DVector<f64>>,
}

/// `φ(x, y)` with its gradients with respect to both states.
#[derive(Clone, Debug)]
pub struct PhiGradient {
    /// `φ(x, y)`.
    pub value: f64,
    /// `∂φ/∂x`.
    pub d_x: DVector<f64>,
    /// `∂φ/∂y`.
    pub d_y: DVector<f64>,
}

impl ObservationDistance {
    /// Checks the model's `Q` (symmetric positive definite, `p × p`).
    pub fn new<O: Observation + ?Sized>(obs: &O) -> Result<Self> {
        let q = obs.noise_covariance();
        validate_covariance("observation noise covariance Q", &q, obs.observation_dim())?;
        Ok(Self {
            two_q: 2.0 * q,
            region_scale2: None,
        })
    }

    /// Uses `Γ = 2Q + H S² Hᵀ + …` with `S = diag(scale)` (one finite,
    /// non-negative length per state component; `None` restores `S = I`).
    pub fn with_region_scale(mut self, scale: Option<&[f64]>) -> Result<Self> {
        self.region_scale2 = match scale {
            None => None,
            Some(scale) => {
                check_region_scale(scale)?;
                Some(DVector::from_iterator(
                    scale.len(),
                    scale.iter().map(|v| v * v),
                ))
            }
        };
        Ok(self)
    }

    /// `H S² Hᵀ` for one point.
    fn spread(&self, p: &ObservationPoint) -> Result<DMatrix<f64>> {
        match &self.region_scale2 {
            None => Ok(&p.jacobian * p.jacobian.transpose()),
            Some(s2) => {
                check_len(REGION_SCALE_LENGTH, p.jacobian.ncols(), s2.len())?;
                let mut hs = p.jacobian.clone();
                for (j, mut col) in hs.column_iter_mut().enumerate() {
                    col *= s2[j];
                }
                Ok(hs * p.jacobian.transpose())
            }
        }
    }

    /// `Γ(x, y) = 2Q + H(x) S² H(x)ᵀ + H(y) S² H(y)ᵀ` (`S = I` unless set).
    pub fn gamma(&self, x: &ObservationPoint, y: &ObservationPoint) -> Result<DMatrix<f64>> {
        Ok(&self.two_q + self.spread(x)? + self.spread(y)?)
    }

    /// `Γ⁻¹ (h(x) − h(y))` and `h(x) − h(y)`.
    fn whitened_difference(
        &self,
        x: &ObservationPoint,
        y: &ObservationPoint,
    ) -> Result<(DVector<f64>, DVector<f64>)> {
        let d = &x.h - &y.h;
        let chol = self
            .gamma(x, y)?
            .cholesky()
            .ok_or_else(|| Error::NotPositiveDefinite {
                what: "Γ(x, y) = 2Q + H(x)H(x)ᵀ + H(y)H(y)ᵀ".into(),
            })?;
        let s = chol.solve(&d);
        Ok((s, d))
    }

    /// `φ(x, y)`.
    pub fn phi(&self, x: &ObservationPoint, y: &ObservationPoint) -> Result<f64> {
        let (s, d) = self.whitened_difference(x, y)?;
        Ok(0.5 * d.dot(&s))
    }

    /// `φ(x, y)` and its exact gradients, including the dependence of `Γ` on
    /// the states (`∂Γ/∂x_j = D_j S² Hᵀ + H S² D_jᵀ` with `D_j = ∂H/∂x_j`),
    /// so both points need their Jacobian derivatives.
    pub fn phi_gradient(&self, x: &ObservationPoint, y: &ObservationPoint) -> Result<PhiGradient> {
        let (s, d) = self.whitened_difference(x, y)?;
        let value = 0.5 * d.dot(&s);
        let side = |p: &ObservationPoint, sign: f64| -> Result<DVector<f64>> {
            let derivs = p.jacobian_derivatives.as_ref().ok_or_else(|| {
                Error::invalid(
                    "ObservationPoint",
                    "φ gradient needs the Jacobian derivatives (with_derivatives = true)",
                )
            })?;
            let hts = p.jacobian.transpose() * &s;
            let weighted = match &self.region_scale2 {
                None => hts.clone(),
                Some(s2) => hts.component_mul(s2),
            };
            let mut g = sign * &hts;
            for (j, dj) in derivs.iter().enumerate() {
                g[j] -= (dj.transpose() * &s).dot(&weighted);
            }
            Ok(g)
        };
        Ok(PhiGradient {
            value,
            d_x: side(x, 1.0)?,
            d_y: side(y, -1.0)?,
        })
    }
}

/// `φ(x, y)` evaluated directly from a model (convenience for tests and
/// one-off use; planning code shares [`ObservationPoint`]s instead).
pub fn phi<O: Observation + ?Sized>(obs: &O, x: &DVector<f64>, y: &DVector<f64>) -> Result<f64> {
    let distance = ObservationDistance::new(obs)?;
    let a = ObservationPoint::at(obs, x, false)?;
    let b = ObservationPoint::at(obs, y, false)?;
    distance.phi(&a, &b)
}

/// A plan rolled out from its samples: the trajectories, the log-weights
/// and the cost terms.
#[derive(Clone, Debug)]
pub struct PlanEvaluation {
    /// `states[i][t]`: sample `i`'s state at knot `t` (`t = 0..T`; index 0 is
    /// the sample itself). Sample 0 is the hypothesis.
    pub states: Vec<Vec<DVector<f64>>>,
    /// `log_weights[i][t] = ln w^i_t` (so `log_weights[0][t] = 0`).
    pub log_weights: Vec<Vec<f64>>,
    /// `confusion[t] = (1/k) Σ_i (w^i_t)²`: the information term of `J` for
    /// the plan's first `t` actions (1 at `t = 0`, decreasing).
    pub confusion: Vec<f64>,
    /// `α Σ_t u_tᵀ u_t`.
    pub action_cost: f64,
    /// `J = confusion[T − 1] + action_cost`.
    pub cost: f64,
}

/// Rolls `actions` (`T − 1` of them) out from every sample (`samples[0]` is
/// the hypothesis) through `dynamics`, and evaluates the weights and `J`
/// with action-cost weight `alpha`. This is the ground truth a direct
/// transcription's solution is checked against.
pub fn evaluate_plan<D, O>(
    dynamics: &D,
    obs: &O,
    samples: &[DVector<f64>],
    actions: &[DVector<f64>],
    alpha: f64,
) -> Result<PlanEvaluation>
where
    D: Dynamics + ?Sized,
    O: Observation + ?Sized,
{
    evaluate_plan_with(
        dynamics,
        obs,
        &ObservationDistance::new(obs)?,
        samples,
        actions,
        alpha,
    )
}

/// [`evaluate_plan`] with a given [`ObservationDistance`] (e.g. with a
/// region scale).
pub fn evaluate_plan_with<D, O>(
    dynamics: &D,
    obs: &O,
    distance: &ObservationDistance,
    samples: &[DVector<f64>],
    actions: &[DVector<f64>],
    alpha: f64,
) -> Result<PlanEvaluation>
where
    D: Dynamics + ?Sized,
    O: Observation + ?Sized,
{
    let n = dynamics.layout().dim();
    let m = dynamics.action_dim();
    if samples.is_empty() {
        return Err(Error::invalid("samples", "need at least the hypothesis"));
    }
    for (i, s) in samples.iter().enumerate() {
        check_len(&format!("samples[{i}]"), n, s.len())?;
    }
    for (t, u) in actions.iter().enumerate() {
        check_len(&format!("actions[{t}]"), m, u.len())?;
    }
    let k = samples.len();
    let mut states = Vec::with_capacity(k);
    for s in samples {
        let mut traj = Vec::with_capacity(actions.len() + 1);
        traj.push(s.clone());
        for u in actions {
            let next = checked_step(dynamics, traj.last().unwrap_or(s), u)?;
            traj.push(next);
        }
        states.push(traj);
    }
    let knots = actions.len() + 1;
    let mut log_weights = vec![vec![0.0; knots]; k];
    for t in 1..knots {
        let hyp = ObservationPoint::at(obs, &states[0][t], false)?;
        for i in 1..k {
            let p = ObservationPoint::at(obs, &states[i][t], false)?;
            log_weights[i][t] = log_weights[i][t - 1] - distance.phi(&p, &hyp)?;
        }
    }
    let confusion: Vec<f64> = (0..knots)
        .map(|t| log_weights.iter().map(|l| (2.0 * l[t]).exp()).sum::<f64>() / k as f64)
        .collect();
    let action_cost = alpha * actions.iter().map(|u| u.norm_squared()).sum::<f64>();
    let cost = confusion[knots - 1] + action_cost;
    Ok(PlanEvaluation {
        states,
        log_weights,
        confusion,
        action_cost,
        cost,
    })
}
