//! The robot's tracking settings (`[filter]` in TOML): the histogram grid
//! over the uncertain state `(s, dx, dy, dθ)`, the robust beam likelihood,
//! the sizes the push model assumes, the process noise of a push and the
//! RANSAC fit of the target's front face.

use nalgebra::{Rotation2, Vector2};
use serde::{Deserialize, Serialize};
use slag_core::belief::Grid;

use super::interval::{
    check_count, check_count_at_most, check_non_negative, check_positive, check_within,
};
use super::{Interval, ScenarioConfig, TargetPlacement};
use crate::SimError;
use crate::geometry::BoxSize;

/// One axis of the histogram grid: `bins` equal cells over `[min, max]`.
/// In TOML: `s_m = { min = -0.12, max = 0.12, bins = 20 }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridAxis {
    /// Lower bound (unit of the axis).
    pub min: f64,
    /// Upper bound (unit of the axis), `> min`.
    pub max: f64,
    /// Number of cells, `>= 1`.
    pub bins: usize,
}

impl GridAxis {
    /// `bins` cells over `[min, max]`.
    pub const fn new(min: f64, max: f64, bins: usize) -> Self {
        Self { min, max, bins }
    }

    /// The width of one cell.
    pub fn bin_width(&self) -> f64 {
        (self.max - self.min) / self.bins as f64
    }

    fn check(&self, field: &str, needed: &Interval, why: &str) -> Result<(), SimError> {
        let extent = (-MAX_GRID_EXTENT, MAX_GRID_EXTENT);
        let within = "a table top's, in m or rad";
        check_within(&format!("{field}.min"), self.min, extent, within)?;
        check_within(&format!("{field}.max"), self.max, extent, within)?;
        check_count(&format!("{field}.bins"), self.bins)?;
        if self.min >= self.max {
            return Err(SimError::invalid_config(
                field,
                format!("need min < max, got [{}, {}]", self.min, self.max),
            ));
        }
        if needed.min < self.min || needed.max > self.max {
            return Err(SimError::invalid_config(
                field,
                format!(
                    "[{}, {}] does not cover [{:.4}, {:.4}], the values {why} can take",
                    self.min, self.max, needed.min, needed.max
                ),
            ));
        }
        Ok(())
    }
}

/// The grid of the 4-D histogram over `(s, dx, dy, dθ)` (see
/// [`crate::robot`]). Defaults (choice): the paper's bin widths for `dx`,
/// `dy` and `dθ`, half its width for `s` (40 × 0.6 cm), and 11 `dθ` bins
/// so that 0 is a bin centre: 44 000 cells. Measured with the other
/// defaults on seeds 0–71 against the paper's 20 × 10 × 10 × 10 grid with
/// the corners spread per ray, `all_cells` and no guard (the defaults
/// before 2026-12-17): easy 71/72 (median 96 updates) against 70/72 (116),
/// hard 52/72 against 37/72. [`FilterGridConfig::paper`] is the paper's
/// 20 000-cell grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterGridConfig {
    /// `s`, the target's front-left corner along the fitted front line,
    /// from the projection of the nominal corner (m). Default 40 bins ×
    /// 0.6 cm over `[-0.12, 0.12]` (choice; the paper: 20 × 1.2 cm). With
    /// the corners at the cell centres (`beam.corner_spread = false`) a
    /// 1.2 cm bin leaves a visible corner up to 6 mm from its bin's
    /// centre, which a paddle parked on the corner resolves: measured,
    /// easy seed 1 then lost its corner after 45 scans there.
    pub s_m: GridAxis,
    /// `dx`, the occluder's front-right corner along the target's front
    /// face, from the target's corner (m). Default 10 bins × 2.4 cm
    /// (paper) over `[-0.228, 0.012]` (choice: the hard case's `dx = 0` is
    /// a bin centre).
    pub dx_m: GridAxis,
    /// `dy`, the occluder's front-right corner away from the target's front
    /// face (m). Default 10 bins × 2.4 cm (paper) over `[-0.132, 0.108]`
    /// (choice: the hard case's `dy = 0` is a bin centre; measured on the
    /// paper's experiment against `[-0.12, 0.12]`, where it is a bin edge:
    /// hard 7/12 → 10/12, easy 12/12 both).
    pub dy_m: GridAxis,
    /// `dθ`, the occluder's orientation relative to the target (rad).
    /// Default 11 bins × 0.036 rad (paper's width) over `[-0.198, 0.198]`
    /// (choice: the hard case's `dθ = 0` is a bin centre; the paper: 10
    /// bins).
    pub dtheta_rad: GridAxis,
}

impl Default for FilterGridConfig {
    fn default() -> Self {
        Self {
            s_m: GridAxis::new(-0.12, 0.12, 40),
            dx_m: GridAxis::new(-0.228, 0.012, 10),
            dy_m: GridAxis::new(-0.132, 0.108, 10),
            dtheta_rad: GridAxis::new(-0.198, 0.198, 11),
        }
    }
}

