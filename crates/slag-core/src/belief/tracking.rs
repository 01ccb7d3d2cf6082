//! The tracking model a filter uses: a likelihood and the world's motion.

use nalgebra::{DMatrix, DVector};

use crate::error::{Error, Result, check_finite, check_len};
use crate::model::{Dynamics, Observation, StateLayout, validate_covariance};

/// One executed action, as the filter sees it: where the robot was, what it
/// did, and where it is now (known parts of the state).
#[derive(Clone, Copy, Debug)]
pub struct Transition<'a> {
    /// The known state before the action.
    pub known_before: &'a [f64],
    /// The action taken.
    pub action: &'a [f64],
    /// The known state after the action (the one the measurement is taken at).
    pub known_after: &'a [f64],
}

/// What a filter needs to know of the world: how likely a measurement is in
/// a given state, and how an action moves the uncertain part.
///
/// The tracking model may be richer than the planning model (the box
/// scenario tracks with the full scan but plans with a single ray).
///
/// # Example
///
/// ```
/// use nalgebra::{DVector, dvector};
/// use slag_core::belief::TrackingModel;
/// use slag_core::model::StateLayout;
///
/// /// Range to a wall at uncertain position w from a sensor at known position q.
/// struct Wall;
/// impl TrackingModel for Wall {
///     fn layout(&self) -> StateLayout { StateLayout::new(1, 1) }
///     fn expected_observation(&self, known: &[f64], w: &[f64]) -> slag_core::Result<DVector<f64>> {
///         Ok(dvector![w[0] - known[0]])
///     }
///     fn log_likelihood(&self, known: &[f64], w: &[f64], z: &[f64]) -> slag_core::Result<f64> {
///         let r = z[0] - (w[0] - known[0]);
///         Ok(-0.5 * r * r / 1e-4)
///     }
/// }
/// assert!(Wall.log_likelihood(&[0.0], &[1.0], &[1.0]).unwrap() == 0.0);
/// ```
pub trait TrackingModel {
    /// The state layout (the filter's belief is over the uncertain part).
    fn layout(&self) -> StateLayout;

    /// The noise-free observation at `(known, uncertain)`.
    fn expected_observation(&self, known: &[f64], uncertain: &[f64]) -> Result<DVector<f64>>;

    /// `log p(z | known, uncertain)` up to an additive constant shared by all
    /// states.
    fn log_likelihood(&self, known: &[f64], uncertain: &[f64], z: &[f64]) -> Result<f64>;

    /// `log p(z | known, states[i])` for a batch of uncertain states stored
    /// row-major in `states` (`out.len()` rows of `layout().uncertain`
    /// values). Override when a vectorised form is much faster; the default
    /// calls [`TrackingModel::log_likelihood`] per state, and errors if the
    /// layout has no uncertain component (an [`Error::InvalidArgument`]) or
    /// `states` does not hold `out.len()` rows (an
    /// [`Error::DimensionMismatch`]).
    fn log_likelihood_batch(
        &self,
        known: &[f64],
        states: &[f64],
        z: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        let d = self.layout().uncertain;
        check_uncertain(d)?;
        let values = out.len().checked_mul(d).ok_or_else(|| {
            Error::invalid("out", "out.len() × the uncertain dimension overflows")
        })?;
        check_len(
            "states (out.len() rows of layout().uncertain values)",
            values,
            states.len(),
        )?;
        for (row, o) in states.chunks_exact(d).zip(out.iter_mut()) {
            *o = self.log_likelihood(known, row, z)?;
        }
        Ok(())
    }

    /// [`TrackingModel::log_likelihood_batch`] where only the states with
    /// `selected[i]` are needed: a filter skipping negligible cells (see
    /// [`HistogramFilter::skip_negligible`](crate::belief::HistogramFilter::skip_negligible))
    /// calls this and overwrites `out[i]` of the others, so a model may
    /// leave them as they are. `selected.len() == out.len()`. Override when
    /// skipping states saves time; the default evaluates the whole batch.
    fn log_likelihood_batch_selected(
        &self,
        known: &[f64],
        states: &[f64],
        z: &[f64],
        selected: &[bool],
        out: &mut [f64],
    ) -> Result<()> {
        let _ = selected;
        self.log_likelihood_batch(known, states, z, out)
    }

