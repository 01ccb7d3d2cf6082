//! The robot's initial perception (paper): RANSAC on the first scan fits
//! the target's front-face line, its depth and orientation, which fixes the
//! frame of the uncertain state ([`FrontLine`]).
//!
//! **Method.** The scan's hits (readings below the maximum range) become
//! world points. Sequential RANSAC extracts up to `filter.ransac.max_lines`
//! lines: each round draws `iterations` point pairs (seeded, deterministic)
//! and scores a pair's line by its largest *contiguous* run of inliers in
//! ray order (inliers within `inlier_threshold_m`, runs broken by more than
//! `max_gap_rays` non-inliers): a face is a contiguous run of rays, so two
//! faces that happen to be collinear but are separated by a gap are not
//! merged. The best run is refitted by total least squares (principal axis
//! of its points), its inliers re-collected and refitted twice, and removed
//! before the next round.
//!
//! **Which line is the target's** (the rule): among the extracted lines
//! whose direction lies in the configured target orientations
//! (`easy.target.angle_rad` ∪ `hard.target.angle_rad`, widened by
//! `angle_margin_rad`; side faces, turned by ~90°, are excluded) and whose
//! normal points away from the laser, the **rightmost** one, the one with
//! the smallest mean ray index (rays are ordered right to left). The
//! occluder always stands to the target's left, so in the easy case the
//! target's face is the right one of the two front faces; in the hard case
//! both front faces are one line, which is the target's line.
//!
//! [`FrontLine::origin`] is the projection of
//! `geometry.nominal_target_corner_m` onto the fitted line, so `s = 0`
//! means "nominal".

use nalgebra::{Point2, Vector2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::FrontLine;
use crate::SimError;
use crate::config::{RansacConfig, ScenarioConfig};
use crate::laser::{Laser, Scan};

/// The mean of scans taken from one pose (the robot before it moves): per
/// ray, the mean of the readings if every one is a hit (below the maximum
/// range), else the maximum range. Averaging `N` scans divides the range
/// noise, and so the fit's errors, by `√N`. Errors
/// ([`SimError::InvalidScene`]) if `scans` is empty or the scans differ in
/// their rays.
pub fn average_scans(scans: &[Scan], config: &ScenarioConfig) -> Result<Scan, SimError> {
    let Some(first) = scans.first() else {
        return Err(SimError::InvalidScene {
            reason: "no scan to average".into(),
        });
    };
    if scans
        .iter()
        .any(|s| s.angles != first.angles || s.ranges.len() != first.ranges.len())
    {
        return Err(SimError::InvalidScene {
            reason: "the scans to average have different rays".into(),
        });
    }
    let max = config.filter.max_range_m(config);
    let n = scans.len() as f64;
    let ranges = (0..first.ranges.len())
        .map(|i| {
            let hits = scans.iter().map(|s| s.ranges[i]).filter(|r| *r < max);
            let (count, sum) = hits.fold((0usize, 0.0), |(c, t), r| (c + 1, t + r));
            if count == scans.len() { sum / n } else { max }
        })
        .collect();
    Ok(Scan {
        ranges,
        angles: first.angles.clone(),
    })
}

/// The fitted front face: the line and what supports it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrontFaceFit {
    /// The target's front-face line, its origin the projection of the
    /// nominal target corner.
    pub line: FrontLine,
    /// Indices of the rays whose hits support the line (ascending).
    pub inliers: Vec<usize>,
    /// Root-mean-square distance of those hits from the line (m).
    pub rms_m: f64,
}

/// Fits the target's front-face line on `scan`, taken from `laser_origin`
/// (see the module documentation for the rule that picks the target's
/// face). Errors ([`SimError::NoFrontFace`]) when no admissible face has
/// `filter.ransac.min_inliers` supporting rays.
pub fn fit_front_face(
    scan: &Scan,
    laser_origin: &Point2<f64>,
    config: &ScenarioConfig,
) -> Result<FrontFaceFit, SimError> {
    let points = hit_points(scan, laser_origin, config)?;
    let ransac = &config.filter.ransac;
    let mut rng = ChaCha8Rng::seed_from_u64(ransac.seed);
    let mut remaining: Vec<usize> = (0..points.len()).collect();
    let mut faces = Vec::new();
    for _ in 0..ransac.max_lines {
        if remaining.len() < ransac.min_inliers {
            break;
        }
        let Some(seed) = best_pair_line(&points, &remaining, ransac, &mut rng) else {
            break;
        };
        let Some(face) = refine(&points, &remaining, seed, ransac) else {
            break;
        };
        remaining.retain(|i| !face.members.contains(i));
        faces.push(face);
    }
    let (lo, hi) = angle_bounds(config);
    let target = faces
        .into_iter()
        .filter(|f| {
            let angle = f.angle();
            angle >= lo && angle <= hi && (f.centroid - laser_origin).dot(&f.normal()) > 0.0
        })
        .min_by(|a, b| a.mean_ray(&points).total_cmp(&b.mean_ray(&points)));
    match target {
        Some(face) => Ok(face.into_fit(&points, config)),
        None => Err(SimError::NoFrontFace {
            reason: format!(
                "RANSAC found no line of at least {} contiguous hits facing the laser ({} of its {} rays hit something; see scenario.filter.ransac.min_inliers and scenario.laser's num_rays, fov_rad and max_range_m)",
                ransac.min_inliers,
                points.len(),
                scan.ranges.len()
            ),
        }),
    }
}

