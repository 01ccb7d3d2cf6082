//! The histogram Bayes filter: a process update by splatting and blurring,
//! then a measurement update in log space over every cell centre.

use std::sync::{Arc, Mutex, TryLockError};

use nalgebra::DVector;

use super::HistogramBelief;
use super::process::{
    BlurKernel, PROCESS_RELATIVE_FLOOR, SplatScratch, blur_axis, blur_kernels, splat,
};
use crate::belief::grid::Grid;
use crate::belief::weights::{add_and_normalise, normalise_log};
use crate::belief::{BayesFilter, TrackingModel, Transition};
use crate::error::{Error, Result, check_finite, check_len};
use crate::model::StateLayout;

/// The Bayes filter of a [`HistogramBelief`] on a fixed [`Grid`], driven by
/// a [`TrackingModel`].
///
/// * **Process update** (when [`TrackingModel::propagate`] reports that the
///   world moved for at least one cell centre): each cell's mass moves to
///   its propagated centre (cells for which `propagate` returns `false`
///   stay put) and is re-binned by multilinear splatting; mass leaving the
///   grid is clamped into the boundary cells. Then, if
///   [`TrackingModel::process_noise_std`] is `Some`, a separable Gaussian
///   blur adds that variance per dimension (exactly, away from the
///   boundary: the truncated kernel's width is tuned so its variance is
///   `σ²`; dimensions under 0.1 bin are skipped). The update runs on linear probabilities. Cells
///   below [`PROCESS_RELATIVE_FLOOR`](crate::belief::PROCESS_RELATIVE_FLOOR)
///   (1e-200) of the most probable cell's mass are not moved, and
///   `propagate` is asked of them only whether they move, and only when no
///   other cell does (their mass is negligible, and arithmetic on
///   subnormal numbers is ~100× slower);
///   every cell that had mass before is held at least at that level, so
///   no cell is lost to underflow and a wrongly discounted cell can
///   recover when later measurements favour it.
/// * **Measurement update**: `ln p_i += ln p(z | known, centre_i)` over all
///   cells with one [`TrackingModel::log_likelihood_batch`] call on the
///   cached centres, then log-sum-exp normalisation. A NaN or `+∞`
///   log-likelihood is an [`Error::NonFinite`]; `−∞` (impossible) is
///   allowed, but not for every cell ([`Error::DegenerateBelief`]). On
///   error in this step the belief is left as it was before it.
///   With [`HistogramFilter::skip_negligible`], only the cells within a
///   factor of the most probable cell's probability are evaluated (through
///   [`TrackingModel::log_likelihood_batch_selected`]); the others take
///   the least log-likelihood evaluated, so they stay negligible.
///
/// Both steps reuse scratch buffers held by the filter, so
/// updates after the first allocate nothing proportional to the grid.
///
/// # Example
///
/// ```
/// use std::sync::Arc;
/// use nalgebra::{DVector, dvector};
/// use slag_core::belief::{BayesFilter, Belief, Grid, HistogramBelief, HistogramFilter, TrackingModel, Transition};
/// use slag_core::model::StateLayout;
///
/// /// Range from a sensor at `known[0]` to a wall at `w[0]`, noise σ = 1 cm.
/// struct Wall;
/// impl TrackingModel for Wall {
///     fn layout(&self) -> StateLayout { StateLayout::new(1, 1) }
///     fn expected_observation(&self, known: &[f64], w: &[f64]) -> slag_core::Result<DVector<f64>> {
///         Ok(dvector![w[0] - known[0]])
///     }
///     fn log_likelihood(&self, known: &[f64], w: &[f64], z: &[f64]) -> slag_core::Result<f64> {
///         let r = (z[0] - (w[0] - known[0])) / 0.01;
///         Ok(-0.5 * r * r)
///     }
/// }
///
/// let grid = Arc::new(Grid::new(vec![0.0], vec![1.0], vec![100]).unwrap());
/// let filter = HistogramFilter::new(Wall, grid.clone()).unwrap();
/// let mut belief = HistogramBelief::uniform(grid);
/// let q = [0.2];
/// let step = Transition { known_before: &q, action: &[0.0], known_after: &q };
/// filter.update(&mut belief, &step, &[0.405]).unwrap(); // the wall is 0.405 ahead
/// assert!((belief.mode()[0] - 0.605).abs() < 1e-9);
/// assert!(belief.ball_probability(&[0.605], 0.03).unwrap() > 0.95);
/// ```
#[derive(Debug)]
pub struct HistogramFilter<M> {
    model: M,
    grid: Arc<Grid>,
    /// Every cell centre, row-major, in flat-index order.
    centres: Vec<f64>,
    /// Cells below this fraction of the most probable cell's probability
    /// are not evaluated by a measurement update (0: every cell is).
    negligible: f64,
    scratch: Mutex<Scratch>,
}