    /// Moves the uncertain state `uncertain` by the action in `transition`,
    /// writing the result into `out`. Returns `false` (and leaves `out`
    /// untouched) when the world is static under this action, so filters can
    /// skip the process update. Default: a static world.
    fn propagate(
        &self,
        _transition: &Transition<'_>,
        _uncertain: &[f64],
        _out: &mut [f64],
    ) -> Result<bool> {
        Ok(false)
    }

    /// Whether [`TrackingModel::propagate`] may return `true` for any of
    /// `states` (uncertain states, concatenated) under `transition`: a
    /// cheap, conservative test that lets a filter skip asking every state.
    /// `false` must mean that no state of `states` moves. Default `true`.
    fn may_move(&self, _transition: &Transition<'_>, _states: &[f64]) -> Result<bool> {
        Ok(true)
    }

    /// Called by the histogram filter after a process update in which some
    /// state moved: `moved_in[c]` is the mass cell `c` received from the
    /// cells whose state [`TrackingModel::propagate`] moved (its own
    /// included) and `mass[c]` its whole new mass, both before the process
    /// noise's blur and on the same (unnormalised) scale. For a model that
    /// keeps per-cell memory of past measurements (a Rao–Blackwellised
    /// filter) and must forget it where a cell's mass is mostly new, not
    /// wherever some moved state lands. Default: nothing.
    fn cells_moved(&self, _moved_in: &[f64], _mass: &[f64]) -> Result<()> {
        Ok(())
    }

    /// Standard deviation of the process noise per uncertain component
    /// (added after [`TrackingModel::propagate`] when the world moved), or
    /// `None` for none. Default: `None`.
    fn process_noise_std(&self) -> Option<Vec<f64>> {
        None
    }
}

/// Errors unless a layout's uncertain dimension `d` is at least 1: a belief
/// (and so a filter) is over the uncertain part, which must not be empty.
pub(crate) fn check_uncertain(d: usize) -> Result<()> {
    if d == 0 {
        Err(Error::invalid(
            "layout uncertain",
            "the tracking model's state layout has no uncertain component (need uncertain ≥ 1)",
        ))
    } else {
        Ok(())
    }
}

/// How the uncertain part moves between measurements, for
/// [`GaussianTracking::new`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UncertainMotion {
    /// It never moves (a static world, as in the step-edge domain): the
    /// filter's process update is skipped.
    Static,
    /// It moves as the uncertain part of the [`Dynamics`]' `f(x, u)` says
    /// (e.g. an object the robot pushes).
    Dynamics,
}

/// A [`TrackingModel`] built from planning models: the likelihood is the
/// Gaussian `N(z; h(x), Q)` of an [`Observation`], and the world moves as the
/// uncertain part of a [`Dynamics`] says.
#[derive(Clone, Debug)]
pub struct GaussianTracking<D, O> {
    dynamics: D,
    observation: O,
    layout: StateLayout,
    /// Cholesky factor `L` of `Q = L Lᵀ`.
    q_chol: DMatrix<f64>,
    static_world: bool,
    /// With outliers: `(ln(1 − w) + ln N's normaliser, ln(w·density))`.
    outliers: Option<(f64, f64)>,
}

impl<D: Dynamics, O: Observation> GaussianTracking<D, O> {
    /// Builds the model, checking that `Q` is positive definite and that
    /// the dynamics' layout has an uncertain part (`uncertain ≥ 1`). With
    /// [`UncertainMotion::Static`] the process update is skipped (the
    /// uncertain part never moves, as in the step-edge domain).
    pub fn new(dynamics: D, observation: O, motion: UncertainMotion) -> Result<Self> {
        let static_world = motion == UncertainMotion::Static;
        check_uncertain(dynamics.layout().uncertain)?;
        let p = observation.observation_dim();
        let q = observation.noise_covariance();
        validate_covariance("observation noise covariance Q", &q, p)?;
        let q_chol = q
            .cholesky()
            .ok_or_else(|| Error::NotPositiveDefinite {
                what: "observation noise covariance Q".into(),
            })?
            .l();
        let layout = dynamics.layout();
        Ok(Self {
            dynamics,
            observation,
            layout,
            q_chol,
            static_world,
            outliers: None,
        })
    }

