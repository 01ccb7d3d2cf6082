//! The QP subproblem of the ℓ1-penalty trust-region SQP, solved by Clarabel.
//!
//! At an iterate `y` with step `Δ`, constraint constants `c`, `g`, Jacobians
//! `J`, `G`, gradient `∇f` and model Hessian `H`:
//!
//! ```text
//! minimise    ∇fᵀΔ + ½ ΔᵀHΔ + μ Σ(p + q) + μ Σ t
//! subject to  c + JΔ = p − q,   g + GΔ ≤ t,   p, q, t ≥ 0,
//!             lo ≤ Δ ≤ hi      (variable bounds ∩ trust region; Δ_i = 0 if fixed)
//! ```
//!
//! Clarabel's form is `Ax + s = b`, `s ∈ K`, with `x = (Δ, p, q, t)`; the
//! zero cone holds the linearised equalities and the fixed variables, the
//! non-negative cone everything else. Its dual `z` gives the multipliers in
//! the convention `∇f + Jᵀλ + Gᵀν + z_bounds = 0`. One [`Subproblem`] is
//! assembled per iterate and serves every QP there (trust radii, penalties,
//! the feasibility LP of the penalty update, second-order corrections). The
//! box rows reach Clarabel divided by the trust radius (see
//! [`Subproblem::scaled`]); Clarabel's solver is kept while penalty and
//! radius stay, so a second-order correction only updates `b`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus,
    SupportedConeT::{self, NonnegativeConeT, ZeroConeT},
};

use crate::error::{Error, Result};
use crate::nlp::SparseMatrix;
use crate::nlp::hessian::symmetric_mul;
use crate::nlp::step_box::StepBox;

/// A solved subproblem.
#[derive(Clone, Debug)]
pub(crate) struct QpStep {
    /// The step `Δ`.
    pub delta: Vec<f64>,
    /// Multipliers `λ` of the linearised equalities.
    pub eq_mult: Vec<f64>,
    /// Multipliers `ν ≥ 0` of the linearised inequalities.
    pub ineq_mult: Vec<f64>,
    /// Net multipliers of the step box (upper minus lower; for a fixed
    /// variable, that of `Δ_i = 0`).
    pub bound_mult: Vec<f64>,
    /// `Σ(p + q) + Σt`: the ℓ1 violation of the linearised constraints as
    /// the QP sees it. Preferred to re-evaluating `c + JΔ` at the returned
    /// step, which adds Clarabel's primal residual of every row (summed over
    /// hundreds of rows it swamps the predicted reduction near a solution);
    /// the slacks are bounded by the duality gap instead.
    pub slack_l1: f64,
    /// `max(p_j + q_j, t_k)`, the largest linearised violation.
    pub slack_max: f64,
    /// Clarabel reported `AlmostSolved` rather than `Solved`.
    pub reduced_accuracy: bool,
}

/// What Clarabel made of a subproblem.
#[derive(Clone, Debug)]
pub(crate) enum QpOutcome {
    /// `Solved` or `AlmostSolved`.
    Solved(QpStep),
    /// Any other status, described.
    Failed(String),
}

/// Where each block of rows of `A` starts (zero cone: the equalities and
/// the fixed variables; non-negative cone: the rest).
#[derive(Clone, Copy, Debug)]
struct Rows {
    /// `JΔ − p + q = −c`.
    eq: usize,
    /// `Δ_i = 0` for the fixed variables.
    fixed: usize,
    /// `GΔ − t ≤ −g`.
    ineq: usize,
    /// `−p, −q, −t ≤ 0`.
    slack: usize,
    /// `Δ ≤ hi` (free variables).
    box_upper: usize,
    /// `−Δ ≤ −lo`.
    box_lower: usize,
    total: usize,
}

impl Rows {
    /// The layout for `me` equalities, `nf` fixed variables, `mi`
    /// inequalities and `nfree` free variables.
    fn new(me: usize, nf: usize, mi: usize, nfree: usize) -> Self {
        let fixed = me;
        let ineq = fixed + nf;
        let slack = ineq + mi;
        let box_upper = slack + 2 * me + mi;
        let box_lower = box_upper + nfree;
        Self {
            eq: 0,
            fixed,
            ineq,
            slack,
            box_upper,
            box_lower,
            total: box_lower + nfree,
        }
    }
}

