//! The robot's check that the target is still on the line its belief is
//! expressed on, and the settings of re-localising when it is not.
//!
//! The tracking model holds the target fixed on the front line fitted at
//! the start. When the belief is confidently wrong about the target's
//! corner (a pressed pair read as one face), the paddle pushes "the
//! occluder" next to the believed corner and moves the target instead;
//! the belief then follows scans its model cannot explain. The robot can
//! see this in its own scans: right of the corner it believes in, the
//! target's face must be on the line, and there the rays read well behind
//! it.
//!
//! [`TargetMotion`] takes the rays whose crossing with the line lies in
//! `(s + 1 cm, s + 11 cm)`, `s` the belief's MAP corner after the scan
//! (inside the narrowest admissible target), and reports the target
//! moved when, on `consecutive_scans` scans in a row, at least
//! `min_rays` such rays exist and a fraction `fraction` of them read more
//! than `behind_m` beyond the line. It then refits the target's face
//! (RANSAC refined from the line through those hits, or from the old
//! line's direction through the tip) and accepts the new line only if it
//! faces the laser (within 60°) and fewer than two hits right of the
//! refitted face lie on the old line: a face still there is the target,
//! and what moved was the occluder (the belief's corner was left of the
//! true one).
//!
//! That window misses the commonest way a target moves: a belief whose
//! corner is right of the true one has the paddle push "the occluder" at
//! the target's left end, and the target turns about its right corner,
//! which stays on the line. During the push the window is out of the
//! laser's view, and afterwards the belief's corner has run right, to
//! beyond the target. So a second check, the turn check, watches where
//! the target's face must be whatever the belief: the narrowest target's
//! width left of the face's right end (placed on the scan the check
//! starts from; the occluder stands left of the target). When on
//! `consecutive_scans` scans in a row at least `min_rays` (and 3) rays
//! cross the line there and their hits fit a line whose slope against the
//! old one exceeds `tan(max_turn_rad)` and 2.5 of its standard errors, the
//! target has turned; the refit starts from those hits, and is accepted
//! as above.

use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};

use crate::config::ScenarioConfig;
use crate::error::SimError;
use crate::laser::{Laser, Scan};
use crate::robot::{FrontLine, refit_front_face};

/// Re-localisation after the target is seen to have moved
/// (`[planner.relocalise]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RelocaliseConfig {
    /// Re-localisations allowed per trial; 0 never checks (the paper's
    /// robot). Default `2` (measured with the other defaults: hard seeds
    /// 0–287 171 / 288 against 167 / 288 with 0, failures of 10 cm or more
    /// 36 against 39, no trial lost; on seeds 144–287, which chose
    /// nothing, 72 against 71; easy seeds 0–143 and both contingencies'
    /// seeds 0–11 unchanged, as it never fired there).
    pub max_relocalisations: usize,
    /// How far beyond the line a reading counts as "the face is not there"
    /// (m). Default `0.03` (choice: 3 σ of the laser).
    pub behind_m: f64,
    /// The fraction of the checked rays that must read beyond. Default
    /// `0.6` (choice).
    pub fraction: f64,
    /// The fewest rays checked for a scan to count. Default `4` (choice).
    pub min_rays: usize,
    /// Scans in a row that must show it. Default `3` (choice).
    pub consecutive_scans: usize,
    /// The turn check: how far the target's face near its right end may
    /// turn from the line before the target counts as moved (rad; see the
    /// module documentation), in `(0, π/2)`; `inf` turns the check off.
    /// Default `0.15` (choice: the failed hard trials whose target moved
    /// unseen had it turned 0.22 rad in the median, the successes with a
    /// moved target 0.08; measured first on the seeds that chose no
    /// default: hard seeds 432–575 117 / 144 against 109 / 144 with `inf`,
    /// 10 trials won and 2 lost, failures of 10 cm or more 6 against 15;
    /// 576–719 123 against 115, 9 won and 1 lost; then seeds 0–431 349
    /// against 331, 20 won and 2 lost: over 0–719 589 / 720 against 555,
    /// failures of 10 cm or more 25 against 60; easy seeds 0–143 144 / 144
    /// against 143 / 144; the paper's seeds the same trials).
    pub max_turn_rad: f64,
    /// How the turn check fits its hits: `free` (a line of any offset) or
    /// `pivot` (a line through the face's right end, about which a target
    /// pushed at its left end turns). Default `free` (measured: `pivot`
    /// sees most of the turned targets `free` misses, 3 such failures
    /// against 9 on hard seeds 432–719 and 6 against 10 on 1008–1295, but
    /// re-localises more often, and those runs lose other trials: 254 /
    /// 288 against 251 on 432–719, 16 won and 13 lost, and on the fresh
    /// seeds 1008–1295 243 against 252, 9 won and 18 lost).
    pub turn_fit: TurnFit,
}