    /// Makes the likelihood robust to outliers: a measurement is unrelated
    /// to the state with probability `weight` (in `(0, 1)`), and then has
    /// the density `density` (`> 0`; for a reading uniform over the
    /// sensor's range, one over that range's volume), so
    /// `p(z | x) = (1 − w) N(z; h(x), Q) + w · density`. A single wild
    /// reading then costs every state about the same instead of moving the
    /// belief onto whatever state explains it least badly (without it, one
    /// reading far from all of them collapses a histogram onto its edge).
    /// Errors name `weight` or `density`.
    pub fn with_outliers(mut self, weight: f64, density: f64) -> Result<Self> {
        if !(weight > 0.0 && weight < 1.0) {
            return Err(Error::invalid(
                "outlier weight",
                format!("need 0 < w < 1, got {weight}"),
            ));
        }
        if !(density.is_finite() && density > 0.0) {
            return Err(Error::invalid(
                "outlier density",
                format!("need a finite density > 0, got {density}"),
            ));
        }
        let p = self.q_chol.nrows() as f64;
        // ln N(z; h, Q) = −½ p ln 2π − Σ ln L_ii − ½ |L⁻¹ r|².
        let ln_norm =
            -0.5 * p * std::f64::consts::TAU.ln() - self.q_chol.diagonal().map(f64::ln).sum();
        self.outliers = Some(((-weight).ln_1p() + ln_norm, (weight * density).ln()));
        Ok(self)
    }

    /// The planning dynamics.
    pub fn dynamics(&self) -> &D {
        &self.dynamics
    }

    /// The planning observation.
    pub fn observation(&self) -> &O {
        &self.observation
    }
}

impl<D: Dynamics, O: Observation> TrackingModel for GaussianTracking<D, O> {
    fn layout(&self) -> StateLayout {
        self.layout
    }

    fn expected_observation(&self, known: &[f64], uncertain: &[f64]) -> Result<DVector<f64>> {
        let x = self.layout.join(known, uncertain)?;
        crate::model::checked_observe(&self.observation, &x)
    }

    fn log_likelihood(&self, known: &[f64], uncertain: &[f64], z: &[f64]) -> Result<f64> {
        let p = self.observation.observation_dim();
        check_len("measurement z", p, z.len())?;
        check_finite("measurement z", z)?;
        let expected = self.expected_observation(known, uncertain)?;
        let residual = DVector::from_column_slice(z) - expected;
        let whitened = self
            .q_chol
            .solve_lower_triangular(&residual)
            .ok_or_else(|| Error::NotPositiveDefinite {
                what: "observation noise covariance Q".into(),
            })?;
        let gaussian = -0.5 * whitened.norm_squared();
        Ok(match self.outliers {
            None => gaussian,
            Some((ln_inlier, ln_outlier)) => {
                // ln(e^a + e^b), from the larger term.
                let a = ln_inlier + gaussian;
                let (hi, lo) = if a >= ln_outlier {
                    (a, ln_outlier)
                } else {
                    (ln_outlier, a)
                };
                hi + (lo - hi).exp().ln_1p()
            }
        })
    }

    /// The selected states alone, one [`TrackingModel::log_likelihood`]
    /// each (the others' `out` is left as it is).
    fn log_likelihood_batch_selected(
        &self,
        known: &[f64],
        states: &[f64],
        z: &[f64],
        selected: &[bool],
        out: &mut [f64],
    ) -> Result<()> {
        check_len(
            "selected states (one per output)",
            out.len(),
            selected.len(),
        )?;
        let d = self.layout.uncertain;
        for ((row, o), _) in states
            .chunks_exact(d.max(1))
            .zip(out.iter_mut())
            .zip(selected)
            .filter(|(_, keep)| **keep)
        {
            *o = self.log_likelihood(known, row, z)?;
        }
        Ok(())
    }

    fn propagate(
        &self,
        transition: &Transition<'_>,
        uncertain: &[f64],
        out: &mut [f64],
    ) -> Result<bool> {
        if self.static_world {
            return Ok(false);
        }
        let x = self.layout.join(transition.known_before, uncertain)?;
        let u = DVector::from_column_slice(transition.action);
        check_len("action", self.dynamics.action_dim(), u.len())?;
        let next = crate::model::checked_step(&self.dynamics, &x, &u)?;
        out.copy_from_slice(self.layout.uncertain_part(next.as_slice()));
        Ok(true)
    }
}
