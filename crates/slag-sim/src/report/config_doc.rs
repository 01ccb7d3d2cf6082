//! The default configuration as commented TOML: each key under a comment
//! saying what it is, its unit, and where its default comes from (the
//! paper, a choice, a measurement).
//!
//! The comments are the `///` docs of the configuration structs, kept here
//! as a table because serde does not carry docs. The tests hold the table
//! to the configuration: every key and table that the default
//! configuration prints must have a comment, and every entry must name a
//! key that exists, so adding a setting without documenting it here fails
//! the tests.

use crate::error::SimError;
use crate::trial::TrialConfig;

/// `(dotted key, comment)` for every table and key of [`TrialConfig`]
/// (keys of `min`/`max` intervals and grid axes are documented once, by
/// [`generic_doc`]).
const DOCS: &[(&str, &str)] = &[
    (
        "scenario",
        "The simulated world, the laser and the robot's tracking filter.",
    ),
    (
        "planner",
        "How the robot plans: the re-planning controller, the smooth planning models and how long each planned action is held.",
    ),
    (
        "scenario.geometry",
        "Box and paddle sizes, start and nominal positions.",
    ),
    ("scenario.laser", "The wrist laser scanner."),
    ("scenario.control", "Control period and velocity limit."),
    (
        "scenario.physics",
        "Simulation resolution and per-trial physical randomisation.",
    ),
    ("scenario.easy", "The easy contingency's placement regions."),
    ("scenario.hard", "The hard contingency's placement region."),
    (
        "scenario.filter",
        "The robot's tracking settings: histogram grid, beam likelihood, push model, RANSAC.",
    ),
    (
        "scenario.geometry.box_width_m",
        "Range each box's width (front face) is drawn from per trial (m). Default `[0.12, 0.25]` (choice; the paper's boxes are \"of unknown dimensions\").",
    ),
    (
        "scenario.geometry.box_depth_m",
        "Range each box's depth (side faces) is drawn from per trial (m). Default `[0.10, 0.20]` (choice).",
    ),
    (
        "scenario.geometry.paddle_width_m",
        "Paddle extent across, along world `x` (m). Default `0.01` (choice).",
    ),
    (
        "scenario.geometry.paddle_length_m",
        "Paddle extent along, world `y` (m). Default `0.10` (choice).",
    ),
    (
        "scenario.geometry.paddle_tip_start_m",
        "World position of the paddle tip at the start of a trial (m). Default `[0.0, 0.0]` (choice).",
    ),
    (
        "scenario.geometry.nominal_target_corner_m",
        "Nominal world position of the target's front-left corner, the centre of its placement region (m). Default `[0.0, 0.35]`, ~0.35 m ahead of the paddle's start (choice).",
    ),
    (
        "scenario.geometry.start_clearance_m",
        "Least distance every possible box placement must keep from the paddle and laser at their start pose (m); checked by `ScenarioConfig::validate`. Default `0.03` (choice).",
    ),
    (
        "scenario.laser.num_rays",
        "Number of rays in the fan, at most 100 000. Default `60` (paper).",
    ),
    (
        "scenario.laser.fov_rad",
        "Full angle of the fan, centred on `+y` (rad), in `(0, π)`. Default `π/3` = 60° (paper).",
    ),
    (
        "scenario.laser.max_range_m",
        "Maximum range (m): a ray that hits nothing within it reads exactly this. Default `1.0` (choice).",
    ),
    (
        "scenario.laser.noise_sigma_m",
        "Standard deviation of the Gaussian noise added to each hit's range (m). Default `0.01` (choice).",
    ),
    (
        "scenario.laser.mount_offset_m",
        "Distance of the laser's origin behind the paddle tip, along the paddle (m); `0.10` puts it at the paddle's back end, the wrist. Default `0.10` (choice).",
    ),
    (
        "scenario.control.dt_s",
        "Control period: how long one command is held, and the time between two scans (s). Default `0.1` (choice).",
    ),
    (
        "scenario.control.max_speed_mps",
        "Bound on each velocity component, `‖u‖∞ <= max_speed_mps` (m/s); larger commands are clipped. Default `0.05` (choice).",
    ),
    (
        "scenario.physics.substeps",
        "Physics steps per control step, at most 10 000; the physics step is `control.dt_s / substeps`. Default `10` (choice: 10 ms steps, 0.5 mm of paddle travel at full speed).",
    ),
    (
        "scenario.physics.friction_quadrature_points",
        "Quadrature points per side of a box's footprint for the table friction integral (`n × n` points), at most 1 000. Default `10` (choice: the torque of a spinning square is then within 0.4 % of its closed form).",
    ),
    (
        "scenario.physics.box_mass_kg",
        "Range each box's mass is drawn from (kg). Default `[0.2, 1.0]` (choice).",
    ),
    (
        "scenario.physics.table_friction",
        "Range each box's box–table Coulomb friction coefficient is drawn from (dimensionless). Default `[0.3, 0.6]` (choice).",
    ),
    (
        "scenario.physics.contact_friction",
        "Range the paddle–box (and box–box) contact friction coefficient is drawn from, one per trial (dimensionless). Default `[0.2, 0.5]` (choice).",
    ),
    (
        "scenario.physics.centre_of_friction_max_frac",
        "Largest offset of a box's centre of friction from its geometric centre, per axis, as a fraction of the box's width (along `x`) and depth (along `y`); each offset is drawn uniformly from `[-f, f]` times the size. At most `1/12` (see `MAX_CENTRE_OF_FRICTION_FRAC`). Default `0.05` (choice).",
    ),
    (
        "scenario.easy.target",
        "The target's placement region (paper).",
    ),
    (
        "scenario.easy.occluder",
        "The occluder's placement region relative to the target (paper).",
    ),
    (
        "scenario.easy.max_attempts",
        "How many joint placements rejection sampling draws before it gives up on finding one without overlap, at most a million. Default `1000` (choice; with the default regions 2.6 % of draws overlap).",
    ),
    (
        "scenario.easy.target.offset_x_m",
        "World-`x` offset of the target's front-left corner from the nominal corner (m). Default `[-0.08, 0.08]` (paper: a 16 × 16 cm region).",
    ),
    (
        "scenario.easy.target.offset_y_m",
        "World-`y` offset of the target's front-left corner from the nominal corner (m). Default `[-0.08, 0.08]` (paper: a 16 × 16 cm region).",
    ),
    (
        "scenario.easy.target.angle_rad",
        "Orientation of the target (rad). Default `[-π/8, π/8]` (paper: a 45° range).",
    ),
    (
        "scenario.easy.occluder.offset_x_m",
        "Target-frame `x` of the occluder's front-right corner (m): negative is to the target's left. Default `[-0.20, 0.0]` (paper: a 20 × 20 cm region; its position relative to the target is a choice).",
    ),
    (
        "scenario.easy.occluder.offset_y_m",
        "Target-frame `y` of the occluder's front-right corner (m): positive is further from the robot than the target's front face. Default `[-0.10, 0.10]` (paper: a 20 × 20 cm region; its position is a choice).",
    ),
    (
        "scenario.easy.occluder.angle_rad",
        "Orientation of the occluder relative to the target (rad). Default `[-π/18, π/18]` (paper: a 20° range).",
    ),
    (
        "scenario.hard.target",
        "The pair's placement region, given for the target (paper: the same 16 × 16 cm, 45° region as the easy target).",
    ),
    (
        "scenario.hard.target.offset_x_m",
        "World-`x` offset of the target's front-left corner from the nominal corner (m). Default `[-0.08, 0.08]` (paper: a 16 × 16 cm region).",
    ),
    (
        "scenario.hard.target.offset_y_m",
        "World-`y` offset of the target's front-left corner from the nominal corner (m). Default `[-0.08, 0.08]` (paper: a 16 × 16 cm region).",
    ),
    (
        "scenario.hard.target.angle_rad",
        "Orientation of the target (rad). Default `[-π/8, π/8]` (paper: a 45° range).",
    ),
    ("scenario.filter.grid", "The histogram grid."),
    ("scenario.filter.beam", "The beam likelihood."),
    (
        "scenario.filter.nominal_width_m",
        "Box width the push model and the expected scan assume (m): how far along the face from the corner a push still moves the box, how deep a side push reaches, and (with `push_turns`) the turn radius; most pushes land near the corner, where it makes no difference (hard seed 0 runs the same trial with 0.12 and 0.5). Default: unset, meaning the middle of `geometry.box_width_m` (0.185 m).",
    ),
    (
        "scenario.filter.nominal_depth_m",
        "Box depth the expected scan assumes (m). Default: unset, meaning the middle of `geometry.box_depth_m` (0.15 m).",
    ),
    ("scenario.filter.process_noise", "Process noise of a push."),
    ("scenario.filter.ransac", "The front-face fit."),
    (
        "scenario.filter.grid.s_m",
        "`s`, the target's front-left corner along the fitted front line, from the projection of the nominal corner (m). Default 40 bins × 0.6 cm over `[-0.12, 0.12]` (choice; the paper: 20 × 1.2 cm). With the corners at the cell centres a 1.2 cm bin leaves a visible corner up to 6 mm from its bin's centre, which a paddle parked on the corner resolves (measured: easy seed 1 lost its corner). `FilterGridConfig::paper()` is the paper's 20 000-cell grid.",
    ),
    (
        "scenario.filter.grid.dx_m",
        "`dx`, the occluder's front-right corner along the target's front face, from the target's corner (m). Default 10 bins × 2.4 cm (paper) over `[-0.228, 0.012]` (choice: the hard case's `dx = 0` is a bin centre).",
    ),
    (
        "scenario.filter.grid.dy_m",
        "`dy`, the occluder's front-right corner away from the target's front face (m). Default 10 bins × 2.4 cm (paper) over `[-0.132, 0.108]` (choice: the hard case's `dy = 0` is a bin centre; measured against `[-0.12, 0.12]`: hard 7/12 → 10/12).",
    ),
    (
        "scenario.filter.grid.dtheta_rad",
        "`dθ`, the occluder's orientation relative to the target (rad). Default 11 bins × 0.036 rad (paper's width) over `[-0.198, 0.198]` (choice: the hard case's `dθ = 0` is a bin centre; the paper: 10 bins).",
    ),
    (
        "scenario.filter.beam.hit_sigma_m",
        "Standard deviation of the Gaussian hit term (m). Default: unset, meaning `laser.noise_sigma_m` (choice).",
    ),
    (
        "scenario.filter.beam.outlier_weight",
        "Weight of the outlier term, in `(0, 1)`: the probability that a reading is unrelated to the modelled boxes. Default `0.05` (choice: an unexplained ray then costs ~7 nats instead of zeroing the belief).",
    ),
    (
        "scenario.filter.beam.outlier_no_return_probability",
        "Probability that an outlier reads \"no return\" (exactly the maximum range) rather than a range uniform over `[0, max_range)`, in `(0, 1)`. Default `0.1` (choice).",
    ),
    (
        "scenario.filter.beam.max_range_m",
        "Maximum range (m): readings at or beyond it are \"no return\". Default: unset, meaning `laser.max_range_m` (choice).",
    ),
    (
        "scenario.filter.beam.bin_width_spread",
        "Whether the likelihood of a cell accounts for the cell's width: the hit variance is inflated by the spread of the expected range across the cell and the hit probability of a face edge is averaged over it. Default `true` (\"bins are coarser than the noise\", docs/spec/SCENARIO.md). Measured (seeds 0–11) with `occluder_offset = \"per_ray\"` and one initial scan: `false` left easy at 12/12 and raised hard from 2/12 to 7/12; `occluder_offset` is the fix that keeps the cell accounting.",
    ),
    (
        "scenario.filter.beam.likelihood_exponent",
        "Exponent `γ ∈ (0, 1]` on the scan's likelihood (tempering). The cell-spread inflation treats a cell's offset from the truth as independent per ray, but it is common to every ray of a face and to every scan, so a cell's evidence is overcounted as rays and scans accumulate; `γ < 1` tempers it (the paper overstated its noise for the same reason). Default `1.0` (no tempering; see the report).",
    ),
    (
        "scenario.filter.beam.profile_box_widths",
        "Whether each ray takes the boxes' unknown widths at their most favourable for its own reading (a profile likelihood: a return lets a front face reach as far as `geometry.box_width_m.max`, a no return ends it at `min`) instead of averaging them over their uniform prior. Averaged, every ray and scan multiplies in its own `P(width ≥ c)` although each width is one shared unknown, which favours the narrowest boxes the scans allow. Depths stay averaged. Default `true` (measured).",
    ),
    (
        "scenario.filter.beam.occluder_offset",
        "How, with `bin_width_spread`, a cell's occluder offset within its `dy` and `dθ` bins enters the likelihood: `per_ray` (each occluder ray's range spread over the cell on its own: every ray the occluder explains pays the wider spread, which biases the belief toward the target where the faces are flush), `per_scan` (one shared unknown per scan, marginalised in closed form: its Occam factor is paid every scan) or `across_scans` (one unknown for every scan since the last push: each cell keeps its offset's posterior, a Rao–Blackwellised filter). Default `across_scans` (choice, measured).",
    ),
    (
        "scenario.filter.beam.corner_spread",
        "With `bin_width_spread`, whether a front face's end (a box's corner) is spread along the face over the cell's `s` (target) and `s + dx` (occluder) bins on every ray. Spread independently per ray, two pressed corners leave rays near them a chance of a gap between the boxes on every scan, and the belief over `s` settles on one bin of a flush pair; `false` puts the corners at the cell centre. Default `false` (measured with the other defaults on seeds 0–71 against the defaults before 2026-12-17 — the paper's grid, corners spread per ray, `all_cells`, no guard: easy 71/72 against 70/72, hard 52/72 against 37/72; the belief before any box moves is much better calibrated, see docs/measurements.md).",
    ),
    (
        "scenario.filter.beam.offset_memory_reset",
        "With `occluder_offset = \"across_scans\"`, which cells' remembered offset evidence a push forgets: `all_cells` (any push clears every cell; near the face some cell's occluder is always touched, so the memory is then cleared on every step) or `pushed_cells` (the cells whose new mass is mostly pushed mass). Default `pushed_cells` (measured with the other defaults, before the coincident-face tie fix, on hard seeds 0–35: 23/36; 21/36 when it forgot every cell that any pushed state landed in).",
    ),
    (
        "scenario.filter.beam.flush_probability",
        "With `bin_width_spread` and a shared occluder offset (`per_scan` or `across_scans`), the prior probability, in `[0, 1)`, that the occluder is exactly flush with the target (aligned, at the same depth: a pair pushed together) in the cells whose `dy` and `dθ` bins hold that pose. `0` integrates the offset uniformly over every cell: a flush occluder the scans pin down then pays an Occam factor that the cells putting the occluder out of view do not, and near the face the belief moves to those. Default `0.0` (off).",
    ),
    (
        "scenario.filter.beam.occluder_far_side",
        "Whether the occluder's far side (the side face at the end of its unknown width) is modelled: a return from behind the front line, beyond the occluder's end, that a far side at an admissible width and depth would give is explained by it (in profile, as the widths are), if it lies at least four hit σ behind the target's line and beyond the front face's crossing. Left out, such returns favour the cells whose occluder's front face is turned or extended to reach them, or whose target's near side sits where the occluder's far side is (hard seed 8's belief goes to the seam at the occluder's minimum width from its end: `tests/far_end_view.rs`). Default `true` (measured 2026-12-17 with the other defaults, hard seeds 0–287: 173 / 288 successes against 175 without it, failures of 10 cm or more 19 against 34 (20 trials left that class, 5 entered it: sign test p = 0.004), mean final error 3.1 against 3.6 cm; easy seeds 0–143 unchanged; the paper's hard seeds 0–11 9 / 12 against 11 / 12). One far side placed per ray is not one width shared by the scan (see `robot::tracking`'s `far_side`).",
    ),
    (
        "scenario.filter.beam.occluder_faces_at_centre",
        "With the occluder's offset marginalised (`occluder_offset` other than `per_ray`, and `bin_width_spread`; `true` is an error without them), whether the occluder's faces are otherwise taken at the cell centre: the coverage of both its faces and the range of its side face, which `false` spreads per ray over the cell's `dy` and `dθ` bins. Spread per ray, an occluder flush with the target shows its side on the rays just past its corner (half the cell has it protruding), although the scans have pinned its offset at the flush pose: every cell whose seam is in view pays for that on every scan, 2–12 nats over 100 scans of a static pressed pair with the paddle at the face, and the belief leaves the corners the scans show for those out of view. At the centre, the cells of a pressed pair are equally likely wherever the seam (see `tests/tracking.rs`). Default `false` (measured on hard seeds 0–71: alone 43 / 72 against 52 / 72; with `pressed_prior = 0.5` and `flush_probability = 0.9` see `filter.pressed_prior`).",
    ),
    (
        "scenario.filter.beam.shared_occluder_width",
        "Whether the occluder's width is one unknown per cell, shared by every ray and scan, instead of taken per ray (in profile, with `profile_box_widths`, and its far side per ray, with `occluder_far_side`). With `true`, where the occluder's front face ends (its far side stands) is integrated over its prior, `geometry.box_width_m` widened by the corner's offset within the cell, for every ray of a scan at once (the rays the target also reaches in the cell keep the per-ray model); with `occluder_offset = \"across_scans\"` each cell keeps the interval of it its scans since the last push allow, as it keeps its offset's posterior, else each scan integrates it alone (see `robot::tracking`'s `width`). Default `false` (choice: see docs/measurements.md).",
    ),
    (
        "scenario.filter.pressed_prior",
        "The prior probability, in `[0, 1)`, that the occluder is pressed against the target (`dx = dy = dθ = 0`: its front-right corner on the target's front-left one, aligned), spread evenly over `s` on top of a uniform belief (`robot::initial_belief`): the prior of a robot that expects either contingency. Under the uniform prior a scan of one flat face is best explained by an occluder out of view (every configuration the scan does not see stays possible there), so the belief over `s` leaves the corners a pressed pair allows for those that put the seam out of view. Default `0.0` (the paper: uniform). Measured with the SQP at 60 iterations (the defaults then), on hard seeds 0–71 against the defaults' 52 / 72: `0.5` gives 42 / 72; with `beam.flush_probability = 0.9` 45 / 72; with that and `beam.occluder_faces_at_centre` 49 / 72, and on seeds 72–143 48 / 72 against the defaults' 45 / 72 (97 / 144 each; 13 failures of 10 cm or more against 15).",
    ),
    (
        "scenario.filter.side_pushes",
        "Whether the push model also pushes the occluder through its right side face (the seam's side): the paddle's front edge lies along world `x` and the line is tilted, so with the tip at the line its left corner is ≈ 1.7 mm behind it, and moving left along the line it catches a flush occluder's corner; the occluder then translates along its face to the paddle's left edge (no turn). Default `true` (measured with the other defaults: hard seeds 0–431 296 / 432 against 286 / 432 without, 25 trials won and 15 lost, no block of 144 seeds worse; easy seeds 0–143 unchanged; filtering ≈ 1.15× per update).",
    ),
    (
        "scenario.filter.push_turns",
        "Whether a front push also turns the occluder: pushed at a point off its centre of friction (the nominal box's centre, uniform pressure), the box turns and slides as a quasi-static push does under the ellipsoidal approximation of the table's limit surface, the paddle's contact sticking or sliding at `physics.contact_friction`'s middle (see `robot::PushModel`). Against rapier (`tests/front_push_turn.rs`, 2 cm pushes of an 18.5 × 15 cm box), 8 cm from the centre the model turns it within 0.008 rad of rapier's 0.14–0.15 rad and puts the corner within 1.2 mm of rapier's (the translation alone: 2.5–2.7 cm off); 4 cm from the centre it turns 0.067–0.085 rad against rapier's 0.09–0.13, the corner 3–6 mm off (translation: 7–17 mm). Default `false` (the translation alone; measured with the other defaults on hard seeds 432–719: 244 / 288 against 240, 19 trials won and 15 lost; on 0–143 123 / 144 against 127, 7 won and 11 lost: no gain, so not adopted).",
    ),
    (
        "scenario.filter.skip_below",
        "Cells whose probability is below this fraction, in `[0, 1)`, of the most probable cell's are not evaluated by a scan: they take the scan's least log-likelihood, so they stay negligible (an approximation; the time saved is the share of cells skipped). Default `1e-250` (choice): below the `1e-200` floor a push lifts every cell to, so every cell is evaluated on the first scan after each push and only the cells the scans since have refuted further are skipped. `0` evaluates every cell.",
    ),
    (
        "scenario.filter.process_noise.s_m",
        "Along `s` (m). Default `0.0`: the target is assumed not pushed.",
    ),
    (
        "scenario.filter.process_noise.dx_m",
        "Along `dx` (m). Default `0.003`.",
    ),
    (
        "scenario.filter.process_noise.dy_m",
        "Along `dy` (m). Default `0.003`.",
    ),
    (
        "scenario.filter.process_noise.dtheta_rad",
        "Along `dθ` (rad). Default `0.01`.",
    ),
    (
        "scenario.filter.ransac.iterations",
        "Line hypotheses drawn per extracted line, at most a million. Default `300` (choice).",
    ),
    (
        "scenario.filter.ransac.inlier_threshold_m",
        "Largest distance of an inlier from the line (m). Default `0.025`, 2.5 × the laser's default σ (choice).",
    ),
    (
        "scenario.filter.ransac.min_inliers",
        "Fewest inliers (contiguous in ray order) a face must have. Default `8` (choice: a 12 cm face 0.45 m away spans ~15 rays).",
    ),
    (
        "scenario.filter.ransac.max_gap_rays",
        "Largest run of non-inlier rays inside one face (rays). Default `2`.",
    ),
    (
        "scenario.filter.ransac.max_lines",
        "How many lines sequential RANSAC extracts at most. Default `4`.",
    ),
    (
        "scenario.filter.ransac.angle_margin_rad",
        "A front face's direction may leave the targets' configured angle range by this much (rad). Default `0.2` (choice: excludes side faces, which are turned by ~90°).",
    ),
    (
        "scenario.filter.ransac.seed",
        "Seed of the RANSAC draws (the fit is deterministic). Default `0`.",
    ),
    (
        "scenario.filter.ransac.initial_scans",
        "Scans taken from the start pose and averaged for the fit (the robot stands still for them; only the first is a filter update), 1 to 10 000. The target's face is fixed to the fitted line for the whole trial, so the fit's error is charged on every later ray; averaging `N` scans divides it by `√N`. Default `10` (choice, measured; the paper fitted one scan).",
    ),
    (
        "planner.controller",
        "The re-planning controller. Defaults: k = 15 (paper), ω = 0.99 (measured; the paper's 0.5), plans always goal-directed (paper's hardware run), the hypothesis-ratio divergence test at 0.8 (paper's hardware run), r = 0.01 m, T = 20 knots, α = 0.5, the region scale of `Γ` at four bin widths, SQP to an optimality of 1e-4 in at most 30 iterations with Clarabel's QP tolerance of 1e-8 (choices, measured: see the source).",
    ),
    ("planner.model", "The smooth planning models."),
    (
        "planner.action_repeat",
        "Control steps (each with a scan and a filter update) per planning step: the planner's step is `action_repeat × control.dt_s` (executed in fewer control steps when slow, see `planner.execute_at_speed_limit`). Default 5 (choice: a 20-knot plan then spans 9.5 s, enough to reach the corner 0.35 m away at 0.05 m/s).",
    ),
    (
        "planner.execute_at_speed_limit",
        "Execute each planning step's motion at up to the speed limit: a step planned at a fraction `f` of `control.max_speed_mps` moves the same displacement in `max(1, ⌈f · action_repeat⌉)` control steps (each with a scan and a filter update) instead of `action_repeat`. The path is unchanged; slow plans (the last approach, which the action cost spreads over the whole horizon) take fewer updates. `false` holds every step for its whole duration. Default `true` (choice, measured 2026-12-23 before `fallback_goal_distance`: hard seeds 0–575 405 / 576 against 404 / 576 with `false`, 69 trials won and 68 lost, the median hard trial 151–159 updates against 236–253.5 per block of 144 seeds; easy seeds 0–71 72 / 72 either way, median 83.5 against 96).",
    ),
    (
        "planner.seeds",
        "Start each goal-directed SQP from the straight, sweep and push templates as well. Default `true`.",
    ),
    (
        "planner.target_guard_probability",
        "Guard the paddle's motion: a control step that would take the paddle past the target's fitted front line where the belief gives the target's face more than this probability under it is stopped at the line. `0 ≤ p < 1`; 0 never guards. Default `0.05` (choice, measured: most failures used to shove the target, which the tracking model holds on its line; with the paper's grid and per-ray corner spread the guard took hard failures of 10 cm or more from 10 to 6 of 36 but successes from 20 to 17; all the defaults give hard 52/72 on seeds 0–71, 5 failures of 10 cm or more).",
    ),
    (
        "planner.max_tip_depth_m",
        "The deepest the paddle's tip goes behind the target's fitted front line (m): a control step that would take it deeper goes no deeper (a deep push at the occluder's end turns it beyond the filter grid's `dθ`, and a push at a wrongly believed occluder moves the target). `inf` never limits it (the paper's robot). Default `0.04` (choice, measured: hard seeds 0–431 286 / 432 against 276 / 432 with the grid's deepest `dy`, 0.108 m, the default until 2026-12-21, 18 trials won and 8 lost; 0.108 m gave 185 / 288 against 173 / 288 with `inf` on seeds 0–287; easy seeds 0–143 unchanged).",
    ),
    (
        "planner.relocalise",
        "Re-localisation when the target is seen off its fitted line: right of the belief's corner, where the target's face must be, rays read well beyond the line (and no face is left on it right of where they hit), or the face near its right end has turned (`max_turn_rad`). The controller run then stops, the target's face is refitted where those rays hit (RANSAC refined from their line), and the filter starts again from its prior on the new line. Default: on, at most twice.",
    ),
    (
        "planner.relocalise.max_relocalisations",
        "Re-localisations allowed per trial; 0 never checks (the paper's robot). Default `2` (measured with the other defaults: hard seeds 0–287 171 / 288 against 167 / 288 with 0, failures of 10 cm or more 36 against 39, no trial lost; on seeds 144–287, which chose nothing, 72 against 71; easy seeds 0–143 and both contingencies' seeds 0–11 unchanged, as it never fired there).",
    ),
    (
        "planner.relocalise.behind_m",
        "How far beyond the line a reading counts as \"the face is not there\" (m). Default `0.03` (choice: 3 σ of the laser).",
    ),
    (
        "planner.relocalise.fraction",
        "The fraction, in `(0, 1]`, of the checked rays (those crossing the line 1 cm to 11 cm right of the believed corner) that must read beyond it. Default `0.6` (choice).",
    ),
    (
        "planner.relocalise.min_rays",
        "The fewest checked rays for a scan to count, `≥ 1`. Default `4` (choice).",
    ),
    (
        "planner.relocalise.consecutive_scans",
        "Scans in a row that must show the face gone (or turned), `≥ 1`. Default `3` (choice).",
    ),
    (
        "planner.relocalise.max_turn_rad",
        "The turn check: how far the target's face may turn from its line near its right end (rays crossing the line within the narrowest target's width left of the face's end, which is the target's whatever the belief) before the target counts as moved (rad, in `(0, π/2)`; `inf` turns the check off). A target pushed at its left end turns about its right corner, where the first check does not look. The slope must also exceed 2.5 of its standard errors on each scan. Default `0.15` (choice: the failed hard trials whose target moved unseen had it turned 0.22 rad in the median, the successes with a moved target 0.08; measured first on the seeds that chose no default: hard seeds 432–575 117 / 144 against 109 / 144 with `inf`, 10 trials won and 2 lost, failures of 10 cm or more 6 against 15; 576–719 123 against 115, 9 won and 1 lost; then seeds 0–431 349 against 331, 20 won and 2 lost: over 0–719 589 / 720 against 555, failures of 10 cm or more 25 against 60; easy seeds 0–143 144 / 144 against 143 / 144; the paper's seeds the same trials).",
    ),
    (
        "planner.relocalise.turn_fit",
        "How the turn check fits the hits near the target's right end: `free` (depth against position along the line, slope and offset free) or `pivot` (a line through the face's right end on the old line, about which a target pushed at its left end turns: the slope alone, known far better from a few hits). Default `free` (measured: `pivot` sees most of the turned targets `free` misses, 3 such failures against 9 on hard seeds 432–719 and 6 against 10 on 1008–1295, but re-localises more often, and those runs lose other trials: 254 / 288 against 251 on 432–719, 16 won and 13 lost; on the fresh seeds 1008–1295 243 against 252, 9 won and 18 lost).",
    ),
    ("planner.controller.planner", "Settings of plan creation."),
    (
        "planner.controller.goal_radius",
        "Goal radius `r` in the goal residual's units. Box planner default: 0.01 m (choice).",
    ),
    (
        "planner.controller.goal_probability",
        "Stop once `Θ(b, r, x_g) ≥ ω`. Box planner default: 0.99 (measured on hard seeds 0–719, first on 432–719, where settings are compared since 2026-12-23: against 0.9 626 / 720 against 589, 41 trials won and 4 lost, median updates 184.5 against 172; then on the fresh seeds 720–1007 240 / 288 against 235, 8 won and 3 lost, failures of 10 cm or more 23 against 17; 0.9 had given 555 / 720 against the paper's 0.5, 510; easy seeds 0–143 and the paper's seeds 0–11 the same trials as with 0.9; 0.999 gave 632 / 720, not significantly more, in more updates; see docs/measurements.md).",
    ),
    (
        "planner.controller.min_information",
        "`ρ`: a diverged plan is abandoned only once its executed part has brought the information term of `J` below `1 − ρ` (`0 ≤ ρ < 1`). Default 0.05.",
    ),
    (
        "planner.controller.max_updates",
        "Stop after this many filter updates made while planning and acting (≥ 1); a trial's `filter_updates` also counts the update with its first scan, made before, so a trial stopped by this limit reports one more. Box planner default: 600 (choice, measured: of the 38 hard trials of seeds 0–431 that reached 400 updates, the default until 2026-12-21, 17 succeed by 600, after 416–576 updates, and one more by 1000; see docs/measurements.md).",
    ),
    (
        "planner.controller.max_plans",
        "Stop after this many plans (≥ 1). Box planner default: 40 (choice).",
    ),
    (
        "planner.controller.planner.samples",
        "Number of samples `k`, the hypothesis included (2 to 10 000). Box planner default: 15 (paper).",
    ),
    (
        "planner.controller.planner.horizon",
        "Planning horizon `T` in knots, so `T − 1` actions (2 to 100 000, and `samples × horizon` at most 10 000 000). Box planner default: 20 (choice).",
    ),
    (
        "planner.controller.planner.action_cost",
        "Action-cost weight `α ≥ 0` in `J`. Box planner default: 0.5 (choice).",
    ),
    (
        "planner.controller.planner.min_relative_density",
        "Samples other than the hypothesis are drawn among states whose density is at least this fraction of the mode's (`0 < ε ≤ 1`): the scale-free form of the paper's threshold. Default 0.01.",
    ),
    (
        "planner.controller.planner.transcription",
        "How Problem 1 is transcribed. Default `Transcription::Shooting` (see its docs and the README's measurements for why).",
    ),
    (
        "planner.controller.planner.weight_form",
        "How the weights are transcribed (direct transcription only). Default `WeightForm::Log`.",
    ),
    (
        "planner.controller.planner.information_plans",
        "When the goal-directed plan's nominal final belief is not confident (`Θ(b̄_T) < ω`), replace it by an information-gathering plan without the goal constraint (Algorithm 2, steps 3–5). Box planner default: `false` (paper's hardware run: always goal-directed).",
    ),
    (
        "planner.controller.planner.fallback_goal_distance",
        "When the goal-directed solve does not converge, the information plan (no goal) is executed instead (docs/spec/ALGORITHM.md §6); it may lead away from the goal, and once the goal is beyond one plan's reach every later goal-directed solve fails too. A fallback whose hypothesis ends farther than this from the goal (m) is replaced by the goal-directed solve's last iterate when that ends nearer. `inf`: always the information plan. Box planner default: 0.3 m (choice, below one plan's reach of 0.475 m; measured on hard seeds 0–575: 402 / 576 against 405 / 576 without it, 10 trials won and 13 lost, and no trial runs away: hard seed 499 49.6 → 1.0 cm, seed 3 with `--no-push` 168.6 → 3.1 cm).",
    ),
    (
        "planner.controller.planner.region_scale",
        "Per-state-component lengths `S` of the region about each sample in the cost's `Γ = 2Q + H S² Hᵀ + …` (one per component of the whole state, known part first; 0 for known components). Box planner default: four bin widths per uncertain component, 0 for the tip (choice, measured on seeds 0–11: see `trial/config.rs`).",
    ),
    (
        "planner.controller.planner.sqp",
        "Settings of the SQP solver used for each direct transcription.",
    ),
    (
        "planner.controller.planner.sqp.max_iterations",
        "Maximum number of SQP iterations (one QP step and its trial point each, accepted or not). Box planner default: `30` (choice, measured: on seeds 0–143 of each contingency the same outcomes as `60` with `qp_tolerance = 1e-10`, at 0.73 of the planning time).",
    ),
    (
        "planner.controller.planner.sqp.constraint_tolerance",
        "Largest absolute constraint violation (`|c_j|`, `max(0, g_k)`) that counts as feasible. Default `1e-8`.",
    ),
    (
        "planner.controller.planner.sqp.optimality_tolerance",
        "First-order optimality tolerance: the infinity norm of the gradient of the Lagrangian at a feasible point and the complementarity `|ν_k g_k|`, both relative to `max(1, ‖∇f‖∞)`. Box planner default: `1e-4` (choice, measured: a trial ≈ 2 s instead of ≈ 5 s, fewer wasted re-plans).",
    ),
    (
        "planner.controller.planner.sqp.step_tolerance",
        "A feasible point whose QP step, not limited by the trust region, satisfies `‖Δ‖∞ ≤ step_tolerance · (1 + ‖y‖∞)` is converged if the first-order conditions hold to `√optimality_tolerance`. Default `1e-10`.",
    ),
    (
        "planner.controller.planner.sqp.initial_trust_radius",
        "Initial radius of the infinity-norm trust region. Default `1.0`.",
    ),
    (
        "planner.controller.planner.sqp.min_trust_radius",
        "The solve stops with `SqpStatus::Stalled` when rejected steps shrink the radius below this. Default `1e-10`.",
    ),
    (
        "planner.controller.planner.sqp.max_trust_radius",
        "Largest trust radius. Default `1e4`.",
    ),
    (
        "planner.controller.planner.sqp.initial_penalty",
        "Initial weight `μ` of the ℓ1 constraint penalty in the merit `f + μ (Σ|c_j| + Σ max(0, g_k))`. Default `10.0`.",
    ),
    (
        "planner.controller.planner.sqp.penalty_growth",
        "Factor by which `μ` grows when the steps do not reduce the (linearised) constraint violation enough. Must exceed 1. Default `10.0`.",
    ),
    (
        "planner.controller.planner.sqp.max_penalty",
        "Largest penalty weight. Default `1e9`.",
    ),
    (
        "planner.controller.planner.sqp.acceptance_ratio",
        "A step is accepted when the actual merit reduction is at least this fraction of the reduction the QP model predicts; in `(0, 0.25)`. Default `0.1`.",
    ),
    (
        "planner.controller.planner.sqp.hessian",
        "The quadratic model used in the QP subproblems. Default `HessianApproximation::Auto`.",
    ),
    (
        "planner.controller.planner.sqp.hessian_regularization",
        "Added to the diagonal of the problem's objective Hessian (with `HessianApproximation::Problem`); `0` keeps the model exact. Default `0.0`.",
    ),
    (
        "planner.controller.planner.sqp.second_order_correction",
        "Try a second-order correction step (against the Maratos effect) when a step of a constrained problem is rejected. Default `true`.",
    ),
    (
        "planner.controller.planner.sqp.qp_tolerance",
        "Feasibility and duality-gap tolerance given to Clarabel for each QP (its own default is `1e-8`; tighter, so that the linearised constraints are met well below `constraint_tolerance`). A QP that fails at this tolerance is retried once at `1e-8`; solves Clarabel finishes only to reduced accuracy are counted in `SqpSolution::qp_reduced_accuracy`. Default `1e-10`; box planner default: `1e-8` (choice, measured with `max_iterations`).",
    ),
    (
        "planner.controller.planner.sqp.qp_max_iterations",
        "Maximum interior-point iterations of Clarabel per QP. Default `200`.",
    ),
    (
        "planner.model.smoothing_m",
        "Softening length `L` of edges and contacts (m). Default 0.005 (choice: half the laser's σ and below the 1.2 cm target bins).",
    ),
    (
        "planner.model.ray_noise_std_m",
        "Standard deviation of the planning ray's noise (m). Default 0.01, the laser's (choice).",
    ),
    (
        "planner.model.pushing",
        "Whether the planning dynamics let the paddle push the occluder. Default `true`; `false` is the ablation that shows pushing is what makes the hard contingency work.",
    ),
    (
        "planner.model.target_blocks_tip",
        "Whether the planning dynamics stop the tip at the target's front face. Default `false` (measured: with `true`, plans drive the tip into the face at no cost, and the real paddle, which is not stopped, pushes the target and spoils the belief's frame). With `false` the tip moves exactly as commanded, as the world's kinematic paddle does.",
    ),
    (
        "planner.controller.goal_test",
        "When the controller tests `Θ ≥ ω`: `between_plans` (before each plan, the paper's Algorithm 1: a plan runs to its end even through updates whose belief already has the goal) or `every_update` (also after every filter update: the plan ends after that action, and the run ends if `Θ ≥ ω` still holds). Default `between_plans` (measured 2026-12-17 on seeds 0–143: `every_update` gives hard 90 / 144 against 100, failures of 10 cm or more 3 against 7, a median of 188.5 filter updates against 253.5; easy 143 / 144 either way; stopping once `Θ ≥ 0.5` leaves most of its lost trials 2–7 cm off, where the rest of the plan would have refined the belief and reached the corner).",
    ),
    (
        "planner.controller.replan_horizon",
        "How long a re-plan's horizon is.",
    ),
    (
        "planner.controller.replan_horizon.policy",
        "`fixed`: every plan has `T − 1` actions (paper). `shrinking`: a plan made before the previous one ran out keeps the last full plan's deadline (its `T − 1` actions minus those executed since, at least `min_actions` (≥ 1, a key of this table with `shrinking` only); a full plan once fewer remain). To use it, set `policy = \"shrinking\"` and `min_actions = 5` in this table. Default `fixed` (measured on the 12 + 12 experiment: `shrinking` with `min_actions = 5` gives easy 12/12 at a median of 96 updates, fixed 113.5, but hard 4/12, fixed 10/12).",
    ),
    (
        "planner.controller.divergence",
        "When the executed belief has diverged from the plan's and it is re-planned.",
    ),
    (
        "planner.controller.divergence.test",
        "When a plan is abandoned: `hypothesis_ratio` (the hypothesis bin's probability over the next most probable bin's) or `kl_divergence` (`D_KL` of the executed belief from the planned one, in nats). Default `hypothesis_ratio` (paper's hardware run).",
    ),
    (
        "planner.controller.divergence.threshold",
        "The test's threshold: the ratio below which, or the divergence (nats) above which, the plan is abandoned. Default 0.8 (paper).",
    ),
];