impl FilterGridConfig {
    /// The paper's grid: 20 × 10 × 10 × 10 = 20 000 cells of 1.2 cm ×
    /// 2.4 cm × 2.4 cm × 0.036 rad, over the default ranges (`dθ` over
    /// `[-0.18, 0.18]`, where 0 is a bin edge).
    pub fn paper() -> Self {
        Self {
            s_m: GridAxis::new(-0.12, 0.12, 20),
            dtheta_rad: GridAxis::new(-0.18, 0.18, 10),
            ..Self::default()
        }
    }

    /// The axes in state order `(s, dx, dy, dθ)`.
    pub fn axes(&self) -> [GridAxis; 4] {
        [self.s_m, self.dx_m, self.dy_m, self.dtheta_rad]
    }

    /// The slag-core grid (dimension order `(s, dx, dy, dθ)`).
    pub fn to_grid(&self) -> Result<Grid, SimError> {
        let axes = self.axes();
        Grid::new(
            axes.iter().map(|a| a.min).collect(),
            axes.iter().map(|a| a.max).collect(),
            axes.iter().map(|a| a.bins).collect(),
        )
        .map_err(|e| SimError::invalid_config("filter.grid", e.to_string()))
    }
}

/// The robust beam likelihood of one ray (see [`crate::robot::BoxTracking`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BeamConfig {
    /// Standard deviation of the Gaussian hit term (m). Default: unset,
    /// meaning `laser.noise_sigma_m` (choice).
    pub hit_sigma_m: Option<f64>,
    /// Weight of the outlier term, in `(0, 1)`: the probability that a
    /// reading is unrelated to the modelled boxes. Default `0.05` (choice:
    /// an unexplained ray then costs ~7 nats instead of zeroing the belief).
    pub outlier_weight: f64,
    /// Probability that an outlier reads "no return" (exactly the maximum
    /// range) rather than a range uniform over `[0, max_range)`, in
    /// `(0, 1)`. Default `0.1` (choice).
    pub outlier_no_return_probability: f64,
    /// Maximum range (m): readings at or beyond it are "no return".
    /// Default: unset, meaning `laser.max_range_m` (choice).
    pub max_range_m: Option<f64>,
    /// Whether the likelihood of a cell accounts for the cell's width: the
    /// hit variance is inflated by the spread of the expected range across
    /// the cell and the hit probability of a face edge is averaged over it.
    /// Default `true` ("bins are coarser than the noise", docs/spec/SCENARIO.md).
    /// Measured on the paper's experiment (seeds 0–11) with the per-ray
    /// account of the occluder's offset (`occluder_offset = "per_ray"`) and
    /// one initial scan: `false` left easy at 12/12 and raised hard from
    /// 2/12 to 7/12; the shared-offset account (`occluder_offset`) is the
    /// fix that keeps the cell accounting.
    pub bin_width_spread: bool,
    /// Exponent `γ ∈ (0, 1]` on the scan's likelihood (tempering). The
    /// cell-spread inflation treats a cell's offset from the truth as
    /// independent per ray, but it is common to every ray of a face and
    /// to every scan, so a cell's evidence is overcounted as rays and scans
    /// accumulate; `γ < 1` tempers it (the paper overstated its noise for
    /// the same reason). Default `1.0` (no tempering; see the report).
    pub likelihood_exponent: f64,
    /// Whether each ray takes the boxes' unknown widths at their most
    /// favourable for its own reading (a profile likelihood: a return lets
    /// a front face reach as far as `geometry.box_width_m.max`, a no return
    /// ends it at `min`) instead of averaging them over their uniform prior.
    /// Averaged, every ray and every scan multiplies in its own
    /// `P(width ≥ c)` although each width is one unknown shared by all of
    /// them, which favours the narrowest boxes the scans allow. Depths stay
    /// averaged (past a side face's end a ray often returns from the other
    /// box). Default `true` (measured on the paper's experiment, seeds
    /// 0–11: successes easy 11 → 12 of 12, hard 6 → 8 of 12).
    pub profile_box_widths: bool,
    /// How, with `bin_width_spread`, a cell's occluder offset within its
    /// `dy` and `dθ` bins is accounted for (see [`OccluderOffset`]).
    /// Default `across_scans` (choice; see docs/measurements.md).
    pub occluder_offset: OccluderOffset,
    /// With `bin_width_spread`, whether a front face's end (a box's corner)
    /// is spread along the face over the cell's `s` (target) and `s + dx`
    /// (occluder) bins on every ray. Spread independently per ray, two
    /// pressed corners leave rays near them a chance of a gap between the
    /// boxes on every scan (measured on a flush scene: the belief over `s`
    /// then settles on one bin; see `tests/tracking.rs`); `false` puts the
    /// corners at the cell centre. Default `false` (measured with the other
    /// defaults on seeds 0–71 against the defaults before 2026-12-17 — the
    /// paper's grid, corners spread per ray, `all_cells`, no guard: easy
    /// 71/72 against 70/72, hard 52/72 against 37/72; the belief before
    /// any box moves is much better calibrated, see docs/measurements.md).
    pub corner_spread: bool,
    /// With `occluder_offset = "across_scans"`, which cells' remembered
    /// offset evidence a push forgets: `all_cells` (any push clears every
    /// cell) or `pushed_cells` (the cells whose new mass is mostly pushed
    /// mass). Default `pushed_cells` (measured with the other defaults, before
    /// the coincident-face tie fix, on hard seeds 0–35: 23/36; 21/36 when it
    /// forgot every cell that any pushed state landed in).
    pub offset_memory_reset: OffsetMemoryReset,
    /// With `bin_width_spread` and a shared occluder offset (`per_scan` or
    /// `across_scans`), the prior probability, in `[0, 1)`, that the
    /// occluder is exactly flush with the target (aligned, at the same
    /// depth: a pair pushed together) in the cells whose `dy` and `dθ`
    /// bins hold that pose. `0` integrates the offset uniformly over every
    /// cell: a flush occluder the scans pin down then pays an Occam factor
    /// that the cells putting the occluder out of view do not, and near
    /// the face the belief moves to those. Default `0.0` (off).
    pub flush_probability: f64,
    /// Whether the occluder's far side (the side face at the end of its
    /// unknown width) is modelled: a return from behind the front line,
    /// beyond the occluder's end, that a far side at an admissible width
    /// and depth would give is explained by it (in profile, as the widths
    /// are), if it lies at least four hit σ behind the target's line and
    /// beyond the front face's crossing. Left out, such returns favour the
    /// cells whose occluder's front face is turned or extended to reach
    /// them, or whose target's near side sits where the occluder's far side
    /// is (hard seed 8's belief goes to the seam at the occluder's minimum
    /// width from its end: `tests/far_end_view.rs`). Default `true`
    /// (measured 2026-12-17 with the other defaults, hard seeds 0–287:
    /// 173 / 288 successes against 175 without it, failures of 10 cm or
    /// more 19 against 34 (20 trials left that class, 5 entered it: sign
    /// test p = 0.004), mean final error 3.1 against 3.6 cm; easy seeds
    /// 0–143 unchanged; the paper's hard seeds 0–11 9 / 12 against 11 / 12).
    /// One far side placed per ray is not one width shared by the scan
    /// (see `robot::tracking`'s `far_side`).
    pub occluder_far_side: bool,
    /// With the occluder's offset marginalised (`occluder_offset` other
    /// than `"per_ray"`, and `bin_width_spread`; `true` is an error
    /// without them), whether the occluder's
    /// faces are otherwise taken at the cell centre: the coverage of both
    /// its faces and the range of its side face, which `false` spreads per
    /// ray over the cell's `dy` and `dθ` bins. Spread per ray, an occluder
    /// flush with the target shows its side on the rays just past its
    /// corner (half the cell has it protruding), although the scans have
    /// pinned its offset at the flush pose: every cell whose seam is in view
    /// pays for that on every scan, 2–12 nats over 100 scans of a static
    /// pressed pair with the paddle at the face, and the belief leaves the
    /// corners the scans show for those out of view. At the centre, the
    /// cells of a pressed pair are equally likely wherever the seam (see
    /// `tests/tracking.rs`). Default `false` (measured on hard seeds 0–71:
    /// alone 43 / 72 against 52 / 72; with `pressed_prior = 0.5` and
    /// `flush_probability = 0.9` see `filter.pressed_prior`).
    pub occluder_faces_at_centre: bool,
    /// Whether the occluder's width is one unknown per cell, shared by
    /// every ray and scan, instead of taken per ray (in profile, with
    /// `profile_box_widths`, and its far side per ray, with
    /// `occluder_far_side`). With `true`, where the occluder's front face
    /// ends (its far side stands) is integrated over its prior,
    /// `geometry.box_width_m` widened by the corner's offset within the
    /// cell, for every ray of a scan at once (the rays the target also
    /// reaches in the cell keep the per-ray model); with `occluder_offset =
    /// "across_scans"` each cell keeps the interval of it its scans since
    /// the last push allow, as it keeps its offset's posterior, else each
    /// scan integrates it alone (see `robot::tracking`'s `width`). Default
    /// `false` (choice: see docs/measurements.md).
    pub shared_occluder_width: bool,
}