/// Buffers reused across process updates.
#[derive(Debug, Default)]
struct Scratch {
    moved: Vec<f64>,
    mass: Vec<f64>,
    spare: Vec<f64>,
    /// The mass of the cells whose state moved (zero elsewhere).
    carried: Vec<f64>,
    splat: SplatScratch,
    /// Log-likelihood of every cell.
    ll: Vec<f64>,
    /// Which cells a measurement update evaluates.
    selected: Vec<bool>,
    /// The process noise the kernels were built for.
    noise: Option<(Vec<f64>, Vec<BlurKernel>)>,
}

impl<M: Clone> Clone for HistogramFilter<M> {
    fn clone(&self) -> Self {
        Self {
            model: self.model.clone(),
            grid: self.grid.clone(),
            centres: self.centres.clone(),
            negligible: self.negligible,
            scratch: Mutex::default(),
        }
    }
}

impl<M: TrackingModel> HistogramFilter<M> {
    /// A filter for beliefs on `grid`. Errors if the model's layout has no
    /// uncertain component, or unless the grid's dimension is the model's
    /// uncertain dimension.
    pub fn new(model: M, grid: Arc<Grid>) -> Result<Self> {
        crate::belief::tracking::check_uncertain(model.layout().uncertain)?;
        check_len(
            "grid dimension (the tracking model's uncertain dimension)",
            model.layout().uncertain,
            grid.dim(),
        )?;
        let centres = grid.all_centres();
        Ok(Self {
            model,
            grid,
            centres,
            negligible: 0.0,
            scratch: Mutex::default(),
        })
    }

    /// Skips negligible cells in measurement updates: a cell whose
    /// probability is below `relative` times the most probable cell's is
    /// not evaluated, and takes the least log-likelihood among the cells
    /// that are (so it stays at least as far below them as it was). `0`
    /// (the default) evaluates every cell; `relative` must be in `[0, 1)`.
    ///
    /// A process update lifts every cell to
    /// [`PROCESS_RELATIVE_FLOOR`](crate::belief::PROCESS_RELATIVE_FLOOR)
    /// (1e-200) of the most probable one. With `relative` below that, each
    /// cell is evaluated on the first measurement after every process
    /// update, and only cells the measurements since have refuted further
    /// are skipped: a wrongly discounted cell can still recover after the
    /// next motion. It is an approximation all the same: a skipped cell
    /// that the exact update would let climb back is held down until then.
    /// The time saved is the share of cells skipped, if the model's
    /// [`TrackingModel::log_likelihood_batch_selected`] skips them.
    pub fn skip_negligible(mut self, relative: f64) -> Result<Self> {
        if !(0.0..1.0).contains(&relative) {
            return Err(Error::invalid(
                "histogram filter negligible (a probability relative to the most probable cell's)",
                format!("need a value in [0, 1), got {relative}"),
            ));
        }
        self.negligible = relative;
        Ok(self)
    }

    /// The fraction of the most probable cell's probability below which a
    /// measurement update skips a cell (0: none is skipped).
    pub fn negligible(&self) -> f64 {
        self.negligible
    }

    /// The tracking model.
    pub fn model(&self) -> &M {
        &self.model
    }

    /// The grid this filter's beliefs live on.
    pub fn grid(&self) -> &Arc<Grid> {
        &self.grid
    }