/// Keys that are optional (unset by default, so absent from the printed
/// TOML), printed as commented-out examples in their table.
const OPTIONAL: &[(&str, &str)] = &[
    ("scenario.filter.beam.hit_sigma_m", "0.01"),
    ("scenario.filter.beam.max_range_m", "1.0"),
    ("scenario.filter.nominal_width_m", "0.185"),
    ("scenario.filter.nominal_depth_m", "0.15"),
];

/// The comment of the interval and grid-axis keys, which mean the same in
/// every table.
fn generic_doc(key: &str) -> Option<&'static str> {
    match key.rsplit('.').next()? {
        "min" => Some("Lower bound (the unit of the table)."),
        "max" => Some("Upper bound (the unit of the table), not below `min`."),
        "bins" => Some("Number of equal cells over `[min, max]`."),
        _ => None,
    }
}

/// The comment of the dotted key or table `key`, if documented.
pub fn config_doc(key: &str) -> Option<&'static str> {
    DOCS.iter()
        .find(|(k, _)| *k == key)
        .map(|(_, d)| *d)
        .or_else(|| generic_doc(key))
}

/// Appends `text` as `#` comment lines of at most ~78 columns.
fn comment(out: &mut String, text: &str) {
    let mut line = String::from("#");
    for word in text.split_whitespace() {
        if line.len() > 1 && line.chars().count() + 1 + word.chars().count() > 78 {
            out.push_str(&line);
            out.push('\n');
            line = String::from("#");
        }
        line.push(' ');
        line.push_str(word);
    }
    out.push_str(&line);
    out.push('\n');
}

