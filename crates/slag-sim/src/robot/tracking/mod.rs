//! The robot's tracking model of the two-box scene, [`BoxTracking`]: the
//! full-scan robust beam likelihood and the exact pushing model, for
//! slag-core's histogram filter.
//!
//! # The likelihood
//!
//! A scan `z` (one reading per ray) has `ln p(z | tip, w) = Σ_r ln ρ_r + C`
//! over **all** rays (`C` depends on `z` only), with, per ray (see
//! [`beam`](self) for the derivation),
//!
//! ```text
//! ρ = 1 + Σ_k π_k β_k,   β_k = κ (N_k(z) − [z = max]),   κ = (1 − ε)/L_miss(z)
//! L_miss(z) = ε (1 − ε_nr)/max           (a range z < max)
//!           = ε ε_nr + (1 − ε)           (a no return, z = max)
//! N_k(z) = 𝒩(z; μ_k, σ_k²)  (z < max),   Φ((μ_k − max)/σ_k)  (z = max)
//! ```
//!
//! i.e. `L = ε U(z) + (1 − ε)[Σ_k π_k N_k + π_miss [z = max]]`: a mixture of
//! Gaussian hit terms on the surfaces the ray may meet first and an outlier
//! term (uniform over `[0, max)` with probability `1 − ε_nr`, a no return
//! with `ε_nr`), divided by the same mixture with no surface. The surfaces
//! `k` are the target's front face and left side and the occluder's front
//! face and right side (see `scene`).
//!
//! * **Unknown widths and depths** are marginalised over their uniform
//!   prior (`geometry.box_width_m`, `geometry.box_depth_m`): a ray crossing a
//!   face at coordinate `c` from the known corner enters the box there with
//!   probability `P(ℓ ≥ c)`, 1 up to the minimum size, falling linearly to
//!   0 at the maximum; with the remaining probability it goes on to what is
//!   behind (the other box, or nothing: a no return).
//!   The widths, by default (`filter.beam.profile_box_widths`), are
//!   instead taken per ray at their most favourable for its reading: a
//!   return lets a front face reach the maximum width, a no return ends it
//!   at the minimum (the width is one unknown shared by every ray and scan;
//!   averaging it per ray overcounts the prior's slope).
//! * **First hit.** With `q` the probability of entering a box through a
//!   face, the first-hit probabilities are `π_k = q_k (1 − Σ q_j)` over the
//!   other box's faces `j` nearer than `k` (the two boxes' sizes are
//!   independent).
//! * **Bin width** (`filter.beam.bin_width_spread`): a cell's likelihood is
//!   that of a state anywhere in the cell, to first order: `σ_k² = σ_hit² +
//!   Σ_j (∂μ_k/∂w_j)² h_j²/12` (the spread of the expected range across the
//!   cell of widths `h`), and `q` is averaged over the cell (the crossing
//!   coordinate taken as uniform with the variance `Σ_j (∂c/∂w_j)² h_j²/12`:
//!   a linear ramp across a face's known corner). The generic (any state)
//!   path uses the same cell widths, so the two paths are one model.
//! * **The occluder's offset within a cell** (`filter.beam.occluder_offset`,
//!   see `offset`): by default its `dy` and `dθ` are not spread per ray
//!   but marginalised as the one unknown they are, in closed form, and
//!   remembered per cell across the scans since the last push.
//! * **The occluder's width as one unknown** (`filter.beam.shared_occluder_width`,
//!   see `width`): instead of per ray, where the occluder's front face ends
//!   (and its far side stands) is integrated per cell over its prior for
//!   the whole scan, and remembered across scans with the offset.
//!
//! # Speed
//!
//! [`TrackingModel::log_likelihood_batch`] on exactly the grid's cell
//! centres (checked element by element) takes the fast path of `fast`:
//! per-`s` target terms, per-occluder-configuration terms, and per-cell
//! combination only on rays both boxes reach. Any other batch is evaluated
//! state by state; both agree to rounding.
//!
//! # Motion
//!
//! [`TrackingModel::propagate`] is [`PushModel::push`]; it returns `false`
//! for states whose occluder the paddle does not push. The process noise
//! (`filter.process_noise`) is returned by
//! [`TrackingModel::process_noise_std`]; slag-core's histogram filter adds
//! it (to the whole belief) only after a transition in which some state was
//! pushed.