/// The subproblem at one iterate: `P`, `A` and the cones, plus the solver
/// built for the last penalty and trust radius used.
pub(crate) struct Subproblem {
    n: usize,
    me: usize,
    mi: usize,
    free: Vec<usize>,
    fixed: Vec<usize>,
    rows: Rows,
    p: CscMatrix<f64>,
    a: CscMatrix<f64>,
    /// Indices into `a.nzval` of the step-box rows (scaled by `1/δ`).
    box_entries: Vec<usize>,
    cones: Vec<SupportedConeT<f64>>,
    gradient: Vec<f64>,
    settings: DefaultSettings<f64>,
    cached: Option<((f64, f64), DefaultSolver<f64>)>,
}

/// The data of one Clarabel solve, the step-box rows divided by the radius.
struct Scaled {
    p: CscMatrix<f64>,
    a: CscMatrix<f64>,
    q: Vec<f64>,
    b: Vec<f64>,
    /// The box rows were divided by this.
    radius: f64,
}

impl Subproblem {
    /// Builds `P` (the `n × n` upper-triangular `hessian` padded with zeros for
    /// the slacks) and `A` from validated Jacobians.
    pub fn new(
        hessian: CscMatrix<f64>,
        gradient: &[f64],
        eq_jac: &SparseMatrix,
        ineq_jac: &SparseMatrix,
        fixed_mask: &[bool],
        tolerance: f64,
        max_iterations: u32,
    ) -> Self {
        let n = gradient.len();
        let (me, mi) = (eq_jac.rows(), ineq_jac.rows());
        let nv = n + 2 * me + mi;
        let free: Vec<usize> = (0..n)
            .filter(|&i| !fixed_mask.get(i).copied().unwrap_or(false))
            .collect();
        let fixed: Vec<usize> = (0..n)
            .filter(|&i| fixed_mask.get(i).copied().unwrap_or(false))
            .collect();

        let mut p = hessian;
        p.n = nv;
        p.m = nv;
        let nnz = p.colptr.last().copied().unwrap_or(0);
        p.colptr.resize(nv + 1, nnz);

        let (nf, nfree) = (fixed.len(), free.len());
        let rows = Rows::new(me, nf, mi, nfree);
        let nnz = eq_jac.entries().len() + ineq_jac.entries().len() + 4 * me + 2 * mi;
        let nnz = nnz + nf + 2 * nfree;
        let (mut ri, mut ci, mut vals) = (
            Vec::with_capacity(nnz),
            Vec::with_capacity(nnz),
            Vec::with_capacity(nnz),
        );
        let mut push = |r: usize, c: usize, v: f64| {
            ri.push(r);
            ci.push(c);
            vals.push(v);
        };
        for &(r, c, v) in eq_jac.entries() {
            push(rows.eq + r, c, v);
        }
        for j in 0..me {
            push(rows.eq + j, n + j, -1.0);
            push(rows.eq + j, n + me + j, 1.0);
        }
        for (k, &i) in fixed.iter().enumerate() {
            push(rows.fixed + k, i, 1.0);
        }
        for &(r, c, v) in ineq_jac.entries() {
            push(rows.ineq + r, c, v);
        }
        for j in 0..mi {
            push(rows.ineq + j, n + 2 * me + j, -1.0);
        }
        for k in 0..(2 * me + mi) {
            push(rows.slack + k, n + k, -1.0);
        }
        for (k, &i) in free.iter().enumerate() {
            push(rows.box_upper + k, i, 1.0);
            push(rows.box_lower + k, i, -1.0);
        }
        let a = CscMatrix::new_from_triplets(rows.total, nv, ri, ci, vals);
        let end = a.colptr.get(n).copied().unwrap_or(0);
        let box_entries = (0..end)
            .filter(|&k| a.rowval[k] >= rows.box_upper)
            .collect();
        let cones = vec![ZeroConeT(me + nf), NonnegativeConeT(rows.total - me - nf)];
        let settings = DefaultSettings {
            verbose: false,
            presolve_enable: false,
            tol_feas: tolerance,
            tol_gap_abs: tolerance,
            tol_gap_rel: tolerance,
            max_iter: max_iterations,
            ..DefaultSettings::default()
        };
        Self {
            n,
            me,
            mi,
            free,
            fixed,
            rows,
            p,
            a,
            box_entries,
            cones,
            gradient: gradient.to_vec(),
            settings,
            cached: None,
        }
    }