/// The header path of a TOML line `[a.b]`, if it is one.
fn header(line: &str) -> Option<&str> {
    let t = line.trim();
    t.strip_prefix('[')?.strip_suffix(']')
}

/// The key of a TOML line `key = value`, if it is one.
fn key_of(line: &str) -> Option<&str> {
    let (k, _) = line.split_once('=')?;
    let k = k.trim();
    (!k.is_empty() && !k.starts_with('#')).then_some(k)
}

/// Every table and key the configuration prints, as dotted paths, in
/// order (parent tables that have no key of their own included).
pub fn config_keys(toml_text: &str) -> Vec<String> {
    let mut keys: Vec<String> = Vec::new();
    let mut table = String::new();
    for line in toml_text.lines() {
        if let Some(h) = header(line) {
            let parts: Vec<&str> = h.split('.').collect();
            for n in 1..=parts.len() {
                let t = parts[..n].join(".");
                if !keys.contains(&t) {
                    keys.push(t);
                }
            }
            table = h.to_string();
        } else if let Some(k) = key_of(line) {
            keys.push(if table.is_empty() {
                k.to_string()
            } else {
                format!("{table}.{k}")
            });
        }
    }
    keys
}

/// `config` as TOML with a comment above every table and key: the text
/// `slag config` prints. It reads back as `config`.
pub fn commented_toml(config: &TrialConfig) -> Result<String, SimError> {
    let plain = config.to_toml_string()?;
    let mut out = String::new();
    comment(
        &mut out,
        "slag trial configuration. Every key is optional: a file need only \
         hold the keys it changes, and the rest keep the defaults shown here. \
         Read back with `slag trial --config FILE`; an unknown key is an error \
         that names it. Units are SI (m, rad, s); sources of defaults are marked \
         (paper), (choice) or measured.",
    );
    let mut table = String::new();
    let mut documented: Vec<String> = Vec::new();
    let flush_optional = |out: &mut String, table: &str| {
        for (key, example) in OPTIONAL {
            if let Some((t, k)) = key.rsplit_once('.')
                && t == table
            {
                if let Some(doc) = config_doc(key) {
                    comment(out, doc);
                }
                out.push_str(&format!("# {k} = {example}\n"));
            }
        }
    };
    for line in plain.lines() {
        if let Some(h) = header(line) {
            flush_optional(&mut out, &table);
            let parts: Vec<&str> = h.split('.').collect();
            for n in 1..parts.len() {
                let parent = parts[..n].join(".");
                if !documented.contains(&parent) {
                    if let Some(doc) = config_doc(&parent) {
                        out.push('\n');
                        comment(&mut out, &format!("[{parent}]: {doc}"));
                    }
                    documented.push(parent);
                }
            }
            out.push('\n');
            if let Some(doc) = config_doc(h) {
                comment(&mut out, doc);
            }
            documented.push(h.to_string());
            table = h.to_string();
            out.push_str(line.trim());
            out.push('\n');
        } else if let Some(k) = key_of(line) {
            let path = if table.is_empty() {
                k.to_string()
            } else {
                format!("{table}.{k}")
            };
            if let Some(doc) = config_doc(&path) {
                comment(&mut out, doc);
            }
            out.push_str(line);
            out.push('\n');
        } else if !line.trim().is_empty() {
            out.push_str(line);
            out.push('\n');
        }
    }
    flush_optional(&mut out, &table);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn default_toml() -> String {
        TrialConfig::default()
            .to_toml_string()
            .unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn every_default_key_and_table_has_a_comment() {
        let missing: Vec<String> = config_keys(&default_toml())
            .into_iter()
            .filter(|k| config_doc(k).is_none())
            .collect();
        assert!(missing.is_empty(), "undocumented keys: {missing:?}");
    }

    #[test]
    fn every_comment_names_a_real_key() {
        let keys = config_keys(&default_toml());
        let optional: Vec<&str> = OPTIONAL.iter().map(|(k, _)| *k).collect();
        let stale: Vec<&str> = DOCS
            .iter()
            .map(|(k, _)| *k)
            .filter(|k| !keys.iter().any(|x| x == k) && !optional.contains(k))
            .collect();
        assert!(
            stale.is_empty(),
            "documented but not in the configuration: {stale:?}"
        );
    }

    #[test]
    fn optional_examples_are_valid_settings() {
        // Uncommenting every optional example gives a valid configuration.
        let mut tables: std::collections::BTreeMap<&str, String> = Default::default();
        for (key, example) in OPTIONAL {
            let Some((table, k)) = key.rsplit_once('.') else {
                panic!("{key} has no table");
            };
            tables
                .entry(table)
                .or_default()
                .push_str(&format!("{k} = {example}\n"));
        }
        let text: String = tables
            .iter()
            .map(|(t, body)| format!("[{t}]\n{body}"))
            .collect();
        TrialConfig::from_toml_str(&text).unwrap_or_else(|e| panic!("{e}"));
    }

    #[test]
    fn commented_toml_reads_back_as_the_configuration() {
        let config = TrialConfig::default();
        let text = commented_toml(&config).unwrap_or_else(|e| panic!("{e}"));
        let back = TrialConfig::from_toml_str(&text).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back, config);
        // Every key line is directly under a comment line.
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            if key_of(line).is_some() || header(line).is_some() {
                assert!(
                    i > 0 && lines[i - 1].starts_with('#'),
                    "no comment above `{line}`"
                );
            }
        }
        // Tiny floats are written in exponent form (the `toml` crate alone
        // writes 1e-250 as 250 digits), and still read back exactly.
        assert!(text.contains("\nskip_below = 1e-250\n"), "{text}");
        assert!(
            lines.iter().all(|l| l.starts_with('#') || l.len() < 120),
            "a long value line"
        );
    }
}