/// The turn check's fit of the hits near the target's right end
/// (`planner.relocalise.turn_fit`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TurnFit {
    /// Depth against position along the line, slope and offset free.
    Free,
    /// Through the face's right end on the line: the slope alone.
    Pivot,
}

impl Default for RelocaliseConfig {
    fn default() -> Self {
        Self {
            max_relocalisations: 2,
            behind_m: 0.03,
            fraction: 0.6,
            min_rays: 4,
            consecutive_scans: 3,
            max_turn_rad: 0.15,
            turn_fit: TurnFit::Free,
        }
    }
}

impl RelocaliseConfig {
    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), SimError> {
        let field = |f: &str| format!("planner.relocalise.{f}");
        if !(self.behind_m.is_finite() && self.behind_m > 0.0) {
            return Err(SimError::invalid_config(
                field("behind_m"),
                format!("must be a positive distance, got {}", self.behind_m),
            ));
        }
        if !(self.fraction > 0.0 && self.fraction <= 1.0) {
            return Err(SimError::invalid_config(
                field("fraction"),
                format!("must lie in (0, 1], got {}", self.fraction),
            ));
        }
        if self.min_rays == 0 {
            return Err(SimError::invalid_config(
                field("min_rays"),
                "must be at least 1",
            ));
        }
        if self.consecutive_scans == 0 {
            return Err(SimError::invalid_config(
                field("consecutive_scans"),
                "must be at least 1",
            ));
        }
        let turn = self.max_turn_rad;
        if !(turn > 0.0 && (turn < std::f64::consts::FRAC_PI_2 || turn == f64::INFINITY)) {
            return Err(SimError::invalid_config(
                field("max_turn_rad"),
                format!("must lie in (0, π/2), or be inf (no turn check), got {turn}"),
            ));
        }
        Ok(())
    }
}

/// The checked window along the line from the believed corner (m): 1 cm
/// in, to 1 cm short of the narrowest box (`geometry.box_width_m.min`).
const WINDOW_IN_M: f64 = 0.01;
/// Hits on the old line right of a refitted face that keep the old line.
const OLD_LINE_HITS: usize = 2;

/// The turn check's slope must exceed this many of its standard errors
/// (from the laser's σ) on each of `consecutive_scans` scans, so that the
/// noise of a few rays does not turn a face: 1 % of still scans pass at
/// 2.5, three in a row 1e-6.
const TURN_STANDARD_ERRORS: f64 = 2.5;

/// The largest angle from the world `x` axis of a refitted front face
/// (rad): beyond 60° the laser, looking along `+y`, would not see it as a
/// face.
const MAX_FACE_ANGLE_RAD: f64 = std::f64::consts::FRAC_PI_3;

/// The check (see the module documentation).
#[derive(Clone, Debug)]
pub(crate) struct TargetMotion {
    scenario: ScenarioConfig,
    angles: Vec<f64>,
    /// The refitted face once the target has been seen moved.
    moved_to: Option<FrontLine>,
    line: FrontLine,
    e1: Vector2<f64>,
    e2: Vector2<f64>,
    /// Ray directions in the laser frame (a pure translation of the world).
    dirs: Vec<Vector2<f64>>,
    mount_m: f64,
    max_range_m: f64,
    window_m: f64,
    config: RelocaliseConfig,
    run: usize,
    /// The last scan's hits beyond the line in the window (world).
    behind: Vec<Point2<f64>>,
    /// Where the target's face ends on the right, along the line (m), as
    /// the scan the check started from saw it (`None`: no hit on the line).
    right_end: Option<f64>,
    /// Scans in a row whose face near the right end turned.
    turn_run: usize,
    /// The last such scan's hits near the right end (world).
    turned: Vec<Point2<f64>>,
    /// The laser's noise σ (m).
    sigma_m: f64,
}