mod beam;
mod faces;
mod far_side;
mod fast;
mod generic;
mod offset;
mod scene;
mod width;

pub use generic::{FaceId, RayMixture, RaySurface};

use std::sync::Arc;

use nalgebra::{DVector, Point2, Vector2};
use slag_core::Result;
use slag_core::belief::{Grid, TrackingModel, Transition};
use slag_core::error::{check_finite, check_len};
use slag_core::model::StateLayout;

use super::push::PushModel;
use super::{BeliefGeometry, FrontLine, UNCERTAIN_DIM};
use crate::SimError;
use crate::config::{OccluderOffset, OffsetMemoryReset, ScenarioConfig};
use crate::geometry::{BoxPose, BoxSize};
use crate::laser::Laser;
use beam::{BeamParams, RayReading};
use fast::GridLayout;
use generic::Rays;
use offset::SharedOffsetMemory;
use scene::BoxFaces;

/// Dimension of the known state `(tip_x, tip_y)`.
pub const KNOWN_DIM: usize = 2;

/// The tracking model of the box scenario: known state the paddle tip
/// (world, m), uncertain state `w = (s, dx, dy, dθ)` relative to the fitted
/// front line, measurement the ranges of one scan (see the module
/// documentation for the likelihood).
///
/// # Example
///
/// ```
/// use std::sync::Arc;
/// use nalgebra::Point2;
/// use slag_core::belief::{BayesFilter, HistogramBelief, HistogramFilter, Transition};
/// use slag_sim::robot::{BoxTracking, FrontLine};
/// use slag_sim::ScenarioConfig;
///
/// let config = ScenarioConfig::default();
/// let line = FrontLine { origin: Point2::new(0.0, 0.35), angle_rad: 0.0 };
/// let model = BoxTracking::new(&config, line)?;
/// let grid = model.grid().clone();
/// let filter = HistogramFilter::new(model, grid.clone())?;
/// let mut belief = HistogramBelief::uniform(grid);
/// let tip = [0.0, 0.0];
/// // The scan the model expects of a hard-case scene, as if measured.
/// let z = filter.expected_observation(&tip, &[0.0, 0.0, 0.0, 0.0])?;
/// let step = Transition { known_before: &tip, action: &[0.0, 0.0], known_after: &tip };
/// filter.update(&mut belief, &step, z.as_slice())?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct BoxTracking {
    geometry: BeliefGeometry,
    faces: BoxFaces,
    beam: BeamParams,
    laser: Laser,
    dirs: Vec<Vector2<f64>>,
    grid: Arc<Grid>,
    centres: Vec<f64>,
    layout: GridLayout,
    push: PushModel,
    nominal: BoxSize,
    process_noise: Option<Vec<f64>>,
    exponent: f64,
    /// Each cell's occluder-offset posterior since the last push, with
    /// `filter.beam.occluder_offset = "across_scans"`.
    offsets: Option<SharedOffsetMemory>,
    /// Which cells' offset memory a push forgets.
    reset: OffsetMemoryReset,
}