/// [`fit_front_face`]'s line.
pub fn fit_front_line(
    scan: &Scan,
    laser_origin: &Point2<f64>,
    config: &ScenarioConfig,
) -> Result<FrontLine, SimError> {
    fit_front_face(scan, laser_origin, config).map(|fit| fit.line)
}

/// Keeps the front-face estimate current (e.g. after the paddle touched
/// the target): refits, by total least squares, the largest contiguous run
/// of hits within `filter.ransac.inlier_threshold_m` of `previous`, then
/// re-collects and refits twice. The returned line's origin is again the
/// projection of the nominal corner; a belief expressed on `previous` must
/// be re-expressed on it by the caller (its `s` and `(dx, dy, dθ)` are
/// relative to the line). Errors like [`fit_front_face`].
pub fn refit_front_face(
    scan: &Scan,
    laser_origin: &Point2<f64>,
    previous: &FrontLine,
    config: &ScenarioConfig,
) -> Result<FrontFaceFit, SimError> {
    let points = hit_points(scan, laser_origin, config)?;
    let all: Vec<usize> = (0..points.len()).collect();
    let ransac = &config.filter.ransac;
    let seed = Face {
        centroid: previous.origin,
        direction: previous.along(),
        members: Vec::new(),
    };
    refine(&points, &all, seed, ransac)
        .map(|face| face.into_fit(&points, config))
        .ok_or_else(|| SimError::NoFrontFace {
            reason: format!(
                "fewer than {} contiguous hits lie near the previous front face",
                ransac.min_inliers
            ),
        })
}

/// A scan hit: its ray index and world point.
#[derive(Debug, Clone, Copy)]
struct Hit {
    ray: usize,
    point: Point2<f64>,
}

/// A line through `centroid` along the unit `direction` (`x ≥ 0`), with the
/// indices (into the hits) of its contiguous inlier run.
#[derive(Debug, Clone)]
struct Face {
    centroid: Point2<f64>,
    direction: Vector2<f64>,
    members: Vec<usize>,
}

impl Face {
    fn through(a: &Point2<f64>, b: &Point2<f64>) -> Option<Self> {
        let d = b - a;
        let n = d.norm();
        (n > 0.0 && n.is_finite()).then(|| Self {
            centroid: *a,
            direction: oriented(d / n),
            members: Vec::new(),
        })
    }

    /// The face normal pointing away from the robot (for `x ≥ 0` directions).
    fn normal(&self) -> Vector2<f64> {
        Vector2::new(-self.direction.y, self.direction.x)
    }

    fn distance(&self, p: &Point2<f64>) -> f64 {
        (p - self.centroid).dot(&self.normal()).abs()
    }

    fn angle(&self) -> f64 {
        self.direction.y.atan2(self.direction.x)
    }

    fn mean_ray(&self, hits: &[Hit]) -> f64 {
        let sum: usize = self.members.iter().map(|&i| hits[i].ray).sum();
        sum as f64 / self.members.len().max(1) as f64
    }

    fn into_fit(self, hits: &[Hit], config: &ScenarioConfig) -> FrontFaceFit {
        let angle_rad = self.angle();
        let nominal = config.geometry.nominal_target_corner_m;
        let along = (nominal - self.centroid).dot(&self.direction);
        let origin = self.centroid + along * self.direction;
        let sq: f64 = self
            .members
            .iter()
            .map(|&i| self.distance(&hits[i].point).powi(2))
            .sum();
        let rms_m = (sq / self.members.len().max(1) as f64).sqrt();
        let inliers = self.members.iter().map(|&i| hits[i].ray).collect();
        FrontFaceFit {
            line: FrontLine { origin, angle_rad },
            inliers,
            rms_m,
        }
    }
}

/// `d` or `−d`, whichever points to `+x` (to the target's right).
fn oriented(d: Vector2<f64>) -> Vector2<f64> {
    if d.x < 0.0 || (d.x == 0.0 && d.y < 0.0) {
        -d
    } else {
        d
    }
}