/// Which cells' remembered occluder-offset evidence a push forgets (see
/// [`BeamConfig::offset_memory_reset`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OffsetMemoryReset {
    /// Every cell's, whenever any cell is pushed. Near the face the grid
    /// always holds some cell whose occluder the paddle touches, so the
    /// memory is then cleared on every step.
    AllCells,
    /// Only the cells whose new mass is mostly pushed mass (see
    /// `TrackingModel::cells_moved`).
    PushedCells,
}

/// How a grid cell's occluder offset within its `dy` and `dθ` bins enters
/// the likelihood (see `robot::tracking`'s `offset` module).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OccluderOffset {
    /// Every occluder front-face ray's expected range is spread over the
    /// cell on its own, as if the offset were a new unknown per ray: each
    /// ray the occluder explains then pays the spread's lower density,
    /// while the target's face (the fitted line) pays nothing, which biases
    /// the belief toward giving rays to the target where the faces are
    /// flush.
    PerRay,
    /// The offset is one unknown shared by the scan's rays, marginalised
    /// once per scan: its Occam factor is still paid on every scan, more
    /// by the cells whose occluder explains more rays.
    PerScan,
    /// The offset is one unknown shared by every ray of every scan since
    /// the last push: each cell keeps its offset's (Gaussian) posterior,
    /// and a scan's factor is the predictive one given it (a
    /// Rao–Blackwellised histogram filter); reset when the paddle pushes.
    AcrossScans,
}