impl BoxTracking {
    /// The model of `config` (its `filter`, `laser` and `geometry`
    /// sections, checked) on the fitted front `line`.
    pub fn new(config: &ScenarioConfig, line: FrontLine) -> Result<Self, SimError> {
        config.geometry.validate()?;
        // (`Laser::new` checks the laser's settings.)
        let laser = Laser::new(&config.laser)?;
        config.filter.validate(config)?;
        if !(line.origin.coords.iter().all(|v| v.is_finite()) && line.angle_rad.is_finite()) {
            return Err(SimError::InvalidScene {
                reason: format!("the front line is not finite: {line:?}"),
            });
        }
        let grid = Arc::new(config.filter.grid.to_grid()?);
        let layout = GridLayout::new(&grid)
            .map_err(|e| SimError::invalid_config("filter.grid", e.to_string()))?;
        let dirs: Vec<_> = laser
            .angles()
            .iter()
            .map(|a| Laser::direction(*a))
            .collect();
        let positions = layout.occluder_positions();
        if positions.saturating_mul(dirs.len()) > fast::MAX_KEPT_RECORDS {
            return Err(SimError::invalid_config(
                "filter.grid",
                format!(
                    "its {positions} occluder positions (distinct s + dx values) × {} laser rays \
                     need more than the {} records the filter keeps; with the dx bin a whole \
                     number of s bins the positions are far fewer",
                    dirs.len(),
                    fast::MAX_KEPT_RECORDS
                ),
            ));
        }
        let noise = config.filter.process_noise.to_array();
        Ok(Self {
            geometry: BeliefGeometry::new(line),
            faces: BoxFaces::new(
                &line,
                &config.geometry,
                &grid,
                config.filter.beam.bin_width_spread,
                config.filter.beam.profile_box_widths,
                (config.filter.beam.occluder_offset != OccluderOffset::PerRay)
                    .then_some(config.filter.beam.flush_probability),
                config.filter.beam.corner_spread,
            )
            .with_occluder_faces_at_centre(config.filter.beam.occluder_faces_at_centre)
            .with_far_side(
                config.filter.beam.occluder_far_side,
                4.0 * config.filter.hit_sigma_m(config),
            )
            .with_shared_width(
                config.filter.beam.shared_occluder_width,
                // The uniform of the `s` and `dx` bins' summed variance.
                0.5 * grid
                    .widths()
                    .iter()
                    .take(2)
                    .map(|h| h * h)
                    .sum::<f64>()
                    .sqrt(),
            ),
            beam: BeamParams::new(config),
            laser,
            dirs,
            centres: grid.all_centres(),
            grid,
            layout,
            push: PushModel::new(config),
            nominal: config.filter.nominal_size(config),
            process_noise: noise.iter().any(|v| *v > 0.0).then(|| noise.to_vec()),
            exponent: config.filter.beam.likelihood_exponent,
            offsets: (config.filter.beam.bin_width_spread
                && config.filter.beam.occluder_offset == OccluderOffset::AcrossScans)
                .then(SharedOffsetMemory::default),
            reset: config.filter.beam.offset_memory_reset,
        })
    }

    /// The histogram grid (`filter.grid`); give it to the
    /// `HistogramFilter` so that its batches take the fast path.
    pub fn grid(&self) -> &Arc<Grid> {
        &self.grid
    }

    /// The uncertain coordinates' meaning in the world.
    pub fn geometry(&self) -> &BeliefGeometry {
        &self.geometry
    }

    /// The pushing model of [`TrackingModel::propagate`].
    pub fn push_model(&self) -> &PushModel {
        &self.push
    }

    /// The laser the scans come from.
    pub fn laser(&self) -> &Laser {
        &self.laser
    }

    /// The number of distinct occluder configurations of the grid's cells
    /// (what the fast path evaluates on every ray).
    pub fn occluder_configurations(&self) -> usize {
        self.layout.occluder_configurations()
    }

    /// The noise-free scan with the boxes of state `(known, uncertain)`
    /// given the sizes `target` and `occluder` (closed-form ray casts).
    pub fn expected_scan_with_sizes(
        &self,
        known: &[f64],
        uncertain: &[f64],
        target: &BoxSize,
        occluder: &BoxSize,
    ) -> Result<Vec<f64>> {
        let tip = self.check_known(known)?;
        self.check_uncertain(uncertain)?;
        let g = &self.geometry;
        let rects = [
            BoxPose::target(g.target_corner(uncertain), g.target_angle()).rectangle(target),
            BoxPose::occluder(g.occluder_corner(uncertain), g.occluder_angle(uncertain))
                .rectangle(occluder),
        ];
        Ok(self
            .laser
            .noiseless_against(&self.laser.origin(&tip), &rects)
            .ranges)
    }

