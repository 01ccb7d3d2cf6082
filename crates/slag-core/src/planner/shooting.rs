//! Problem 1 condensed onto the actions alone ("single shooting").
//!
//! The states and weights of Problem 1 are functions of the actions (the
//! dynamics are deterministic and each sample's trajectory is independent),
//! so they can be eliminated: the decision variables are `u_0 .. u_{T−2}`
//! only, `J(u)` is evaluated by rolling every sample out, its gradient by
//! forward sensitivities `S_{t+1} = A_t S_t + B_t E_t`, and the only
//! nonlinear constraint left is the goal `g(x¹_T(u)) = 0`. The dynamics and
//! weight constraints then hold exactly at every iterate.
//!
//! This is the lever docs/spec/ALGORITHM.md §5 points at: the condensed problem has
//! `(T − 1)·m` variables whatever `k` and `n` (19 on step-edge against 855
//! for the direct transcription), small enough for a dense quasi-Newton
//! model of the Lagrangian, which captures the curvature of the weights
//! that the direct transcription's QP model leaves out.

use std::cell::RefCell;

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result, check_finite, check_len};
use crate::model::{Dynamics, Goal, Observation, checked_jacobians, checked_step};
use crate::nlp::{NonlinearProgram, SparseMatrix};
use crate::planner::cost::{ObservationDistance, ObservationPoint};

/// A rollout with the sensitivities of the final log-weights and of the
/// hypothesis's final state.
struct Rollout {
    y: Vec<f64>,
    /// `ln w^i_T` for `i ≥ 1`.
    final_log_weights: Vec<f64>,
    /// `∂ ln w^i_T / ∂u` for `i ≥ 1` (when derivatives were computed).
    log_weight_gradients: Option<Vec<DVector<f64>>>,
    /// `x¹_T`.
    hypothesis_end: DVector<f64>,
    /// `∂x¹_T/∂u` (when derivatives were computed).
    hypothesis_end_sensitivity: Option<DMatrix<f64>>,
}

/// Problem 1 with states and weights condensed out: a
/// [`NonlinearProgram`] over the actions.
pub struct ShootingTranscription<'a, D: ?Sized, O: ?Sized, G: ?Sized> {
    dynamics: &'a D,
    observation: &'a O,
    goal: Option<&'a G>,
    samples: Vec<DVector<f64>>,
    knots: usize,
    alpha: f64,
    distance: ObservationDistance,
    n: usize,
    m: usize,
    goal_dim: usize,
    lower: Vec<f64>,
    upper: Vec<f64>,
    cache: RefCell<Option<Rollout>>,
}

impl<'a, D, O, G> ShootingTranscription<'a, D, O, G>
where
    D: Dynamics + ?Sized,
    O: Observation + ?Sized,
    G: Goal + ?Sized,
{
    /// The condensed Problem 1 (same arguments and checks as
    /// [`DirectTranscription::new`](crate::planner::DirectTranscription::new)).
    pub fn new(
        dynamics: &'a D,
        observation: &'a O,
        goal: Option<&'a G>,
        samples: Vec<DVector<f64>>,
        knots: usize,
        alpha: f64,
    ) -> Result<Self> {
        // Reuse the direct transcription's argument checks.
        crate::planner::DirectTranscription::new(
            dynamics,
            observation,
            goal,
            samples.clone(),
            knots,
            alpha,
            crate::planner::WeightForm::Log,
        )?;
        let n = dynamics.layout().dim();
        let m = dynamics.action_dim();
        let bounds = dynamics.action_bounds();
        let steps = knots - 1;
        let lower = (0..steps)
            .flat_map(|_| bounds.lower.iter().copied())
            .collect();
        let upper = (0..steps)
            .flat_map(|_| bounds.upper.iter().copied())
            .collect();
        Ok(Self {
            dynamics,
            observation,
            goal,
            samples,
            knots,
            alpha,
            distance: ObservationDistance::new(observation)?,
            n,
            m,
            goal_dim: goal.map_or(0, |g| g.dim()),
            lower,
            upper,
            cache: RefCell::new(None),
        })
    }

    /// Uses `Γ = 2Q + H S² Hᵀ + …` with `S = diag(scale)` (see
    /// [`ObservationDistance::with_region_scale`]); `None` is the paper's `S = I`.
    pub fn with_region_scale(mut self, scale: Option<&[f64]>) -> Result<Self> {
        if let Some(scale) = scale {
            check_len(
                crate::planner::cost::REGION_SCALE_LENGTH,
                self.n,
                scale.len(),
            )?;
        }
        self.distance = self.distance.with_region_scale(scale)?;
        Ok(self)
    }

    /// The actions as one flat vector (the starting point of a solve),
    /// clipped into the bounds.
    pub fn initial_point(&self, actions: &[DVector<f64>]) -> Result<Vec<f64>> {
        check_len("initial actions", self.knots - 1, actions.len())?;
        let mut y: Vec<f64> = Vec::with_capacity((self.knots - 1) * self.m);
        for (t, u) in actions.iter().enumerate() {
            check_len(&format!("initial actions[{t}]"), self.m, u.len())?;
            check_finite(&format!("initial actions[{t}]"), u.as_slice())?;
            y.extend(u.iter());
        }
        for (v, (lo, hi)) in y.iter_mut().zip(self.lower.iter().zip(&self.upper)) {
            *v = v.clamp(*lo, *hi);
        }
        Ok(y)
    }

    /// The actions in `y`.
    pub fn actions(&self, y: &[f64]) -> Vec<DVector<f64>> {
        y.chunks_exact(self.m)
            .map(DVector::from_column_slice)
            .collect()
    }

    fn rollout(&self, y: &[f64], derivatives: bool) -> Result<()> {
        if let Some(r) = self.cache.borrow().as_ref()
            && r.y == y
            && (r.log_weight_gradients.is_some() || !derivatives)
        {
            return Ok(());
        }
        let (n, m, k) = (self.n, self.m, self.samples.len());
        let nu = y.len();
        let actions = self.actions(y);
        let mut x: Vec<DVector<f64>> = self.samples.clone();
        let mut sens: Vec<DMatrix<f64>> =
            vec![DMatrix::zeros(n, nu); if derivatives { k } else { 0 }];
        let mut log_w = vec![0.0; k];
        let mut grads = vec![DVector::zeros(nu); if derivatives { k } else { 0 }];
        for (t, u) in actions.iter().enumerate() {
            for i in 0..k {
                if derivatives {
                    let (a, b) = checked_jacobians(self.dynamics, &x[i], u)?;
                    let mut s = &a * &sens[i];
                    let mut block = s.columns_mut(t * m, m);
                    block += &b;
                    sens[i] = s;
                }
                x[i] = checked_step(self.dynamics, &x[i], u)?;
            }
            let hyp = ObservationPoint::at(self.observation, &x[0], derivatives)?;
            for i in 1..k {
                let p = ObservationPoint::at(self.observation, &x[i], derivatives)?;
                if derivatives {
                    let g = self.distance.phi_gradient(&p, &hyp)?;
                    log_w[i] -= g.value;
                    grads[i] -= sens[i].tr_mul(&g.d_x) + sens[0].tr_mul(&g.d_y);
                } else {
                    log_w[i] -= self.distance.phi(&p, &hyp)?;
                }
            }
        }
        let hypothesis_end_sensitivity = if derivatives {
            Some(sens.swap_remove(0))
        } else {
            None
        };
        *self.cache.borrow_mut() = Some(Rollout {
            y: y.to_vec(),
            final_log_weights: log_w.split_off(1),
            log_weight_gradients: if derivatives {
                Some(grads.split_off(1))
            } else {
                None
            },
            hypothesis_end: x.swap_remove(0),
            hypothesis_end_sensitivity,
        });
        Ok(())
    }

    fn with_rollout<T>(
        &self,
        y: &[f64],
        derivatives: bool,
        f: impl FnOnce(&Rollout) -> Result<T>,
    ) -> Result<T> {
        self.rollout(y, derivatives)?;
        let cache = self.cache.borrow();
        let r = cache
            .as_ref()
            .ok_or_else(|| Error::invalid("shooting transcription", "rollout cache empty"))?;
        f(r)
    }
}