    /// Every cell centre, row-major (`cell_count × dim`), in flat-index order.
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }

    /// The process update alone. Returns whether the world moved (if not,
    /// the belief is unchanged). On error the belief is unchanged.
    pub fn predict(
        &self,
        belief: &mut HistogramBelief,
        transition: &Transition<'_>,
    ) -> Result<bool> {
        self.check_belief(belief)?;
        self.check_transition(transition)?;
        self.with_scratch(|s| self.predict_with(belief, transition, s))
    }

    fn predict_with(
        &self,
        belief: &mut HistogramBelief,
        transition: &Transition<'_>,
        s: &mut Scratch,
    ) -> Result<bool> {
        if !self.model.may_move(transition, &self.centres)? {
            return Ok(false);
        }
        let n = self.grid.cell_count();
        let d = self.grid.dim();
        // Only the entries of cells above the cutoff are written and read
        // (the splats skip the others), so the buffer is not refilled.
        s.moved.resize(n * d, 0.0);
        let mut any_moved = false;
        let mut finite = true;
        s.carried.clear();
        s.carried.resize(n, 0.0);
        // Cells at or below the cutoff are not splatted, so where they
        // would move is not needed: only whether any cell moves at all
        // (then the update runs, and lifts every cell to the floor), which
        // is asked of them only if no cell with mass moved.
        let p_max = belief.p.iter().fold(0.0_f64, |m, &v| m.max(v));
        let cutoff = p_max * PROCESS_RELATIVE_FLOOR;
        for ((centre, out), (carried, &p)) in self
            .centres
            .chunks_exact(d)
            .zip(s.moved.chunks_exact_mut(d))
            .zip(s.carried.iter_mut().zip(&belief.p))
        {
            if p > cutoff {
                // A cell that does not move stays at its centre.
                out.copy_from_slice(centre);
                if self.model.propagate(transition, centre, out)? {
                    any_moved = true;
                    *carried = p;
                }
                finite &= out.iter().all(|v| v.is_finite());
            }
        }
        if !any_moved {
            let mut probe = vec![0.0; d];
            for (centre, &p) in self.centres.chunks_exact(d).zip(&belief.p) {
                if p <= cutoff && self.model.propagate(transition, centre, &mut probe)? {
                    any_moved = true;
                    break;
                }
            }
        }
        if !any_moved {
            return Ok(false);
        }
        if !finite {
            return Err(Error::non_finite(
                "uncertain state returned by the tracking model's propagate",
            ));
        }
        s.mass.resize(n, 0.0);
        s.spare.resize(n, 0.0);
        splat(
            &self.grid,
            &s.moved,
            &belief.p,
            cutoff,
            &mut s.mass,
            &mut s.splat,
        );
        // The same splat of the moved cells' mass alone (the cutoff as
        // above, so that `moved_in ≤ mass` cell by cell).
        splat(
            &self.grid,
            &s.moved,
            &s.carried,
            cutoff,
            &mut s.spare,
            &mut s.splat,
        );
        self.model.cells_moved(&s.spare, &s.mass)?;
        if let Some(std) = self.model.process_noise_std() {
            if s.noise.as_ref().is_none_or(|(cached, _)| *cached != std) {
                let kernels = blur_kernels(&self.grid, &std)?;
                s.noise = Some((std, kernels));
            }
            if let Some((_, kernels)) = &s.noise {
                for kernel in kernels {
                    blur_axis(&self.grid, kernel, &s.mass, &mut s.spare);
                    std::mem::swap(&mut s.mass, &mut s.spare);
                }
            }
        }
        let max = s.mass.iter().fold(0.0_f64, |m, &v| m.max(v));
        if !(max > 0.0 && max.is_finite()) {
            return Err(Error::DegenerateBelief {
                reason: "histogram process update left no finite mass".into(),
            });
        }
        let floor = (max * PROCESS_RELATIVE_FLOOR).ln();
        for (l, &m) in belief.log_p.iter_mut().zip(&s.mass) {
            let had_mass = *l > f64::NEG_INFINITY;
            *l = m.ln();
            if had_mass && *l < floor {
                *l = floor;
            }
        }
        normalise_log(
            &mut belief.log_p,
            &mut belief.p,
            "histogram after the process update",
        )?;
        Ok(true)
    }

    /// The measurement update alone, for measurement `z` taken with the
    /// robot at `known`. On error the belief is unchanged.
    pub fn correct(&self, belief: &mut HistogramBelief, known: &[f64], z: &[f64]) -> Result<()> {
        self.check_belief(belief)?;
        self.check_measurement(known, z)?;
        self.with_scratch(|s| self.correct_with(belief, known, z, s))
    }

    fn correct_with(
        &self,
        belief: &mut HistogramBelief,
        known: &[f64],
        z: &[f64],
        s: &mut Scratch,
    ) -> Result<()> {
        s.ll.resize(self.grid.cell_count(), 0.0);
        if !self.evaluate_selected(belief, known, z, s)? {
            self.model
                .log_likelihood_batch(known, &self.centres, z, &mut s.ll)?;
        }
        add_and_normalise(
            &mut belief.log_p,
            &s.ll,
            &mut belief.p,
            "histogram measurement update",
        )
    }

    /// With negligible cells to skip, writes `s.ll` evaluating only the
    /// others (the skipped take the least finite log-likelihood evaluated;
    /// if there is none, the skipped are evaluated too) and returns `true`;
    /// returns `false` when nothing is to be skipped.
    fn evaluate_selected(
        &self,
        belief: &HistogramBelief,
        known: &[f64],
        z: &[f64],
        s: &mut Scratch,
    ) -> Result<bool> {
        if self.negligible <= 0.0 {
            return Ok(false);
        }
        let max = belief
            .log_p
            .iter()
            .fold(f64::NEG_INFINITY, |m, &l| m.max(l));
        let cut = max + self.negligible.ln();
        s.selected.clear();
        s.selected.extend(belief.log_p.iter().map(|&l| l >= cut));
        if s.selected.iter().all(|&keep| keep) {
            return Ok(false);
        }
        self.model.log_likelihood_batch_selected(
            known,
            &self.centres,
            z,
            &s.selected,
            &mut s.ll,
        )?;
        let least =
            s.ll.iter()
                .zip(&s.selected)
                .filter(|(l, keep)| **keep && l.is_finite())
                .fold(f64::INFINITY, |m, (&l, _)| m.min(l));
        if least == f64::INFINITY {
            // Every evaluated cell is impossible (or its log-likelihood is
            // an error, which normalising reports): evaluate the rest too,
            // each cell once, as the exact update would.
            let evaluated = std::mem::take(&mut s.ll);
            s.selected.iter_mut().for_each(|keep| *keep = !*keep);
            s.ll = evaluated.clone();
            self.model.log_likelihood_batch_selected(
                known,
                &self.centres,
                z,
                &s.selected,
                &mut s.ll,
            )?;
            for ((l, &rest), e) in s.ll.iter_mut().zip(&s.selected).zip(evaluated) {
                if !rest {
                    *l = e;
                }
            }
            return Ok(true);
        }
        for (l, &keep) in s.ll.iter_mut().zip(&s.selected) {
            if !keep {
                *l = least;
            }
        }
        Ok(true)
    }

    /// Runs `f` with the filter's scratch buffers (or fresh ones if another
    /// thread holds them).
    fn with_scratch<R>(&self, f: impl FnOnce(&mut Scratch) -> R) -> R {
        match self.scratch.try_lock() {
            Ok(mut guard) => f(&mut guard),
            Err(TryLockError::Poisoned(poisoned)) => f(&mut poisoned.into_inner()),
            Err(TryLockError::WouldBlock) => f(&mut Scratch::default()),
        }
    }

    fn check_belief(&self, belief: &HistogramBelief) -> Result<()> {
        if belief.same_grid(&self.grid) {
            Ok(())
        } else {
            Err(Error::invalid(
                "belief",
                "the histogram belief lives on a different grid than the filter",
            ))
        }
    }

    fn check_transition(&self, transition: &Transition<'_>) -> Result<()> {
        let known = self.model.layout().known;
        check_len(
            "transition known_before",
            known,
            transition.known_before.len(),
        )?;
        check_len(
            "transition known_after",
            known,
            transition.known_after.len(),
        )
    }

    /// Checks the known state's length, and `z`'s length (against the
    /// model's expected observation at the first cell) and finiteness.
    fn check_measurement(&self, known: &[f64], z: &[f64]) -> Result<()> {
        check_len("known state", self.model.layout().known, known.len())?;
        let d = self.grid.dim();
        let first = self.centres.get(..d).unwrap_or_default();
        let expected = self.model.expected_observation(known, first)?;
        check_len("measurement z", expected.len(), z.len())?;
        check_finite("measurement z", z)
    }
}

impl<M: TrackingModel> BayesFilter for HistogramFilter<M> {
    type Belief = HistogramBelief;

    /// [`HistogramFilter::predict`] then [`HistogramFilter::correct`] at
    /// `transition.known_after`. The measurement is checked first; if the
    /// measurement step fails after the world moved, the process step has
    /// already been applied.
    fn update(
        &self,
        belief: &mut HistogramBelief,
        transition: &Transition<'_>,
        z: &[f64],
    ) -> Result<()> {
        self.check_belief(belief)?;
        self.check_transition(transition)?;
        self.check_measurement(transition.known_after, z)?;
        self.with_scratch(|s| {
            self.predict_with(belief, transition, s)?;
            self.correct_with(belief, transition.known_after, z, s)
        })
    }

    fn layout(&self) -> Option<StateLayout> {
        Some(self.model.layout())
    }

    fn expected_observation(&self, known: &[f64], uncertain: &[f64]) -> Result<DVector<f64>> {
        let layout = self.model.layout();
        check_len("known state", layout.known, known.len())?;
        check_len("uncertain state", layout.uncertain, uncertain.len())?;
        self.model.expected_observation(known, uncertain)
    }
}