    /// What the model expects of each ray at `(known, uncertain)`: the
    /// surfaces the ray may meet first, with their probabilities, ranges
    /// and spreads (for diagnostics and tests).
    pub fn ray_mixtures(&self, known: &[f64], uncertain: &[f64]) -> Result<Vec<RayMixture>> {
        let tip = self.check_known(known)?;
        self.check_uncertain(uncertain)?;
        Ok(generic::mixtures(
            &self.faces,
            self.beam.hit_var,
            &self.laser.origin(&tip),
            &self.dirs,
            uncertain,
        ))
    }

    /// Each ray's term `ln ρ_r` of the log-likelihood of scan `z` at
    /// `(known, uncertain)` (see the module documentation), for diagnostics:
    /// which rays favour one state over another. Their sum is the state's
    /// log-likelihood (up to the constant `C`) before the likelihood
    /// exponent and without the occluder-offset factor `ln F` and the
    /// occluder-width factor, which belong to no ray (with
    /// `filter.beam.occluder_offset = "per_ray"` and
    /// `shared_occluder_width = false` there are none).
    pub fn ray_log_likelihoods(
        &self,
        known: &[f64],
        uncertain: &[f64],
        z: &[f64],
    ) -> Result<Vec<f64>> {
        let tip = self.check_known(known)?;
        self.check_uncertain(uncertain)?;
        let readings = self.readings(z)?;
        let rays = self.rays(&tip, &readings);
        let mut sums = offset::OffsetSums::default();
        Ok(generic::ray_terms(
            &self.faces,
            self.beam.hit_var,
            &rays,
            uncertain,
            &mut sums,
            None,
        )
        .collect())
    }

    /// The grid's fast path on exactly its cell centres (only the
    /// `selected` cells, if given); any other batch state by state.
    fn grid_batch(
        &self,
        known: &[f64],
        states: &[f64],
        z: &[f64],
        selected: Option<&[bool]>,
        out: &mut [f64],
    ) -> Result<()> {
        if !self.is_grid(states) {
            return self.log_likelihood_batch_generic(known, states, z, out);
        }
        let tip = self.check_known(known)?;
        let readings = self.readings(z)?;
        // (The grid's centres are finite.)
        check_len(
            "batch of uncertain states (4 values per output)",
            out.len() * UNCERTAIN_DIM,
            states.len(),
        )?;
        let rays = self.rays(&tip, &readings);
        let mut memory = self.offsets.as_ref().map(SharedOffsetMemory::lock);
        fast::log_likelihoods(
            &self.layout,
            &self.faces,
            self.beam.hit_var,
            &rays,
            out,
            memory.as_deref_mut(),
            selected,
        );
        if self.exponent != 1.0 {
            out.iter_mut().for_each(|o| *o *= self.exponent);
        }
        Ok(())
    }

    /// [`TrackingModel::log_likelihood_batch`] evaluated state by state,
    /// never by the grid's fast path (the reference the fast path is tested
    /// against).
    pub fn log_likelihood_batch_generic(
        &self,
        known: &[f64],
        states: &[f64],
        z: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        let tip = self.check_known(known)?;
        let readings = self.readings(z)?;
        self.check_batch(states, out)?;
        let rays = self.rays(&tip, &readings);
        for (w, o) in states.chunks_exact(UNCERTAIN_DIM).zip(out.iter_mut()) {
            *o = self.exponent * generic::log_likelihood(&self.faces, self.beam.hit_var, &rays, w);
        }
        Ok(())
    }

    /// Forgets the scans recorded in the cells' occluder-offset posteriors
    /// (with `filter.beam.occluder_offset = "across_scans"`; see
    /// [`TrackingModel::log_likelihood_batch`]), as a push does.
    pub fn forget_offsets(&self) {
        if let Some(offsets) = &self.offsets {
            offsets.invalidate();
        }
    }