impl TargetMotion {
    /// The check of the target on `line`, with the laser's ray angles
    /// `angles`; `scan`, taken with the tip at `tip`, places the right end
    /// of the target's face (the farthest hit along the line within the
    /// RANSAC inlier band; the occluder stands left of the target).
    pub fn new(
        line: FrontLine,
        angles: &[f64],
        scenario: &ScenarioConfig,
        config: RelocaliseConfig,
        (scan, tip): (&[f64], [f64; 2]),
    ) -> Self {
        let mount_m = scenario.laser.mount_offset_m;
        let max_range_m = scenario.filter.max_range_m(scenario);
        let min_width_m = scenario.geometry.box_width_m.min;
        let laser = Point2::new(tip[0], tip[1] - mount_m);
        let band = scenario.filter.ransac.inlier_threshold_m;
        let right_end = angles
            .iter()
            .zip(scan)
            .filter(|(_, z)| **z < max_range_m)
            .map(|(a, z)| laser + *z * Laser::direction(*a))
            .filter(|p| ((p - line.origin).dot(&line.normal())).abs() < band)
            .map(|p| (p - line.origin).dot(&line.along()))
            .fold(None, |m: Option<f64>, c| Some(m.map_or(c, |m| m.max(c))));
        Self {
            right_end,
            turn_run: 0,
            turned: Vec::new(),
            sigma_m: scenario.laser.noise_sigma_m,
            scenario: scenario.clone(),
            angles: angles.to_vec(),
            moved_to: None,
            line,
            e1: line.along(),
            e2: line.normal(),
            dirs: angles.iter().map(|a| Laser::direction(*a)).collect(),
            mount_m,
            max_range_m,
            window_m: min_width_m - WINDOW_IN_M,
            config,
            run: 0,
            behind: Vec::new(),
        }
    }

    /// Takes one scan from the tip `tip` with the belief's MAP `s` after
    /// it; `true` once the target has been seen off its line.
    pub fn observe(&mut self, tip: [f64; 2], map_s: f64, scan: &[f64]) -> bool {
        let tip = Point2::new(tip[0], tip[1]);
        let s_ref = map_s;
        let laser = tip - Vector2::new(0.0, self.mount_m);
        let from_line = (laser - self.line.origin).dot(&self.e2);
        let mut checked = 0usize;
        self.behind.clear();
        for (d, &z) in self.dirs.iter().zip(scan) {
            let Some((t, c)) = self.crossing(laser, from_line, d) else {
                continue;
            };
            if !(c > s_ref + WINDOW_IN_M && c < s_ref + self.window_m) {
                continue;
            }
            checked += 1;
            if z - t > self.config.behind_m && z < self.max_range_m {
                self.behind.push(laser + z * d);
            }
        }
        let seen = checked >= self.config.min_rays
            && self.behind.len() as f64 >= self.config.fraction * checked as f64;
        self.run = if seen { self.run + 1 } else { 0 };
        if self.moved_to.is_none() && self.run >= self.config.consecutive_scans {
            self.moved_to = self.refit(tip, laser, scan);
        }
        let turned = self.turned_near_right_end(laser, scan);
        self.turn_run = if turned { self.turn_run + 1 } else { 0 };
        if self.moved_to.is_none() && self.turn_run >= self.config.consecutive_scans {
            // The refit starts from the turned face's hits.
            self.behind = std::mem::take(&mut self.turned);
            self.moved_to = self.refit(tip, laser, scan);
        }
        self.moved_to.is_some()
    }