impl Default for BeamConfig {
    fn default() -> Self {
        Self {
            hit_sigma_m: None,
            outlier_weight: 0.05,
            outlier_no_return_probability: 0.1,
            max_range_m: None,
            bin_width_spread: true,
            likelihood_exponent: 1.0,
            profile_box_widths: true,
            occluder_offset: OccluderOffset::AcrossScans,
            corner_spread: false,
            offset_memory_reset: OffsetMemoryReset::PushedCells,
            flush_probability: 0.0,
            occluder_far_side: true,
            occluder_faces_at_centre: false,
            shared_occluder_width: false,
        }
    }
}

/// Standard deviation of the process noise added after a push, per
/// uncertain component. All defaults are (choice): a push of up to 5 mm
/// per control step turns the occluder by an unknown amount (the model
/// translates it only) and may slip.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProcessNoiseConfig {
    /// Along `s` (m). Default `0.0`: the target is assumed not pushed.
    pub s_m: f64,
    /// Along `dx` (m). Default `0.003`.
    pub dx_m: f64,
    /// Along `dy` (m). Default `0.003`.
    pub dy_m: f64,
    /// Along `dθ` (rad). Default `0.01`.
    pub dtheta_rad: f64,
}

impl Default for ProcessNoiseConfig {
    fn default() -> Self {
        Self {
            s_m: 0.0,
            dx_m: 0.003,
            dy_m: 0.003,
            dtheta_rad: 0.01,
        }
    }
}

impl ProcessNoiseConfig {
    /// The standard deviations in state order `(s, dx, dy, dθ)`.
    pub fn to_array(&self) -> [f64; 4] {
        [self.s_m, self.dx_m, self.dy_m, self.dtheta_rad]
    }
}

/// RANSAC fit of the target's front face on the first scan (see
/// [`crate::robot::fit_front_line`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RansacConfig {
    /// Line hypotheses drawn per extracted line, in `[1,
    /// MAX_RANSAC_ITERATIONS]` (a million). Default `300` (choice).
    pub iterations: usize,
    /// Largest distance of an inlier from the line (m). Default `0.025`,
    /// 2.5 × the laser's default σ (choice).
    pub inlier_threshold_m: f64,
    /// Fewest inliers (contiguous in ray order) a face must have. Default
    /// `8` (choice: a 12 cm face 0.45 m away spans ~15 rays).
    pub min_inliers: usize,
    /// Largest run of non-inlier rays inside one face (rays). Default `2`.
    pub max_gap_rays: usize,
    /// How many lines sequential RANSAC extracts at most. Default `4`.
    pub max_lines: usize,
    /// A front face's direction may leave the targets' configured angle
    /// range by this much (rad). Default `0.2` (choice: excludes side
    /// faces, which are turned by ~90°).
    pub angle_margin_rad: f64,
    /// Seed of the RANSAC draws (the fit is deterministic). Default `0`.
    pub seed: u64,
    /// Scans taken from the start pose and averaged for the fit (the robot
    /// stands still for them; only the first is a filter update), in `[1,
    /// MAX_INITIAL_SCANS]` (10 000).
    /// The target's face is fixed to the fitted line for the whole trial,
    /// so the fit's error (from one scan, ≈ 0.75° and 1.5 mm) is charged on
    /// every later ray the target explains; averaging `N` scans divides it
    /// by `√N`. Default `10` (choice, measured: with one scan, the paper's
    /// setting, easy 11/12 and hard 6/12; see docs/measurements.md).
    pub initial_scans: usize,
}