    /// Whether `states` are exactly the grid's cell centres, in order (bit
    /// for bit).
    fn is_grid(&self, states: &[f64]) -> bool {
        // Compared a block at a time without stopping early inside one
        // (the compiler vectorises it; every call with the grid compares
        // all of it).
        const BLOCK: usize = 64;
        states.len() == self.centres.len()
            && states
                .chunks(BLOCK)
                .zip(self.centres.chunks(BLOCK))
                .all(|(a, b)| {
                    a.iter()
                        .zip(b)
                        .fold(true, |same, (x, y)| same & (x.to_bits() == y.to_bits()))
                })
    }

    fn rays<'a>(&'a self, tip: &Point2<f64>, readings: &'a [RayReading]) -> Rays<'a> {
        Rays {
            laser: self.laser.origin(tip),
            dirs: &self.dirs,
            readings,
        }
    }

    fn check_known(&self, known: &[f64]) -> Result<Point2<f64>> {
        check_len("known state (paddle tip x, y)", KNOWN_DIM, known.len())?;
        check_finite("known state (paddle tip)", known)?;
        Ok(Point2::new(known[0], known[1]))
    }

    fn check_uncertain(&self, uncertain: &[f64]) -> Result<()> {
        check_len(
            "uncertain state (s, dx, dy, dθ)",
            UNCERTAIN_DIM,
            uncertain.len(),
        )?;
        check_finite("uncertain state (s, dx, dy, dθ)", uncertain)
    }

    fn check_batch(&self, states: &[f64], out: &[f64]) -> Result<()> {
        check_len(
            "batch of uncertain states (4 values per output)",
            out.len() * UNCERTAIN_DIM,
            states.len(),
        )?;
        check_finite("batch of uncertain states", states)
    }

    fn readings(&self, z: &[f64]) -> Result<Vec<RayReading>> {
        check_len(
            "measurement z (one range per ray)",
            self.dirs.len(),
            z.len(),
        )?;
        check_finite("measurement z", z)?;
        Ok(z.iter().map(|&v| self.beam.reading(v)).collect())
    }
}

impl TrackingModel for BoxTracking {
    fn layout(&self) -> StateLayout {
        StateLayout::new(KNOWN_DIM, UNCERTAIN_DIM)
    }

    /// The scan with both boxes of the nominal size (`filter.nominal_*`).
    fn expected_observation(&self, known: &[f64], uncertain: &[f64]) -> Result<DVector<f64>> {
        let ranges =
            self.expected_scan_with_sizes(known, uncertain, &self.nominal, &self.nominal)?;
        Ok(DVector::from_vec(ranges))
    }

    fn log_likelihood(&self, known: &[f64], uncertain: &[f64], z: &[f64]) -> Result<f64> {
        let mut out = [0.0];
        self.check_uncertain(uncertain)?;
        self.log_likelihood_batch_generic(known, uncertain, z, &mut out)?;
        Ok(out[0])
    }

    /// On exactly the grid's cell centres, the fast path; with
    /// `filter.beam.occluder_offset = "across_scans"` each cell's factor
    /// for its occluder's offset is then the predictive one given the scans
    /// recorded since the last push, and this scan is recorded: call it
    /// once per scan, as the histogram filter's update does (or call
    /// [`BoxTracking::forget_offsets`] first). Any other batch is evaluated
    /// state by state, with the factor of this scan alone.
    fn log_likelihood_batch(
        &self,
        known: &[f64],
        states: &[f64],
        z: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.grid_batch(known, states, z, None, out)
    }