    /// The turn check on one scan from `laser`: the hits whose rays cross
    /// the line within the narrowest target's width left of the face's
    /// right end (always the target's face, the occluder being left of
    /// it), kept in `self.turned`; `true` when at least `min_rays` (and
    /// 3) of them fit a line (depth behind the line against position along it)
    /// whose slope exceeds `tan(max_turn_rad)` and
    /// [`TURN_STANDARD_ERRORS`] of its standard errors. Pushed at its left
    /// end, a target turns about its right corner, which stays on the
    /// line: the window the first check watches, right of the belief's
    /// corner, is then out of view or beyond the target.
    fn turned_near_right_end(&mut self, laser: Point2<f64>, scan: &[f64]) -> bool {
        self.turned.clear();
        let Some(right) = self.right_end else {
            return false;
        };
        if !self.config.max_turn_rad.is_finite() {
            return false;
        }
        let from_line = (laser - self.line.origin).dot(&self.e2);
        for (d, &z) in self.dirs.iter().zip(scan) {
            if z >= self.max_range_m {
                continue;
            }
            if let Some((_, c)) = self.crossing(laser, from_line, d)
                && c > right - self.window_m
                && c < right - WINDOW_IN_M
            {
                self.turned.push(laser + z * d);
            }
        }
        let n = self.turned.len();
        if n < self.config.min_rays.max(3) {
            return false;
        }
        let coords: Vec<(f64, f64)> = self
            .turned
            .iter()
            .map(|p| {
                let v = p - self.line.origin;
                (v.dot(&self.e1), v.dot(&self.e2))
            })
            .collect();
        let (mean_c, mean_h) = match self.config.turn_fit {
            TurnFit::Free => (
                coords.iter().map(|c| c.0).sum::<f64>() / n as f64,
                coords.iter().map(|c| c.1).sum::<f64>() / n as f64,
            ),
            // The line through the right end, on the old line.
            TurnFit::Pivot => (right, 0.0),
        };
        let sxx: f64 = coords.iter().map(|c| (c.0 - mean_c).powi(2)).sum();
        let sxy: f64 = coords.iter().map(|c| (c.0 - mean_c) * (c.1 - mean_h)).sum();
        if sxx.is_nan() || sxx <= 0.0 {
            return false;
        }
        let slope = sxy / sxx;
        let standard_error = self.sigma_m / sxx.sqrt();
        slope.abs() > self.config.max_turn_rad.tan()
            && slope.abs() > TURN_STANDARD_ERRORS * standard_error
    }

    /// Where the ray from `laser` (`from_line` in front of the line, along
    /// its normal) along `d` crosses the line: its range `t` and the
    /// crossing's coordinate along the line; `None` for a ray that does not
    /// reach it.
    fn crossing(&self, laser: Point2<f64>, from_line: f64, d: &Vector2<f64>) -> Option<(f64, f64)> {
        let den = d.dot(&self.e2);
        if den <= 1e-6 {
            return None;
        }
        let t = -from_line / den;
        (t > 0.0).then(|| (t, (laser + t * d - self.line.origin).dot(&self.e1)))
    }

    /// The target's face where it has gone, once [`TargetMotion::observe`]
    /// has reported it.
    pub fn moved_to(&self) -> Option<FrontLine> {
        self.moved_to
    }

    /// The refitted face (see the module documentation), `None` when no
    /// admissible face is found or the old line still holds a face right
    /// of it.
    fn refit(&self, tip: Point2<f64>, laser: Point2<f64>, scan: &[f64]) -> Option<FrontLine> {
        let facing = |l: &FrontLine| l.angle_rad.abs() <= MAX_FACE_ANGLE_RAD;
        let full = Scan {
            ranges: scan.to_vec(),
            angles: self.angles.clone(),
        };
        let at_tip = FrontLine {
            origin: tip,
            angle_rad: self.line.angle_rad,
        };
        let fit = self
            .moved_face()
            .filter(facing)
            .into_iter()
            .chain([at_tip])
            .filter_map(|seed| refit_front_face(&full, &laser, &seed, &self.scenario).ok())
            .find(|fit| facing(&fit.line))?;
        // Rays right of the face (a smaller angle points further right)
        // that hit the old line: the target is still there.
        let first = *fit.inliers.first()?;
        let band = self.scenario.filter.ransac.inlier_threshold_m;
        let on_old_line = (0..first)
            .filter(|&r| {
                let (Some(&z), Some(d)) = (scan.get(r), self.dirs.get(r)) else {
                    return false;
                };
                z < self.max_range_m
                    && ((laser + z * d) - self.line.origin).dot(&self.e2).abs() < band
            })
            .count();
        (on_old_line < OLD_LINE_HITS).then_some(fit.line)
    }

