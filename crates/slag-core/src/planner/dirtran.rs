//! Direct transcription of Problem 1 (docs/spec/ALGORITHM.md §4) as a [`NonlinearProgram`].
//!
//! Decision variables, in time order so the constraint Jacobian is
//! block-banded: for each step `t = 0..T−1` the action `u_t`, then every
//! sample's state at knot `t + 1` and the log-weights (or weights) of the
//! samples other than the hypothesis at knot `t + 1`. The knot-0 values
//! are the samples themselves and weight 1, so they are constants, not
//! variables, and the hypothesis's weight is 1 throughout.
//!
//! Constraints per step: the dynamics `x^i_{t+1} − f(x^i_t, u_t) = 0` for
//! every sample, the weight update for every sample but the hypothesis, and,
//! when a goal is given, `g(x¹_T) = 0` at the end.

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, check_len};
use crate::model::{Dynamics, Goal, Observation, checked_jacobians, checked_step};
use crate::nlp::{NonlinearProgram, SparseMatrix};
use crate::planner::cost::{ObservationDistance, ObservationPoint};
use crate::planner::settings::check_plan_size;

/// How the sample weights are carried as decision variables.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WeightForm {
    /// `ℓ_{t+1} = ℓ_t − φ` with cost `(1/k) Σ exp(2 ℓ_T)`: linear weight
    /// constraints and no underflow; the objective is convex in `ℓ`.
    #[default]
    Log,
    /// `w_{t+1} = w_t exp(−φ)` with cost `(1/k) Σ w_T²`, as in the paper.
    Product,
}

/// Problem 1 for given samples, horizon and (optionally) goal.
pub struct DirectTranscription<'a, D: ?Sized, O: ?Sized, G: ?Sized> {
    dynamics: &'a D,
    observation: &'a O,
    goal: Option<&'a G>,
    samples: Vec<DVector<f64>>,
    knots: usize,
    alpha: f64,
    form: WeightForm,
    distance: ObservationDistance,
    n: usize,
    m: usize,
    k: usize,
    goal_dim: usize,
    action_lower: Vec<f64>,
    action_upper: Vec<f64>,
}