    /// Clarabel's data. The rows of the step box `lo ≤ Δ ≤ hi` are divided
    /// by the radius `δ`: Clarabel's tolerances are relative to the size of
    /// its data (floored at 1), so rows of size `δ` would be met only to an
    /// absolute `tol` (useless for a small box) and a large box would loosen
    /// every other row. `quadratic` selects the QP (else the feasibility
    /// LP); `penalty` prices the slacks.
    fn scaled(
        &self,
        quadratic: bool,
        penalty: f64,
        eq: &[f64],
        ineq: &[f64],
        bx: &StepBox,
    ) -> Scaled {
        let r = bx.radius;
        let mut a = self.a.clone();
        for &k in &self.box_entries {
            a.nzval[k] /= r;
        }
        let (p, mut q) = if quadratic {
            (self.p.clone(), self.gradient.clone())
        } else {
            (CscMatrix::zeros((self.a.n, self.a.n)), vec![0.0; self.n])
        };
        q.resize(self.a.n, penalty);
        let mut b = Vec::with_capacity(self.a.m);
        b.extend(eq.iter().map(|v| -v));
        b.extend(std::iter::repeat_n(0.0, self.fixed.len()));
        b.extend(ineq.iter().map(|v| -v));
        b.extend(std::iter::repeat_n(0.0, 2 * self.me + self.mi));
        let upper = self
            .free
            .iter()
            .map(|&i| bx.upper.get(i).copied().unwrap_or(0.0) / r);
        b.extend(upper);
        let lower = self
            .free
            .iter()
            .map(|&i| -bx.lower.get(i).copied().unwrap_or(0.0) / r);
        b.extend(lower);
        Scaled {
            p,
            a,
            q,
            b,
            radius: r,
        }
    }

    /// Solves the penalised QP with penalty `penalty`, constraint constants
    /// `(eq, ineq)` (the values `c(y)`, `g(y)`, or shifted ones for a
    /// second-order correction) and step box `bx`. The solver of the last
    /// call is re-used (only `b` updated) when penalty and radius agree.
    pub fn solve(
        &mut self,
        penalty: f64,
        eq: &[f64],
        ineq: &[f64],
        bx: &StepBox,
    ) -> Result<QpOutcome> {
        let data = self.scaled(true, penalty, eq, ineq, bx);
        let key = (penalty, bx.radius);
        let mut cached = self.cached.take().filter(|(k, _)| *k == key);
        if let Some((_, solver)) = cached.as_mut()
            && solver.update_b(&data.b).is_err()
        {
            cached = None;
        }
        let mut solver = match cached {
            Some((_, solver)) => solver,
            None => self.setup(&data, &self.settings)?,
        };
        let first = self.run(&mut solver, data.radius);
        self.cached = Some((key, solver));
        self.retry_if_failed(first, &data)
    }

    /// Solves the feasibility LP `min Σ(p + q) + Σt` over the same
    /// constraints: the least ℓ1 violation of the linearisation in the box.
    pub fn solve_feasibility(&self, eq: &[f64], ineq: &[f64], bx: &StepBox) -> Result<QpOutcome> {
        let data = self.scaled(false, 1.0, eq, ineq, bx);
        let mut solver = self.setup(&data, &self.settings)?;
        let first = self.run(&mut solver, data.radius);
        self.retry_if_failed(first, &data)
    }

    /// A failed solve is retried once at Clarabel's default tolerances (if
    /// the configured ones are tighter); a success then counts as reduced
    /// accuracy, a second failure reports both statuses.
    fn retry_if_failed(&self, first: QpOutcome, data: &Scaled) -> Result<QpOutcome> {
        let QpOutcome::Failed(reason) = first else {
            return Ok(first);
        };
        let defaults = DefaultSettings::<f64>::default();
        if self.settings.tol_feas >= defaults.tol_feas {
            return Ok(QpOutcome::Failed(reason));
        }
        let loose = DefaultSettings {
            tol_feas: defaults.tol_feas,
            tol_gap_abs: defaults.tol_gap_abs,
            tol_gap_rel: defaults.tol_gap_rel,
            ..self.settings.clone()
        };
        let mut solver = self.setup(data, &loose)?;
        Ok(match self.run(&mut solver, data.radius) {
            QpOutcome::Solved(mut step) => {
                step.reduced_accuracy = true;
                QpOutcome::Solved(step)
            }
            QpOutcome::Failed(again) => QpOutcome::Failed(format!(
                "{reason}; retried at tolerance {:e}: {again}",
                defaults.tol_feas
            )),
        })
    }