/// The most scans the start-pose fit may average.
pub const MAX_INITIAL_SCANS: usize = 10_000;

/// The largest magnitude of a grid axis' bounds (m, or rad for `dθ`).
pub const MAX_GRID_EXTENT: f64 = 10.0;

/// The smallest hit σ (m) the filter takes: a micrometre (below it the
/// Gaussian's `1/σ²` overflows over the grid's ranges).
pub const MIN_HIT_SIGMA_M: f64 = 1e-6;

/// The smallest outlier probabilities (`outlier_weight`,
/// `outlier_no_return_probability`) the filter takes.
pub const MIN_OUTLIER_PROBABILITY: f64 = 1e-12;

/// The most cells the box filter's grid may have: 4 000 000, about 90 times
/// the default grid (an update then takes of the order of a second). The
/// filter keeps a few hundred bytes per cell, so a larger grid is refused
/// as a typo rather than left to exhaust the machine's memory.
pub const MAX_FILTER_CELLS: usize = 4_000_000;

/// The most RANSAC hypotheses per line: a count that only costs time,
/// bounded so that a typo is an error rather than a fit that never ends.
pub const MAX_RANSAC_ITERATIONS: usize = 1_000_000;

impl Default for RansacConfig {
    fn default() -> Self {
        Self {
            iterations: 300,
            inlier_threshold_m: 0.025,
            min_inliers: 8,
            max_gap_rays: 2,
            max_lines: 4,
            initial_scans: 10,
            angle_margin_rad: 0.2,
            seed: 0,
        }
    }
}

/// The robot's tracking settings (`[filter]` in TOML).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterConfig {
    /// The histogram grid.
    pub grid: FilterGridConfig,
    /// The beam likelihood.
    pub beam: BeamConfig,
    /// Box width the push model and the expected scan assume (m): how far
    /// along the face from the corner a push still moves the box, how deep
    /// a side push reaches, and (with `push_turns`) the turn radius; most
    /// pushes land near the corner, where it makes no difference. Default:
    /// unset, meaning the middle of `geometry.box_width_m` (0.185 m).
    pub nominal_width_m: Option<f64>,
    /// Box depth the expected scan assumes (m). Default: unset, meaning the
    /// middle of `geometry.box_depth_m` (0.15 m).
    pub nominal_depth_m: Option<f64>,
    /// Process noise of a push.
    pub process_noise: ProcessNoiseConfig,
    /// The front-face fit.
    pub ransac: RansacConfig,
    /// The prior probability, in `[0, 1)`, that the occluder is pressed
    /// against the target (`dx = dy = dθ = 0`: its front-right corner on
    /// the target's front-left one, aligned), spread evenly over `s` on top
    /// of a uniform belief ([`crate::robot::initial_belief`]): the prior of
    /// a robot that expects either contingency. Under the uniform prior a
    /// scan of one flat face is best explained by an occluder out of view
    /// (every configuration the scan does not see stays possible there), so
    /// the belief over `s` leaves the corners a pressed pair allows for
    /// those that put the seam out of view. Default `0.0` (the paper:
    /// uniform). Measured with the SQP at 60 iterations (the defaults
    /// then), on hard seeds 0–71 against the defaults' 52 / 72:
    /// `0.5` gives 42 / 72; with `beam.flush_probability = 0.9` 45 / 72;
    /// with that and `beam.occluder_faces_at_centre` 49 / 72, and on seeds
    /// 72–143 48 / 72 against the defaults' 45 / 72 (97 / 144 each; 13
    /// failures of 10 cm or more against 15).
    pub pressed_prior: f64,
    /// Cells whose probability is below this fraction, in `[0, 1)`, of the
    /// most probable cell's are not evaluated by a scan: they take the
    /// scan's least log-likelihood
    /// (`slag_core::belief::HistogramFilter::skip_negligible`). Default
    /// `1e-250` (choice): below the 1e-200 floor a push lifts every cell
    /// to, so every cell is evaluated on the first scan after each push
    /// and only those the scans since have refuted further are skipped.
    /// `0` evaluates every cell.
    pub skip_below: f64,
    /// Whether the push model also pushes the occluder through its right
    /// side face (the seam's side), when the paddle moving left along the
    /// line catches it with its left edge (see [`crate::robot::PushModel`]).
    /// Default `true` (measured with the other defaults: hard seeds 0–431 296
    /// / 432 against 286 / 432 without, 25 trials won and 15 lost, no block
    /// of 144 seeds worse; easy seeds 0–143 unchanged; filtering ≈ 1.15× per
    /// update).
    pub side_pushes: bool,
    /// Whether a front push in the push model also turns the occluder, as
    /// a quasi-static push at a point off its centre of friction does
    /// (see [`crate::robot::PushModel`]): the nominal box about its centre,
    /// uniform pressure. Default `false` (the translation alone; measured
    /// on hard seeds 432–719: 244 / 288 against 240, 19 trials won and 15
    /// lost; on 0–143 123 / 144 against 127, 7 won and 11 lost:
    /// docs/measurements.md).
    pub push_turns: bool,
}