impl<D, O, G> NonlinearProgram for ShootingTranscription<'_, D, O, G>
where
    D: Dynamics + ?Sized,
    O: Observation + ?Sized,
    G: Goal + ?Sized,
{
    fn num_variables(&self) -> usize {
        (self.knots - 1) * self.m
    }

    fn num_equalities(&self) -> usize {
        self.goal_dim
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (self.lower.clone(), self.upper.clone())
    }

    fn objective(&self, y: &[f64]) -> Result<f64> {
        let k = self.samples.len() as f64;
        let action = self.alpha * y.iter().map(|v| v * v).sum::<f64>();
        self.with_rollout(y, false, |r| {
            let info = (1.0
                + r.final_log_weights
                    .iter()
                    .map(|l| (2.0 * l).exp())
                    .sum::<f64>())
                / k;
            Ok(info + action)
        })
    }

    fn gradient(&self, y: &[f64], grad: &mut [f64]) -> Result<()> {
        let k = self.samples.len() as f64;
        self.with_rollout(y, true, |r| {
            for (g, v) in grad.iter_mut().zip(y) {
                *g = 2.0 * self.alpha * v;
            }
            if let Some(grads) = &r.log_weight_gradients {
                for (l, dl) in r.final_log_weights.iter().zip(grads) {
                    let c = 2.0 * (2.0 * l).exp() / k;
                    for (g, d) in grad.iter_mut().zip(dl.iter()) {
                        *g += c * d;
                    }
                }
            }
            Ok(())
        })
    }

    fn equalities(&self, y: &[f64], out: &mut [f64]) -> Result<()> {
        let Some(goal) = self.goal else { return Ok(()) };
        self.with_rollout(y, false, |r| {
            let g = goal.residual(&r.hypothesis_end)?;
            check_len("goal residual g(x)", self.goal_dim, g.len())?;
            crate::error::check_finite_at("goal residual g(x)", g.as_slice(), || {
                format!(
                    "x = {}",
                    crate::error::show_vector(r.hypothesis_end.as_slice())
                )
            })?;
            out.copy_from_slice(g.as_slice());
            Ok(())
        })
    }

    fn equality_jacobian(&self, y: &[f64]) -> Result<SparseMatrix> {
        let nu = self.num_variables();
        let Some(goal) = self.goal else {
            return Ok(SparseMatrix::new(0, nu));
        };
        self.with_rollout(y, true, |r| {
            let gj = goal.jacobian(&r.hypothesis_end)?;
            if gj.shape() != (self.goal_dim, self.n) {
                return Err(Error::dimension(
                    "goal Jacobian (d × n entries)",
                    self.goal_dim * self.n,
                    gj.len(),
                ));
            }
            let s = r
                .hypothesis_end_sensitivity
                .as_ref()
                .ok_or_else(|| Error::invalid("shooting transcription", "missing sensitivities"))?;
            let dense = gj * s;
            let mut jac = SparseMatrix::with_capacity(self.goal_dim, nu, self.goal_dim * nu);
            for r in 0..self.goal_dim {
                for c in 0..nu {
                    if dense[(r, c)] != 0.0 {
                        jac.push(r, c, dense[(r, c)])?;
                    }
                }
            }
            Ok(jac)
        })
    }
}