    /// On exactly the grid's cell centres, the fast path evaluates the
    /// selected cells alone (an occluder orientation and depth none of them
    /// holds is skipped), and forgets the offset memory of the others: a
    /// skipped cell's occluder evidence restarts when it is evaluated
    /// again. (Keeping the memory of the scans it was evaluated on instead
    /// was measured on hard seeds 0–287: 171 successes and 37 failures of
    /// 10 cm or more, against 175 and 34.) Any other batch is evaluated
    /// whole.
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
        self.grid_batch(known, states, z, Some(selected), out)
    }

    fn propagate(
        &self,
        transition: &Transition<'_>,
        uncertain: &[f64],
        out: &mut [f64],
    ) -> Result<bool> {
        let before = self.check_known(transition.known_before)?;
        let after = self.check_known(transition.known_after)?;
        self.check_uncertain(uncertain)?;
        check_len("propagated uncertain state", UNCERTAIN_DIM, out.len())?;
        match self.push.push(&self.geometry, uncertain, &before, &after) {
            Some(pushed) => {
                out.copy_from_slice(&pushed);
                // (With `pushed_cells` the memory is forgotten where the
                // moved mass lands, in `cells_moved`.)
                if let (Some(offsets), OffsetMemoryReset::AllCells) = (&self.offsets, self.reset) {
                    offsets.invalidate();
                }
                Ok(true)
            }
            None => Ok(false),
        }
    }

    /// On exactly the grid's cell centres: `false` when the paddle moves
    /// away from, or stays in front of, every cell's occluder front face
    /// (a bound over the grid's extreme corners per orientation, see
    /// `PushModel::may_push_any`); otherwise, and for any other states,
    /// `true`.
    fn may_move(&self, transition: &Transition<'_>, states: &[f64]) -> Result<bool> {
        let before = self.check_known(transition.known_before)?;
        let after = self.check_known(transition.known_after)?;
        if !self.is_grid(states) {
            return Ok(true);
        }
        let extremes = self.layout.occluder_extremes();
        Ok(self.push.may_push_any(
            &self.geometry,
            extremes.u,
            extremes.dy,
            extremes.dtheta,
            &before,
            &after,
        ))
    }

    /// With `offset_memory_reset = "pushed_cells"`: forgets the remembered
    /// offset evidence of the cells whose new mass is mostly pushed mass
    /// (`moved_in > mass / 2`): their occluder is no longer the one their
    /// scans saw. A cell that keeps most of its own mass keeps its memory,
    /// however many pushed states land in it with little mass (near the
    /// face some cell's occluder is always touched, and its negligible mass
    /// lands among the flush cells).
    fn cells_moved(&self, moved_in: &[f64], mass: &[f64]) -> Result<()> {
        if let (Some(offsets), OffsetMemoryReset::PushedCells) = (&self.offsets, self.reset) {
            check_len("moved-in mass", mass.len(), moved_in.len())?;
            offsets.forget_slots(
                moved_in
                    .iter()
                    .zip(mass)
                    .enumerate()
                    .filter(|(_, (m_in, m))| **m_in > 0.5 * **m)
                    .filter_map(|(c, _)| self.layout.slot(c)),
            );
        }
        Ok(())
    }

    /// `filter.process_noise` (`None` if all zero).
    fn process_noise_std(&self) -> Option<Vec<f64>> {
        self.process_noise.clone()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// A model of `config` on a fixed line, a tip, and two scans of one
    /// scene from it (expected ranges with different deterministic noise).
    fn two_scans(config: &ScenarioConfig) -> (BoxTracking, [f64; 2], Vec<f64>, Vec<f64>) {
        let line = FrontLine {
            origin: Point2::new(0.0, 0.35),
            angle_rad: 0.02,
        };
        let model = BoxTracking::new(config, line).unwrap();
        let tip = [0.01, 0.0];
        let truth = [0.013, -0.02, 0.005, 0.03];
        let base = model.expected_observation(&tip, &truth).unwrap();
        let noisy = |phase: f64| -> Vec<f64> {
            base.iter()
                .enumerate()
                .map(|(i, v)| {
                    if *v < 1.0 {
                        v + 0.008 * (i as f64 * 1.7 + phase).sin()
                    } else {
                        *v
                    }
                })
                .collect()
        };
        let (z1, z2) = (noisy(0.0), noisy(2.0));
        (model, tip, z1, z2)
    }

    /// Two scans from one pose through the grid's batch, which remembers
    /// each cell's offset evidence, equal one scan of both scans' rays by
    /// the state-by-state path: the predictive factors multiply into the
    /// marginal of both scans. After `forget_offsets` (as after a push) a
    /// scan is again one scan's.
    #[test]
    fn remembered_offsets_equal_one_scan_of_both_scans_rays() {
        let config = ScenarioConfig::default();
        assert_eq!(
            config.filter.beam.occluder_offset,
            OccluderOffset::AcrossScans
        );
        let (model, tip, z1, z2) = two_scans(&config);
        let n = model.grid().cell_count();
        let states = model.centres.clone();
        let (mut first, mut second, mut again) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        model
            .log_likelihood_batch(&tip, &states, &z1, &mut first)
            .unwrap();
        model
            .log_likelihood_batch(&tip, &states, &z2, &mut second)
            .unwrap();
        model.forget_offsets();
        model
            .log_likelihood_batch(&tip, &states, &z1, &mut again)
            .unwrap();
        assert_eq!(first, again);

        let readings: Vec<RayReading> = model
            .readings(&z1)
            .unwrap()
            .into_iter()
            .chain(model.readings(&z2).unwrap())
            .collect();
        let dirs: Vec<Vector2<f64>> = model.dirs.iter().chain(&model.dirs).copied().collect();
        let laser = model.laser.origin(&Point2::new(tip[0], tip[1]));
        let rays = Rays {
            laser,
            dirs: &dirs,
            readings: &readings,
        };
        let both = |c: usize| {
            generic::log_likelihood(
                &model.faces,
                model.beam.hit_var,
                &rays,
                &states[4 * c..4 * c + 4],
            )
        };
        let offset = first[0] + second[0] - both(0);
        let mut checked = 0;
        for c in (0..n).step_by(13) {
            let want = both(c);
            let got = first[c] + second[c];
            assert!(
                (got - want - offset).abs() < 1e-8 * (1.0 + (want - both(0)).abs()),
                "cell {c}: two scans {got}, one of both {want}"
            );
            checked += 1;
        }
        assert!(checked > 1000);
        // The memory matters: a scan's factor given the first differs from
        // its factor alone somewhere.
        let mut alone = vec![0.0; n];
        model.forget_offsets();
        model
            .log_likelihood_batch(&tip, &states, &z2, &mut alone)
            .unwrap();
        let largest = alone
            .iter()
            .zip(&second)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(largest > 0.1, "memory changed nothing: {largest}");
    }

    /// With the occluder's width one unknown, the grid's batch remembers
    /// per cell the interval of the front face's end its scans allow: over
    /// two scans its width factors (the batch's values less those of the
    /// per-ray model, whose offset memory is the same) equal, cell by
    /// cell, the factors of that cell's own steps evaluated scan after
    /// scan from the state-by-state path (`WidthSteps::evaluate` on the
    /// first scan's interval). The width matters, and the memory does: the
    /// second scan's factor given the first differs from its factor alone.
    #[test]
    fn remembered_widths_are_each_cells_own_scan_after_scan() {
        let mut config = ScenarioConfig::default();
        config.filter.beam.shared_occluder_width = true;
        let (model, tip, z1, z2) = two_scans(&config);
        let per_ray = BoxTracking::new(&ScenarioConfig::default(), *model.geometry.line()).unwrap();
        let n = model.grid().cell_count();
        let states = model.centres.clone();
        let batch = |m: &BoxTracking, z: &[f64]| {
            let mut out = vec![0.0; n];
            m.log_likelihood_batch(&tip, &states, z, &mut out).unwrap();
            out
        };
        let factors = |z: &[f64]| -> Vec<f64> {
            let (a, b) = (batch(&model, z), batch(&per_ray, z));
            a.iter().zip(&b).map(|(x, y)| x - y).collect()
        };
        let (first, second) = (factors(&z1), factors(&z2));
        let width = model.faces.shared_width().unwrap();
        let laser = model.laser.origin(&Point2::new(tip[0], tip[1]));
        let (r1, r2) = (model.readings(&z1).unwrap(), model.readings(&z2).unwrap());
        let steps_of = |readings: &[RayReading], w: &[f64]| {
            let rays = Rays {
                laser,
                dirs: &model.dirs,
                readings,
            };
            let mut sums = offset::OffsetSums::default();
            let mut steps = width::WidthSteps::default();
            let _: f64 = generic::ray_terms(
                &model.faces,
                model.beam.hit_var,
                &rays,
                w,
                &mut sums,
                Some(&mut steps),
            )
            .sum();
            steps
        };
        let (mut moved, mut checked) = (0, 0);
        for c in (0..n).step_by(7) {
            let w = &states[4 * c..4 * c + 4];
            let (mut s1, mut s2) = (steps_of(&r1, w), steps_of(&r2, w));
            let one = s1
                .any()
                .then(|| s1.evaluate(width, width.support(), |_| false));
            let interval = one.map_or(width.support(), |u| u.interval);
            let two = s2.any().then(|| s2.evaluate(width, interval, |_| false));
            let (want1, want2) = (
                one.map_or(0.0, |u| u.ln_factor),
                two.map_or(0.0, |u| u.ln_factor),
            );
            assert!(
                (first[c] - want1).abs() < 1e-9,
                "cell {c}, scan 1: {} vs {want1}",
                first[c]
            );
            assert!(
                (second[c] - want2).abs() < 1e-9,
                "cell {c}, scan 2: {} vs {want2}",
                second[c]
            );
            let alone = if s2.any() {
                s2.evaluate(width, width.support(), |_| false).ln_factor
            } else {
                0.0
            };
            moved += usize::from(want1.abs() > 0.5 && (want2 - alone).abs() > 0.1);
            checked += 1;
        }
        assert!(
            checked > 5000 && moved > 100,
            "{checked} checked, {moved} moved"
        );
    }

    /// With `offset_memory_reset = "pushed_cells"` a process update forgets
    /// the remembered scans of the cells whose new mass is mostly pushed
    /// mass, and only those: every other cell's next factor is the one
    /// given the earlier scan (as without the push), every forgotten cell's
    /// the one of that scan alone.
    #[test]
    fn a_push_forgets_only_the_cells_whose_mass_is_mostly_new() {
        let mut config = ScenarioConfig::default();
        config.filter.beam.offset_memory_reset = OffsetMemoryReset::PushedCells;
        let (model, tip, z1, z2) = two_scans(&config);
        let n = model.grid().cell_count();
        let states = model.centres.clone();
        let batch = |z: &[f64]| {
            let mut out = vec![0.0; n];
            model
                .log_likelihood_batch(&tip, &states, z, &mut out)
                .unwrap();
            out
        };
        // Given the first scan, and alone.
        batch(&z1);
        let given = batch(&z2);
        model.forget_offsets();
        let alone = batch(&z2);
        // The first scan again, then a process update that brings most of
        // the mass of every seventh cell from pushed cells, a fifth of it
        // to the next ones, and none elsewhere.
        model.forget_offsets();
        batch(&z1);
        let mass: Vec<f64> = (0..n).map(|c| 1.0 + (c % 5) as f64).collect();
        let share = |c: usize| match c % 7 {
            0 => 0.9,
            1 => 0.2,
            _ => 0.0,
        };
        let moved_in: Vec<f64> = (0..n).map(|c| share(c) * mass[c]).collect();
        model.cells_moved(&moved_in, &mass).unwrap();
        let after_push = batch(&z2);
        let differ = (0..n).filter(|&c| (given[c] - alone[c]).abs() > 1e-6);
        let (mut kept, mut reset) = (0, 0);
        for c in differ {
            let forgotten = c % 7 == 0;
            let want = if forgotten { alone[c] } else { given[c] };
            assert!(
                (after_push[c] - want).abs() < 1e-9 * (1.0 + want.abs()),
                "cell {c} (forgotten {forgotten}): {} vs {want}",
                after_push[c]
            );
            kept += usize::from(!forgotten);
            reset += usize::from(forgotten);
        }
        assert!(kept > 1000, "only {kept} remembering cells checked");
        assert!(
            reset > 100,
            "only {reset} forgotten cells whose memory mattered"
        );
        // Mismatched lengths are an error, not a panic.
        assert!(model.cells_moved(&moved_in[1..], &mass).is_err());
    }
}