impl Default for FilterConfig {
    fn default() -> Self {
        Self {
            grid: FilterGridConfig::default(),
            beam: BeamConfig::default(),
            nominal_width_m: None,
            nominal_depth_m: None,
            process_noise: ProcessNoiseConfig::default(),
            ransac: RansacConfig::default(),
            pressed_prior: 0.0,
            skip_below: 1e-250,
            side_pushes: true,
            push_turns: false,
        }
    }
}

impl FilterConfig {
    /// The hit term's σ (m): `beam.hit_sigma_m`, else `laser.noise_sigma_m`.
    pub fn hit_sigma_m(&self, scenario: &ScenarioConfig) -> f64 {
        self.beam
            .hit_sigma_m
            .unwrap_or(scenario.laser.noise_sigma_m)
    }

    /// The maximum range (m): `beam.max_range_m`, else `laser.max_range_m`.
    pub fn max_range_m(&self, scenario: &ScenarioConfig) -> f64 {
        self.beam.max_range_m.unwrap_or(scenario.laser.max_range_m)
    }

    /// The box size the push model and the expected scan assume.
    pub fn nominal_size(&self, scenario: &ScenarioConfig) -> BoxSize {
        let g = &scenario.geometry;
        BoxSize::new(
            self.nominal_width_m.unwrap_or(g.box_width_m.mid()),
            self.nominal_depth_m.unwrap_or(g.box_depth_m.mid()),
        )
    }