    /// The line through the last scan's hits behind the line in the
    /// window (where the target's face has gone), by total least squares:
    /// the seed from which the trial refits the target's face. `None` with
    /// fewer than two such hits or when they do not span a direction.
    pub fn moved_face(&self) -> Option<FrontLine> {
        let n = self.behind.len();
        if n < 2 {
            return None;
        }
        let mean = self
            .behind
            .iter()
            .fold(Vector2::zeros(), |acc, p| acc + p.coords)
            / n as f64;
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for p in &self.behind {
            let d = p.coords - mean;
            sxx += d.x * d.x;
            sxy += d.x * d.y;
            syy += d.y * d.y;
        }
        if sxx + syy <= 0.0 {
            return None;
        }
        // The principal direction, oriented to the target's right (x ≥ 0).
        let mut angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        if angle.cos() < 0.0 {
            angle += std::f64::consts::PI;
        }
        angle = angle.sin().atan2(angle.cos());
        angle.is_finite().then(|| FrontLine {
            origin: Point2::from(mean),
            angle_rad: angle,
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    const MOUNT: f64 = 0.10;

    /// The ranges of a fan from `laser` against the horizontal segments
    /// `(x_from, x_to, y)` (nearest hit), `max` where none is hit.
    fn scan(laser: Point2<f64>, angles: &[f64], faces: &[(f64, f64, f64)], max: f64) -> Vec<f64> {
        angles
            .iter()
            .map(|a| {
                let d = Laser::direction(*a);
                faces
                    .iter()
                    .filter_map(|&(x0, x1, y)| {
                        let t = (y - laser.y) / d.y;
                        let x = laser.x + t * d.x;
                        (t > 0.0 && x >= x0 && x <= x1).then_some(t)
                    })
                    .fold(max, f64::min)
            })
            .collect()
    }

    fn angles() -> Vec<f64> {
        let half = std::f64::consts::FRAC_PI_6;
        (0..60)
            .map(|i| -half + 2.0 * half * i as f64 / 59.0)
            .collect()
    }

    fn check() -> TargetMotion {
        check_fitting(TurnFit::Free)
    }

    fn check_fitting(turn_fit: TurnFit) -> TargetMotion {
        let line = FrontLine {
            origin: Point2::new(0.0, 0.35),
            angle_rad: 0.0,
        };
        // The start: the target's face from 0 to 0.2 m on the line, seen
        // from 30 cm in front of its middle.
        let tip = [0.1, 0.05];
        let start = scan(
            Point2::new(tip[0], tip[1] - MOUNT),
            &angles(),
            &[(0.0, 0.2, 0.35)],
            1.0,
        );
        TargetMotion::new(
            line,
            &angles(),
            &ScenarioConfig::default(),
            RelocaliseConfig {
                max_relocalisations: 1,
                turn_fit,
                ..RelocaliseConfig::default()
            },
            (&start, tip),
        )
    }

    /// The tip at the line just left of the believed corner `s = 0`: the
    /// target's face from 0 to 0.2 m on the line, the occluder pushed 5 cm
    /// back left of it. Kept on the line, the target is never reported;
    /// pushed 6 cm back, it is on the third scan, and the refit seed lies
    /// on its face.
    #[test]
    fn a_target_pushed_off_its_line_is_reported_and_a_pushed_occluder_is_not() {
        let tip = [-0.02, 0.35];
        let laser = Point2::new(tip[0], tip[1] - MOUNT);
        let occluder = (-0.2, -0.005, 0.40);
        let mut still = check();
        let in_place = scan(laser, &angles(), &[occluder, (0.0, 0.2, 0.35)], 1.0);
        for _ in 0..10 {
            assert!(!still.observe(tip, 0.0, &in_place));
        }
        let mut moved = check();
        let pushed = scan(laser, &angles(), &[occluder, (0.0, 0.2, 0.41)], 1.0);
        assert!(!moved.observe(tip, 0.0, &pushed));
        assert!(!moved.observe(tip, 0.0, &pushed));
        assert!(moved.observe(tip, 0.0, &pushed));
        let face = moved.moved_face().unwrap();
        assert!((face.origin.y - 0.41).abs() < 1e-9, "{face:?}");
        assert!(face.angle_rad.abs() < 1e-9, "{face:?}");
        // Once reported, it stays reported (the run stops there).
        assert!(moved.observe(tip, 0.0, &in_place));
    }

    /// The belief's corner 10 cm left of the true one: the occluder the
    /// paddle pushed 5 cm back lies where the belief puts the target's
    /// face, but the scan sees the target's face still on the line right
    /// of it, so the line is kept.
    #[test]
    fn a_face_still_on_the_line_right_of_the_moved_one_keeps_the_line() {
        let tip = [-0.05, 0.33];
        let laser = Point2::new(tip[0], tip[1] - MOUNT);
        let z = scan(
            laser,
            &angles(),
            &[(-0.3, -0.005, 0.40), (0.0, 0.2, 0.35)],
            1.0,
        );
        let mut check = check();
        for _ in 0..10 {
            assert!(!check.observe(tip, -0.1, &z));
        }
        // The window did see the face gone: only the refit's check kept
        // the line.
        assert!(check.run >= 3 && check.moved_face().is_some());
    }

    /// The ranges of a fan from `laser` against segments `(a, b)` (nearest
    /// hit), `max` where none is hit.
    fn scan_segments(
        laser: Point2<f64>,
        angles: &[f64],
        segments: &[(Point2<f64>, Point2<f64>)],
        max: f64,
    ) -> Vec<f64> {
        angles
            .iter()
            .map(|a| {
                let d = Laser::direction(*a);
                segments
                    .iter()
                    .filter_map(|(p, q)| {
                        // laser + t d = p + u (q − p), 0 ≤ u ≤ 1, t > 0.
                        let e = q - p;
                        let den = d.x * (-e.y) - d.y * (-e.x);
                        if den.abs() < 1e-12 {
                            return None;
                        }
                        let w = p - laser;
                        let t = (w.x * (-e.y) - w.y * (-e.x)) / den;
                        let u = (d.x * w.y - d.y * w.x) / den;
                        (t > 0.0 && (0.0..=1.0).contains(&u)).then_some(t)
                    })
                    .fold(max, f64::min)
            })
            .collect()
    }

    /// The target's face (20 cm wide, its right corner at `(0.2, 0.35)`)
    /// turned by `turn` about that corner, its left end pushed back.
    fn turned_face(turn: f64) -> (Point2<f64>, Point2<f64>) {
        let right = Point2::new(0.2, 0.35);
        (right + 0.2 * Vector2::new(-turn.cos(), turn.sin()), right)
    }

    /// Pushed at its left end, the target turns about its right corner:
    /// with the belief's corner 10 cm right of the true one (its window
    /// then beyond the turned face's moved part), the first check sees
    /// nothing, and the turn check reports a 0.25 rad turn on the third
    /// scan, with the refit on the turned face. A face turned 0.05 rad,
    /// or on the line under the laser's noise, is never reported.
    #[test]
    fn a_target_turned_about_its_right_corner_is_reported() {
        let tip = [0.05, 0.2];
        let laser = Point2::new(tip[0], tip[1] - MOUNT);
        let mut turned = check();
        assert!(turned.right_end.is_some_and(|r| (r - 0.2).abs() < 0.01));
        let z = scan_segments(laser, &angles(), &[turned_face(0.25)], 1.0);
        assert!(!turned.observe(tip, 0.1, &z));
        assert!(!turned.observe(tip, 0.1, &z));
        assert!(turned.observe(tip, 0.1, &z));
        assert_eq!(turned.run, 0, "the first check saw it");
        let refit = turned.moved_to().unwrap();
        assert!((refit.angle_rad + 0.25).abs() < 0.02, "{refit:?}");

        let mut slight = check();
        let z = scan_segments(laser, &angles(), &[turned_face(0.05)], 1.0);
        for _ in 0..10 {
            assert!(!slight.observe(tip, 0.1, &z));
        }

        let mut still = check();
        let clean = scan_segments(laser, &angles(), &[turned_face(0.0)], 1.0);
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(7);
        let noise = rand_distr::Normal::new(0.0, 0.01).unwrap();
        for _ in 0..500 {
            let z: Vec<f64> = clean
                .iter()
                .map(|z| z + rand_distr::Distribution::sample(&noise, &mut rng))
                .collect();
            assert!(!still.observe(tip, 0.0, &z));
        }
    }

    /// After a deep push the laser is a few centimetres in front of the
    /// line and sees only the left end of the turn check's window: its
    /// 2.5 cm of a face turned 0.3 rad about the right corner fit a free
    /// line too loosely (standard error ~0.3) to report, while a line
    /// through the right end, 8.5–11 cm away, has the slope to ~0.02 and
    /// reports it on the third scan, also under the laser's noise. With
    /// the face still on the line, under noise, the pivot fit reports
    /// nothing in 500 scans.
    #[test]
    fn the_pivot_fit_sees_a_turn_from_close_that_the_free_fit_cannot() {
        let tip = [0.08, 0.385];
        let laser = Point2::new(tip[0], tip[1] - MOUNT);
        let z = scan_segments(laser, &angles(), &[turned_face(0.3)], 1.0);
        let mut free = check_fitting(TurnFit::Free);
        for _ in 0..10 {
            assert!(!free.observe(tip, 0.1, &z));
        }
        let mut pivot = check_fitting(TurnFit::Pivot);
        assert!(!pivot.observe(tip, 0.1, &z));
        assert!(!pivot.observe(tip, 0.1, &z));
        assert!(pivot.observe(tip, 0.1, &z));
        let refit = pivot.moved_to().unwrap();
        assert!((refit.angle_rad + 0.3).abs() < 0.05, "{refit:?}");

        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(11);
        let noise = rand_distr::Normal::new(0.0, 0.01).unwrap();
        let mut noisy = |clean: &[f64]| -> Vec<f64> {
            clean
                .iter()
                .map(|z| z + rand_distr::Distribution::sample(&noise, &mut rng))
                .collect()
        };
        let mut pivot = check_fitting(TurnFit::Pivot);
        let seen = (0..10).position(|_| pivot.observe(tip, 0.1, &noisy(&z)));
        assert!(
            seen.is_some_and(|k| k <= 4),
            "reported after {seen:?} scans"
        );

        let still = scan_segments(laser, &angles(), &[turned_face(0.0)], 1.0);
        let mut pivot = check_fitting(TurnFit::Pivot);
        for _ in 0..500 {
            assert!(!pivot.observe(tip, 0.0, &noisy(&still)));
        }
    }

    #[test]
    fn bad_settings_name_the_field() {
        let bad = RelocaliseConfig {
            fraction: 0.0,
            ..RelocaliseConfig::default()
        };
        assert_eq!(
            bad.validate().unwrap_err().field(),
            Some("planner.relocalise.fraction")
        );
        let bad = RelocaliseConfig {
            behind_m: f64::NAN,
            ..RelocaliseConfig::default()
        };
        assert_eq!(
            bad.validate().unwrap_err().field(),
            Some("planner.relocalise.behind_m")
        );
        for turn in [0.0, 1.6, f64::NAN] {
            let bad = RelocaliseConfig {
                max_turn_rad: turn,
                ..RelocaliseConfig::default()
            };
            assert_eq!(
                bad.validate().unwrap_err().field(),
                Some("planner.relocalise.max_turn_rad"),
                "{turn}"
            );
        }
        let off = RelocaliseConfig {
            max_turn_rad: f64::INFINITY,
            ..RelocaliseConfig::default()
        };
        assert!(off.validate().is_ok());
    }
}