impl<'a, D, O, G> DirectTranscription<'a, D, O, G>
where
    D: Dynamics + ?Sized,
    O: Observation + ?Sized,
    G: Goal + ?Sized,
{
    /// Problem 1 with samples `samples` (`samples[0]` the hypothesis, whole
    /// states sharing its known part), `knots = T ≥ 2` knots (so `T − 1`
    /// actions), action-cost weight `alpha ≥ 0`, and the goal constraint
    /// when `goal` is given.
    pub fn new(
        dynamics: &'a D,
        observation: &'a O,
        goal: Option<&'a G>,
        samples: Vec<DVector<f64>>,
        knots: usize,
        alpha: f64,
        form: WeightForm,
    ) -> Result<Self> {
        let n = dynamics.layout().dim();
        let m = dynamics.action_dim();
        let k = samples.len();
        check_plan_size(k, knots)?;
        if !(alpha.is_finite() && alpha >= 0.0) {
            return Err(Error::invalid(
                "action_cost",
                format!("need α ≥ 0, got {alpha}"),
            ));
        }
        if m == 0 {
            return Err(Error::invalid(
                "dynamics",
                "action dimension must be at least 1",
            ));
        }
        let known = dynamics.layout().known;
        for (i, s) in samples.iter().enumerate() {
            check_len(&format!("samples[{i}]"), n, s.len())?;
            crate::error::check_finite(&format!("samples[{i}]"), s.as_slice())?;
            // One robot: every sample shares the hypothesis's known part.
            let (this, first) = (&s.as_slice()[..known], &samples[0].as_slice()[..known]);
            if this != first {
                return Err(Error::invalid(
                    format!("samples[{i}]"),
                    format!(
                        "its known part {this:?} differs from the hypothesis's (samples[0]) {first:?}: \
                         the samples differ in the uncertain part only"
                    ),
                ));
            }
        }
        let bounds = dynamics.action_bounds();
        bounds.validate(m)?;
        let goal_dim = goal.map_or(0, |g| g.dim());
        Ok(Self {
            dynamics,
            observation,
            goal,
            samples,
            knots,
            alpha,
            form,
            distance: ObservationDistance::new(observation)?,
            n,
            m,
            k,
            goal_dim,
            action_lower: bounds.lower,
            action_upper: bounds.upper,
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

    /// Variables per step: `u_t`, `k` states, `k − 1` weights.
    fn block(&self) -> usize {
        self.m + self.k * self.n + self.k - 1
    }

    /// Index of `u_t`'s first component.
    fn u_index(&self, t: usize) -> usize {
        t * self.block()
    }

    /// Index of `x^i_t`'s first component (`t ≥ 1`).
    fn x_index(&self, i: usize, t: usize) -> usize {
        (t - 1) * self.block() + self.m + i * self.n
    }

    /// Index of `ℓ^i_t` (`i ≥ 1`, `t ≥ 1`).
    fn w_index(&self, i: usize, t: usize) -> usize {
        (t - 1) * self.block() + self.m + self.k * self.n + (i - 1)
    }

    /// Constraint rows per step: dynamics of every sample, then weights.
    fn rows_per_step(&self) -> usize {
        self.k * self.n + self.k - 1
    }

    /// The number of actions, `T − 1`.
    pub fn steps(&self) -> usize {
        self.knots - 1
    }

    /// The samples (`[0]` the hypothesis).
    pub fn samples(&self) -> &[DVector<f64>] {
        &self.samples
    }

    /// `x^i_t` read from `y` (`t = 0` gives the sample).
    ///
    /// # Panics
    /// As slice indexing does, if `i`, `t` or `y` is out of the problem's
    /// range (`i < k`, `t < T`, `y` of [`NonlinearProgram::num_variables`](crate::nlp::NonlinearProgram::num_variables)).
    pub fn state(&self, y: &[f64], i: usize, t: usize) -> DVector<f64> {
        if t == 0 {
            self.samples[i].clone()
        } else {
            let s = self.x_index(i, t);
            DVector::from_column_slice(&y[s..s + self.n])
        }
    }

    /// `u_t` read from `y`.
    ///
    /// # Panics
    /// As [`DirectTranscription::state`] (`t < T − 1`).
    pub fn action(&self, y: &[f64], t: usize) -> DVector<f64> {
        let s = self.u_index(t);
        DVector::from_column_slice(&y[s..s + self.m])
    }

    /// The weight variable of sample `i` at knot `t` (log or product form).
    fn weight_var(&self, y: &[f64], i: usize, t: usize) -> f64 {
        if i == 0 || t == 0 {
            match self.form {
                WeightForm::Log => 0.0,
                WeightForm::Product => 1.0,
            }
        } else {
            y[self.w_index(i, t)]
        }
    }

    /// `ln w^i_t` read from `y`.
    ///
    /// # Panics
    /// As [`DirectTranscription::state`].
    pub fn log_weight(&self, y: &[f64], i: usize, t: usize) -> f64 {
        let v = self.weight_var(y, i, t);
        match self.form {
            WeightForm::Log => v,
            WeightForm::Product => v.ln(),
        }
    }

    /// A consistent starting point: `actions` (clipped to the bounds) rolled
    /// out through the dynamics, with the weights they imply. Only the goal
    /// constraint can be violated there.
    pub fn initial_point(&self, actions: &[DVector<f64>]) -> Result<Vec<f64>> {
        check_len("initial actions", self.steps(), actions.len())?;
        let mut y = vec![0.0; self.num_variables()];
        let bounds = crate::model::ActionBounds {
            lower: self.action_lower.clone(),
            upper: self.action_upper.clone(),
        };
        let mut current: Vec<DVector<f64>> = self.samples.clone();
        let mut log_w = vec![0.0; self.k];
        for (t, u) in actions.iter().enumerate() {
            check_len(&format!("initial actions[{t}]"), self.m, u.len())?;
            let u = bounds.clip(u)?;
            let ui = self.u_index(t);
            y[ui..ui + self.m].copy_from_slice(u.as_slice());
            for (i, x) in current.iter_mut().enumerate() {
                *x = checked_step(self.dynamics, x, &u)?;
                let xi = self.x_index(i, t + 1);
                y[xi..xi + self.n].copy_from_slice(x.as_slice());
            }
            let hyp = ObservationPoint::at(self.observation, &current[0], false)?;
            for i in 1..self.k {
                let p = ObservationPoint::at(self.observation, &current[i], false)?;
                log_w[i] -= self.distance.phi(&p, &hyp)?;
                y[self.w_index(i, t + 1)] = match self.form {
                    WeightForm::Log => log_w[i],
                    WeightForm::Product => log_w[i].exp(),
                };
            }
        }
        Ok(y)
    }

    /// The actions `u_0 .. u_{T−2}` in `y`.
    pub fn actions(&self, y: &[f64]) -> Vec<DVector<f64>> {
        (0..self.steps()).map(|t| self.action(y, t)).collect()
    }

    /// Observation points of every sample at every knot `1..T`.
    fn observation_points(&self, y: &[f64], derivs: bool) -> Result<Vec<Vec<ObservationPoint>>> {
        (0..self.k)
            .map(|i| {
                (1..self.knots)
                    .map(|t| ObservationPoint::at(self.observation, &self.state(y, i, t), derivs))
                    .collect()
            })
            .collect()
    }

    /// The final weight term `(1/k) Σ_i w(i)²` and its derivative and
    /// curvature with respect to sample `i`'s final weight variable.
    fn final_term(&self, v: f64) -> (f64, f64, f64) {
        let k = self.k as f64;
        match self.form {
            WeightForm::Log => {
                let e = (2.0 * v).exp();
                (e / k, 2.0 * e / k, 4.0 * e / k)
            }
            WeightForm::Product => (v * v / k, 2.0 * v / k, 2.0 / k),
        }
    }
}

impl<D, O, G> NonlinearProgram for DirectTranscription<'_, D, O, G>
where
    D: Dynamics + ?Sized,
    O: Observation + ?Sized,
    G: Goal + ?Sized,
{
    fn num_variables(&self) -> usize {
        self.steps() * self.block()
    }

    fn num_equalities(&self) -> usize {
        self.steps() * self.rows_per_step() + self.goal_dim
    }

    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let nv = self.num_variables();
        let mut lower = vec![f64::NEG_INFINITY; nv];
        let mut upper = vec![f64::INFINITY; nv];
        for t in 0..self.steps() {
            let ui = self.u_index(t);
            lower[ui..ui + self.m].copy_from_slice(&self.action_lower);
            upper[ui..ui + self.m].copy_from_slice(&self.action_upper);
            // Weights never grow (φ ≥ 0): a valid bound that keeps exp(2ℓ)
            // from overflowing on a wild trial step.
            for i in 1..self.k {
                let wi = self.w_index(i, t + 1);
                match self.form {
                    WeightForm::Log => upper[wi] = 0.0,
                    WeightForm::Product => {
                        lower[wi] = 0.0;
                        upper[wi] = 1.0;
                    }
                }
            }
        }
        (lower, upper)
    }

    fn objective(&self, y: &[f64]) -> Result<f64> {
        let last = self.knots - 1;
        let mut f = 1.0 / self.k as f64;
        for i in 1..self.k {
            f += self.final_term(self.weight_var(y, i, last)).0;
        }
        for t in 0..self.steps() {
            f += self.alpha * self.action(y, t).norm_squared();
        }
        Ok(f)
    }

    fn gradient(&self, y: &[f64], grad: &mut [f64]) -> Result<()> {
        grad.fill(0.0);
        let last = self.knots - 1;
        for i in 1..self.k {
            grad[self.w_index(i, last)] = self.final_term(self.weight_var(y, i, last)).1;
        }
        for t in 0..self.steps() {
            let ui = self.u_index(t);
            for j in 0..self.m {
                grad[ui + j] = 2.0 * self.alpha * y[ui + j];
            }
        }
        Ok(())
    }

    fn objective_hessian(&self, y: &[f64]) -> Result<Option<SparseMatrix>> {
        let nv = self.num_variables();
        let mut hess = SparseMatrix::with_capacity(nv, nv, self.steps() * self.m + self.k);
        let last = self.knots - 1;
        for i in 1..self.k {
            let wi = self.w_index(i, last);
            hess.push(wi, wi, self.final_term(self.weight_var(y, i, last)).2)?;
        }
        if self.alpha > 0.0 {
            for t in 0..self.steps() {
                let ui = self.u_index(t);
                for j in 0..self.m {
                    hess.push(ui + j, ui + j, 2.0 * self.alpha)?;
                }
            }
        }
        Ok(Some(hess))
    }

    // Indexing by (sample, knot) mirrors the maths; iterators would hide it.
    #[allow(clippy::needless_range_loop)]
    fn equalities(&self, y: &[f64], out: &mut [f64]) -> Result<()> {
        let points = self.observation_points(y, false)?;
        let rps = self.rows_per_step();
        for t in 0..self.steps() {
            let u = self.action(y, t);
            let base = t * rps;
            for i in 0..self.k {
                let next = checked_step(self.dynamics, &self.state(y, i, t), &u)?;
                let xi = self.x_index(i, t + 1);
                for r in 0..self.n {
                    out[base + i * self.n + r] = y[xi + r] - next[r];
                }
            }
            let hyp = &points[0][t];
            for i in 1..self.k {
                let phi = self.distance.phi(&points[i][t], hyp)?;
                let (now, before) = (self.weight_var(y, i, t + 1), self.weight_var(y, i, t));
                out[base + self.k * self.n + i - 1] = match self.form {
                    WeightForm::Log => now - before + phi,
                    WeightForm::Product => now - before * (-phi).exp(),
                };
            }
        }
        if let Some(goal) = self.goal {
            let end = self.state(y, 0, self.knots - 1);
            let g = goal.residual(&end)?;
            check_len("goal residual g(x)", self.goal_dim, g.len())?;
            crate::error::check_finite_at("goal residual g(x)", g.as_slice(), || {
                format!("x = {}", crate::error::show_vector(end.as_slice()))
            })?;
            let base = self.steps() * rps;
            out[base..base + self.goal_dim].copy_from_slice(g.as_slice());
        }
        Ok(())
    }

    #[allow(clippy::needless_range_loop)]
    fn equality_jacobian(&self, y: &[f64]) -> Result<SparseMatrix> {
        let (n, m, k) = (self.n, self.m, self.k);
        let points = self.observation_points(y, true)?;
        let rps = self.rows_per_step();
        let per_step = k * (n + n * n + n * m) + (k - 1) * (2 + 2 * n);
        let mut jac = SparseMatrix::with_capacity(
            self.num_equalities(),
            self.num_variables(),
            self.steps() * per_step + self.goal_dim * n,
        );
        for t in 0..self.steps() {
            let u = self.action(y, t);
            let base = t * rps;
            let ui = self.u_index(t);
            for i in 0..k {
                let (a, b) = checked_jacobians(self.dynamics, &self.state(y, i, t), &u)?;
                let row0 = base + i * n;
                let next = self.x_index(i, t + 1);
                for r in 0..n {
                    jac.push(row0 + r, next + r, 1.0)?;
                    if t > 0 {
                        let prev = self.x_index(i, t);
                        for c in 0..n {
                            if a[(r, c)] != 0.0 {
                                jac.push(row0 + r, prev + c, -a[(r, c)])?;
                            }
                        }
                    }
                    for c in 0..m {
                        if b[(r, c)] != 0.0 {
                            jac.push(row0 + r, ui + c, -b[(r, c)])?;
                        }
                    }
                }
            }
            let hyp = &points[0][t];
            let hyp_index = self.x_index(0, t + 1);
            for i in 1..k {
                let row = base + k * n + i - 1;
                let g = self.distance.phi_gradient(&points[i][t], hyp)?;
                let before = self.weight_var(y, i, t);
                // ∂row/∂(φ): 1 in log form, w_t e^{−φ} in product form.
                let (d_phi, d_before) = match self.form {
                    WeightForm::Log => (1.0, -1.0),
                    WeightForm::Product => {
                        let e = (-g.value).exp();
                        (before * e, -e)
                    }
                };
                jac.push(row, self.w_index(i, t + 1), 1.0)?;
                if t > 0 {
                    jac.push(row, self.w_index(i, t), d_before)?;
                }
                let xi = self.x_index(i, t + 1);
                for c in 0..n {
                    jac.push(row, xi + c, d_phi * g.d_x[c])?;
                    jac.push(row, hyp_index + c, d_phi * g.d_y[c])?;
                }
            }
        }
        if let Some(goal) = self.goal {
            let x = self.state(y, 0, self.knots - 1);
            let gj = goal.jacobian(&x)?;
            if gj.shape() != (self.goal_dim, n) {
                return Err(Error::dimension(
                    "goal Jacobian (d × n entries)",
                    self.goal_dim * n,
                    gj.len(),
                ));
            }
            let base = self.steps() * rps;
            let xi = self.x_index(0, self.knots - 1);
            for r in 0..self.goal_dim {
                for c in 0..n {
                    jac.push(base + r, xi + c, gj[(r, c)])?;
                }
            }
        }
        Ok(jac)
    }
}