    /// Checks every field, and that the grid covers every placement the
    /// scenario can draw: the target's `s` over both contingencies' target
    /// regions, the easy occluder's offsets and angle, and the hard case's
    /// zero offsets and angle. Errors name `filter.…`.
    pub fn validate(&self, scenario: &ScenarioConfig) -> Result<(), SimError> {
        let grid = &self.grid;
        grid.s_m.check(
            "filter.grid.s_m",
            &s_range(&[&scenario.easy.target, &scenario.hard.target]),
            "the target placements (easy.target, hard.target)",
        )?;
        let occ = &scenario.easy.occluder;
        let with_zero = |i: &Interval| Interval::new(i.min.min(0.0), i.max.max(0.0));
        grid.dx_m.check(
            "filter.grid.dx_m",
            &with_zero(&occ.offset_x_m),
            "easy.occluder.offset_x_m and the hard case (0)",
        )?;
        grid.dy_m.check(
            "filter.grid.dy_m",
            &with_zero(&occ.offset_y_m),
            "easy.occluder.offset_y_m and the hard case (0)",
        )?;
        grid.dtheta_rad.check(
            "filter.grid.dtheta_rad",
            &with_zero(&occ.angle_rad),
            "easy.occluder.angle_rad and the hard case (0)",
        )?;
        let cells = grid
            .axes()
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.bins));
        if cells.is_none_or(|n| n > MAX_FILTER_CELLS) {
            let bins: Vec<String> = grid.axes().iter().map(|a| a.bins.to_string()).collect();
            return Err(SimError::invalid_config(
                "filter.grid",
                format!(
                    "{} bins make more than the {MAX_FILTER_CELLS} cells the filter may have",
                    bins.join(" × ")
                ),
            ));
        }

        let beam = &self.beam;
        let sigma = self.hit_sigma_m(scenario);
        if beam.hit_sigma_m.is_none() && (sigma.is_nan() || sigma < MIN_HIT_SIGMA_M) {
            // (The user set the laser's σ, not this one.)
            return Err(SimError::invalid_config(
                "filter.beam.hit_sigma_m",
                format!(
                    "unset, it is laser.noise_sigma_m ({} m), and the filter needs a hit σ of at \
                     least {} m: set it (for a noise-free laser, say)",
                    super::number(sigma),
                    super::number(MIN_HIT_SIGMA_M)
                ),
            ));
        }
        let max_range = self.max_range_m(scenario);
        check_positive("filter.beam.max_range_m", max_range)?;
        check_within(
            "filter.beam.max_range_m",
            max_range,
            (0.0, super::laser::MAX_RANGE_M),
            "a table-top scanner's",
        )?;
        check_within(
            "filter.beam.hit_sigma_m",
            sigma,
            (MIN_HIT_SIGMA_M, 1.0),
            "from a micrometre to a metre",
        )?;
        check_open_unit("filter.beam.outlier_weight", beam.outlier_weight)?;
        check_within(
            "filter.beam.outlier_weight",
            beam.outlier_weight,
            (MIN_OUTLIER_PROBABILITY, 1.0),
            "a probability the beam model's logarithms can hold",
        )?;
        check_open_unit(
            "filter.beam.outlier_no_return_probability",
            beam.outlier_no_return_probability,
        )?;
        check_within(
            "filter.beam.outlier_no_return_probability",
            beam.outlier_no_return_probability,
            (MIN_OUTLIER_PROBABILITY, 1.0),
            "a probability the beam model's logarithms can hold",
        )?;
        let gamma = beam.likelihood_exponent;
        if !(gamma > 0.0 && gamma <= 1.0) {
            return Err(SimError::invalid_config(
                "filter.beam.likelihood_exponent",
                format!("must lie in (0, 1], got {gamma}"),
            ));
        }

        check_half_open_unit("filter.pressed_prior", self.pressed_prior)?;
        check_half_open_unit("filter.skip_below", self.skip_below)?;

        let flush = beam.flush_probability;
        check_half_open_unit("filter.beam.flush_probability", flush)?;
        let shared_offset = beam.bin_width_spread && beam.occluder_offset != OccluderOffset::PerRay;
        let needs_shared_offset =
            "needs bin_width_spread = true and occluder_offset = \"per_scan\" or \"across_scans\"";
        if flush > 0.0 && !shared_offset {
            return Err(SimError::invalid_config(
                "filter.beam.flush_probability",
                needs_shared_offset,
            ));
        }
        // (Without the shared offset the faces are spread per ray whatever
        // it says: a setting that would do nothing is an error.)
        if beam.occluder_faces_at_centre && !shared_offset {
            return Err(SimError::invalid_config(
                "filter.beam.occluder_faces_at_centre",
                needs_shared_offset,
            ));
        }

        let size = self.nominal_size(scenario);
        check_positive("filter.nominal_width_m", size.width_m)?;
        check_positive("filter.nominal_depth_m", size.depth_m)?;

        let noise = &self.process_noise;
        check_non_negative("filter.process_noise.s_m", noise.s_m)?;
        check_non_negative("filter.process_noise.dx_m", noise.dx_m)?;
        check_non_negative("filter.process_noise.dy_m", noise.dy_m)?;
        check_non_negative("filter.process_noise.dtheta_rad", noise.dtheta_rad)?;

        let ransac = &self.ransac;
        check_count_at_most(
            "filter.ransac.iterations",
            ransac.iterations,
            MAX_RANSAC_ITERATIONS,
        )?;
        check_positive(
            "filter.ransac.inlier_threshold_m",
            ransac.inlier_threshold_m,
        )?;
        if ransac.min_inliers < 2 {
            return Err(SimError::invalid_config(
                "filter.ransac.min_inliers",
                format!("a line needs at least 2 points, got {}", ransac.min_inliers),
            ));
        }
        if ransac.min_inliers > scenario.laser.num_rays {
            return Err(SimError::invalid_config(
                "filter.ransac.min_inliers",
                format!(
                    "the fit of the target's face needs {} hits, but the laser has {} rays (laser.num_rays): no scan could be fitted",
                    ransac.min_inliers, scenario.laser.num_rays
                ),
            ));
        }
        check_count("filter.ransac.max_lines", ransac.max_lines)?;
        check_count_at_most(
            "filter.ransac.initial_scans",
            ransac.initial_scans,
            MAX_INITIAL_SCANS,
        )?;
        check_non_negative("filter.ransac.angle_margin_rad", ransac.angle_margin_rad)
    }
}

/// `value` in `[0, 1)`.
fn check_half_open_unit(field: &str, value: f64) -> Result<(), SimError> {
    if (0.0..1.0).contains(&value) {
        Ok(())
    } else {
        Err(SimError::invalid_config(
            field,
            format!("must lie in [0, 1), got {value}"),
        ))
    }
}

/// `value` in the open interval `(0, 1)`.
fn check_open_unit(field: &str, value: f64) -> Result<(), SimError> {
    if value > 0.0 && value < 1.0 {
        Ok(())
    } else {
        Err(SimError::invalid_config(
            field,
            format!("must lie in (0, 1), got {value}"),
        ))
    }
}