/// The scan's hits (readings below the maximum range) as world points.
fn hit_points(
    scan: &Scan,
    laser_origin: &Point2<f64>,
    config: &ScenarioConfig,
) -> Result<Vec<Hit>, SimError> {
    if scan.ranges.len() != scan.angles.len() {
        return Err(SimError::InvalidScene {
            reason: format!(
                "the scan has {} ranges but {} angles",
                scan.ranges.len(),
                scan.angles.len()
            ),
        });
    }
    let max = config.filter.max_range_m(config);
    Ok(scan
        .ranges
        .iter()
        .zip(&scan.angles)
        .enumerate()
        .filter(|(_, (r, a))| r.is_finite() && a.is_finite() && **r < max && **r >= 0.0)
        .map(|(ray, (r, a))| Hit {
            ray,
            point: laser_origin + Laser::direction(*a) * *r,
        })
        .collect())
}

/// The admissible front-face directions: the targets' orientation ranges,
/// widened by the margin.
fn angle_bounds(config: &ScenarioConfig) -> (f64, f64) {
    let (easy, hard) = (&config.easy.target.angle_rad, &config.hard.target.angle_rad);
    let margin = config.filter.ransac.angle_margin_rad;
    (
        easy.min.min(hard.min) - margin,
        easy.max.max(hard.max) + margin,
    )
}

/// The pair line with the largest contiguous inlier run among `candidates`.
fn best_pair_line(
    hits: &[Hit],
    candidates: &[usize],
    ransac: &RansacConfig,
    rng: &mut ChaCha8Rng,
) -> Option<Face> {
    let n = candidates.len();
    if n < 2 {
        return None;
    }
    let mut best: Option<(usize, Face)> = None;
    for _ in 0..ransac.iterations {
        let a = candidates[rng.random_range(0..n)];
        let b = candidates[rng.random_range(0..n)];
        let Some(face) = Face::through(&hits[a].point, &hits[b].point) else {
            continue;
        };
        let run = largest_run(hits, candidates, &face, ransac);
        if best.as_ref().is_none_or(|(count, _)| run.len() > *count) {
            best = Some((run.len(), face));
        }
    }
    best.map(|(_, face)| face)
}

/// Total-least-squares refits of `face` on its contiguous inlier run among
/// `candidates`, re-collecting the run each time; `None` when the run is
/// shorter than `min_inliers`.
fn refine(
    hits: &[Hit],
    candidates: &[usize],
    mut face: Face,
    ransac: &RansacConfig,
) -> Option<Face> {
    for _ in 0..3 {
        let run = largest_run(hits, candidates, &face, ransac);
        if run.len() < ransac.min_inliers {
            return None;
        }
        let (centroid, direction) = principal_axis(hits, &run)?;
        face = Face {
            centroid,
            direction,
            members: run,
        };
    }
    let run = largest_run(hits, candidates, &face, ransac);
    (run.len() >= ransac.min_inliers).then_some(Face {
        members: run,
        ..face
    })
}

/// The largest run of inliers of `face` among `candidates` (ascending ray
/// order), a run being broken by more than `max_gap_rays` missing rays.
fn largest_run(
    hits: &[Hit],
    candidates: &[usize],
    face: &Face,
    ransac: &RansacConfig,
) -> Vec<usize> {
    let mut inliers: Vec<usize> = candidates
        .iter()
        .copied()
        .filter(|&i| face.distance(&hits[i].point) <= ransac.inlier_threshold_m)
        .collect();
    inliers.sort_by_key(|&i| hits[i].ray);
    let mut best: &[usize] = &[];
    let mut start = 0;
    for k in 0..=inliers.len() {
        let broken = k == inliers.len()
            || (k > start
                && hits[inliers[k]].ray > hits[inliers[k - 1]].ray + ransac.max_gap_rays + 1);
        if broken {
            if k - start > best.len() {
                best = &inliers[start..k];
            }
            start = k;
        }
    }
    best.to_vec()
}

/// The centroid and principal direction (oriented to `+x`) of the points.
fn principal_axis(hits: &[Hit], members: &[usize]) -> Option<(Point2<f64>, Vector2<f64>)> {
    let n = members.len() as f64;
    if members.len() < 2 {
        return None;
    }
    let mean = members
        .iter()
        .fold(Vector2::zeros(), |acc, &i| acc + hits[i].point.coords)
        / n;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for &i in members {
        let d = hits[i].point.coords - mean;
        sxx += d.x * d.x;
        sxy += d.x * d.y;
        syy += d.y * d.y;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let direction = oriented(Vector2::new(angle.cos(), angle.sin()));
    direction
        .iter()
        .all(|v| v.is_finite())
        .then_some((Point2::from(mean), direction))
}