    fn setup(&self, data: &Scaled, settings: &DefaultSettings<f64>) -> Result<DefaultSolver<f64>> {
        DefaultSolver::new(
            &data.p,
            &data.q,
            &data.a,
            &data.b,
            &self.cones,
            settings.clone(),
        )
        .map_err(|e| Error::QpSolver {
            reason: format!("setting up Clarabel: {e}"),
        })
    }

    /// The model's objective change `∇fᵀΔ + ½ ΔᵀHΔ` for a step `delta`.
    pub fn model_value(&self, delta: &[f64]) -> f64 {
        let hd = symmetric_mul(&self.p, delta);
        let linear: f64 = delta.iter().zip(&self.gradient).map(|(d, g)| d * g).sum();
        let quadratic: f64 = delta.iter().zip(&hd).map(|(d, h)| d * h).sum();
        linear + 0.5 * quadratic
    }

    /// Runs Clarabel; the box rows' multipliers are unscaled by `radius`.
    fn run(&self, solver: &mut DefaultSolver<f64>, radius: f64) -> QpOutcome {
        solver.solve();
        let sol = &solver.solution;
        let reduced_accuracy = match sol.status {
            SolverStatus::Solved => false,
            SolverStatus::AlmostSolved => true,
            status => {
                return QpOutcome::Failed(format!(
                    "Clarabel returned {status:?} after {} iterations",
                    sol.iterations
                ));
            }
        };
        let (n, me, mi, rows) = (self.n, self.me, self.mi, self.rows);
        if sol.x.len() != self.a.n
            || sol.z.len() != self.a.m
            || !sol.x.iter().chain(&sol.z).all(|v| v.is_finite())
        {
            return QpOutcome::Failed(format!(
                "Clarabel returned a non-finite solution ({:?})",
                sol.status
            ));
        }
        let mut bound_mult = vec![0.0; n];
        for (k, &i) in self.fixed.iter().enumerate() {
            bound_mult[i] = sol.z[rows.fixed + k];
        }
        for (k, &i) in self.free.iter().enumerate() {
            let net = sol.z[rows.box_upper + k] - sol.z[rows.box_lower + k];
            bound_mult[i] = net / radius;
        }
        let (p, rest) = sol.x[n..].split_at(me);
        let (q, t) = rest.split_at(me);
        let slack_l1 = sol.x[n..].iter().map(|v| v.max(0.0)).sum();
        let pairs = p.iter().zip(q).map(|(a, b)| a.max(0.0) + b.max(0.0));
        let slack_max = pairs
            .chain(t.iter().map(|v| v.max(0.0)))
            .fold(0.0, f64::max);
        QpOutcome::Solved(QpStep {
            delta: sol.x[..n].to_vec(),
            eq_mult: sol.z[rows.eq..rows.eq + me].to_vec(),
            ineq_mult: sol.z[rows.ineq..rows.ineq + mi].to_vec(),
            bound_mult,
            slack_l1,
            slack_max,
            reduced_accuracy,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nlp::eval::Bounds;
    use crate::nlp::hessian::upper_triangle;

    fn identity(n: usize) -> CscMatrix<f64> {
        upper_triangle(&SparseMatrix::new(n, n), 1.0)
    }

    fn free_box(n: usize, radius: f64) -> StepBox {
        let bounds = Bounds {
            lower: vec![f64::NEG_INFINITY; n],
            upper: vec![f64::INFINITY; n],
            fixed: vec![false; n],
        };
        StepBox::new(&vec![0.0; n], &bounds, radius)
    }

    fn solved(outcome: QpOutcome) -> QpStep {
        match outcome {
            QpOutcome::Solved(step) => step,
            QpOutcome::Failed(reason) => panic!("QP failed: {reason}"),
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-7
    }

    /// min ½|Δ|² s.t. Δ₀ + Δ₁ − 1 = 0: Δ = (½, ½), λ = −½.
    #[test]
    fn equality_qp_with_exact_penalty() {
        let mut j = SparseMatrix::new(1, 2);
        j.push(0, 0, 1.0).unwrap();
        j.push(0, 1, 1.0).unwrap();
        let mut sub = Subproblem::new(
            identity(2),
            &[0.0, 0.0],
            &j,
            &SparseMatrix::new(0, 2),
            &[false; 2],
            1e-10,
            100,
        );
        let step = solved(
            sub.solve(10.0, &[-1.0], &[], &free_box(2, 10.0))
                .expect("setup"),
        );
        assert!(
            close(step.delta[0], 0.5) && close(step.delta[1], 0.5),
            "{:?}",
            step.delta
        );
        assert!(close(step.eq_mult[0], -0.5), "{:?}", step.eq_mult);
        assert!(close(sub.model_value(&step.delta), 0.25));
        // A penalty below |λ| leaves the constraint violated: min a² + 0.1|2a − 1| at a = 0.1.
        let step = solved(
            sub.solve(0.1, &[-1.0], &[], &free_box(2, 10.0))
                .expect("setup"),
        );
        assert!(
            close(step.delta[0], 0.1) && close(step.delta[1], 0.1),
            "{:?}",
            step.delta
        );
        // The feasibility LP reaches the constraint.
        let lp = solved(
            sub.solve_feasibility(&[-1.0], &[], &free_box(2, 10.0))
                .expect("setup"),
        );
        assert!(close(lp.delta[0] + lp.delta[1], 1.0), "{:?}", lp.delta);
    }

    /// min ½|Δ|² − 2Δ₀ s.t. Δ₀ − 0.5 ≤ 0: Δ = (½, 0), ν = 3/2.
    #[test]
    fn inequality_qp() {
        let mut g = SparseMatrix::new(1, 2);
        g.push(0, 0, 1.0).unwrap();
        let mut sub = Subproblem::new(
            identity(2),
            &[-2.0, 0.0],
            &SparseMatrix::new(0, 2),
            &g,
            &[false; 2],
            1e-10,
            100,
        );
        let step = solved(
            sub.solve(10.0, &[], &[-0.5], &free_box(2, 10.0))
                .expect("setup"),
        );
        assert!(
            close(step.delta[0], 0.5) && close(step.delta[1], 0.0),
            "{:?}",
            step.delta
        );
        assert!(close(step.ineq_mult[0], 1.5), "{:?}", step.ineq_mult);
    }

    /// min ½|Δ|² − 5Δ₀ + 3Δ₁ in a unit box with Δ₁ fixed: Δ = (1, 0), box
    /// multipliers 4 (upper) and −3 (fixed).
    #[test]
    fn trust_region_and_fixed_variables() {
        let empty = SparseMatrix::new(0, 2);
        let bounds = Bounds {
            lower: vec![f64::NEG_INFINITY, 2.0],
            upper: vec![f64::INFINITY, 2.0],
            fixed: vec![false, true],
        };
        let bx = StepBox::new(&[0.0, 2.0], &bounds, 1.0);
        let mut sub = Subproblem::new(
            identity(2),
            &[-5.0, 3.0],
            &empty,
            &empty,
            &bounds.fixed,
            1e-10,
            100,
        );
        let step = solved(sub.solve(10.0, &[], &[], &bx).expect("setup"));
        assert!(
            close(step.delta[0], 1.0) && close(step.delta[1], 0.0),
            "{:?}",
            step.delta
        );
        assert!(
            close(step.bound_mult[0], 4.0) && close(step.bound_mult[1], -3.0),
            "{:?}",
            step.bound_mult
        );
        assert!(bx.limits(&step.delta));
        assert!(!bx.limits(&[0.5, 0.0]));
        // A smaller radius re-uses the solver (only b changes).
        let step = solved(
            sub.solve(10.0, &[], &[], &StepBox::new(&[0.0, 2.0], &bounds, 0.25))
                .expect("setup"),
        );
        assert!(close(step.delta[0], 0.25), "{:?}", step.delta);
    }
}