/// The range of `s = (corner − nominal)·e₁(θ)` over the target placement
/// regions: the offset `(ox, oy)` and the angle `θ` of the front face.
/// Linear in the offset, so extreme at a corner of the offset rectangle;
/// for a corner, `ox cos θ + oy sin θ` is extreme at the angle range's ends
/// or where its derivative vanishes.
fn s_range(regions: &[&TargetPlacement]) -> Interval {
    let mut range = Interval::new(f64::INFINITY, f64::NEG_INFINITY);
    for region in regions {
        let a = &region.angle_rad;
        for ox in [region.offset_x_m.min, region.offset_x_m.max] {
            for oy in [region.offset_y_m.min, region.offset_y_m.max] {
                let offset = Vector2::new(ox, oy);
                let critical = oy.atan2(ox);
                let pi = std::f64::consts::PI;
                let candidates = [a.min, a.max, critical, critical - pi, critical + pi];
                for theta in candidates.into_iter().filter(|t| a.contains(*t)) {
                    let s = (Rotation2::new(theta) * Vector2::x()).dot(&offset);
                    range = Interval::new(range.min.min(s), range.max.max(s));
                }
            }
        }
    }
    range
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_grid_is_the_papers_and_the_default_refines_it() {
        let paper = FilterGridConfig::paper().to_grid().unwrap();
        assert_eq!(paper.cell_count(), 20_000);
        let w = paper.widths();
        assert!((w[0] - 0.012).abs() < 1e-12 && (w[1] - 0.024).abs() < 1e-12);
        assert!((w[2] - 0.024).abs() < 1e-12 && (w[3] - 0.036).abs() < 1e-12);
        let grid = FilterGridConfig::default().to_grid().unwrap();
        assert_eq!(grid.cell_count(), 44_000);
        let w = grid.widths();
        assert!((w[0] - 0.006).abs() < 1e-12 && (w[1] - 0.024).abs() < 1e-12);
        assert!((w[2] - 0.024).abs() < 1e-12 && (w[3] - 0.036).abs() < 1e-12);
        // The hard case's dx = 0, dy = 0 and dθ = 0 are bin centres.
        for axis in 1..4 {
            let centres = grid.axis_centres(axis).unwrap();
            assert!(centres.iter().any(|c| c.abs() < 1e-12), "{centres:?}");
        }
    }

    #[test]
    fn s_range_of_the_default_target_region() {
        let r = s_range(&[&TargetPlacement::default()]);
        // 0.08 (cos 22.5° + sin 22.5°) = 0.1045.
        let expected = 0.08 * ((PI8).cos() + (PI8).sin());
        assert!((r.max - expected).abs() < 1e-12, "{r:?}");
        assert!((r.min + expected).abs() < 1e-12, "{r:?}");
    }
    const PI8: f64 = std::f64::consts::PI / 8.0;

    #[test]
    fn uncovered_placements_name_the_axis() {
        let base = ScenarioConfig::default();
        type Edit = fn(&mut ScenarioConfig);
        let cases: Vec<(&str, Edit)> = vec![
            ("filter.grid.s_m", |c| c.filter.grid.s_m.max = 0.1),
            ("filter.grid.s_m", |c| {
                c.hard.target.offset_x_m = Interval::new(-0.13, 0.0)
            }),
            ("filter.grid.dx_m", |c| c.filter.grid.dx_m.max = -0.01),
            ("filter.grid.dx_m", |c| {
                c.easy.occluder.offset_x_m = Interval::new(-0.25, 0.0)
            }),
            ("filter.grid.dy_m", |c| c.filter.grid.dy_m.min = 0.0),
            ("filter.grid.dtheta_rad", |c| {
                c.easy.occluder.angle_rad = Interval::new(-0.2, 0.1)
            }),
            ("filter.grid.dtheta_rad.bins", |c| {
                c.filter.grid.dtheta_rad.bins = 0
            }),
            ("filter.beam.outlier_weight", |c| {
                c.filter.beam.outlier_weight = 0.0
            }),
            ("filter.beam.hit_sigma_m", |c| {
                c.laser.noise_sigma_m = 0.0;
            }),
            ("filter.nominal_width_m", |c| {
                c.filter.nominal_width_m = Some(-1.0)
            }),
            ("filter.process_noise.dy_m", |c| {
                c.filter.process_noise.dy_m = f64::NAN
            }),
            ("filter.ransac.min_inliers", |c| {
                c.filter.ransac.min_inliers = 1
            }),
            // More hits asked for than the laser has rays.
            ("filter.ransac.min_inliers", |c| c.laser.num_rays = 7),
        ];
        assert_eq!(base.filter.validate(&base), Ok(()));
        for (field, edit) in cases {
            let mut config = base.clone();
            edit(&mut config);
            let err = config.filter.validate(&config).err();
            assert_eq!(
                err.as_ref().and_then(SimError::field),
                Some(field),
                "{err:?}"
            );
        }
    }

    #[test]
    fn unset_values_follow_the_scenario() {
        let mut config = ScenarioConfig::default();
        config.laser.noise_sigma_m = 0.02;
        assert_eq!(config.filter.hit_sigma_m(&config), 0.02);
        assert_eq!(config.filter.max_range_m(&config), 1.0);
        let size = config.filter.nominal_size(&config);
        assert!((size.width_m - 0.185).abs() < 1e-12);
        assert!((size.depth_m - 0.15).abs() < 1e-12);
    }
}
