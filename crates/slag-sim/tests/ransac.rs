//! The front-face fit against independent truth: closed-form scans of known
//! lines (with noise, outliers and a second face), and the world's scans of
//! sampled easy and hard scenes.
//!
//! **Tolerances.** A line fitted by least squares to `n` points with
//! independent errors of standard deviation `σ` perpendicular to it, spread
//! along it with `S = Σ (a_i − ā)²`, has an angle error of standard
//! deviation `σ/√S` and, at a point `a` along it, an offset error of
//! `σ √(1/n + (a − ā)²/S)`. A range error `σ` along a ray is at most `σ`
//! across the face, so these bounds (with the laser's `σ`) are
//! conservative; the tests allow 4 standard deviations (a false failure
//! about once in 16 000 checks).
#![allow(clippy::unwrap_used)]

use nalgebra::{Point2, Vector2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use slag_sim::robot::{FrontLine, fit_front_face, fit_front_line, refit_front_face};
use slag_sim::{Contingency, Laser, PhysicsWorld, Scan, ScenarioConfig, SimError, sample_scene};

/// A face: a segment from `start` along `direction` for `length`.
struct Segment {
    start: Point2<f64>,
    direction: Vector2<f64>,
    length: f64,
}

impl Segment {
    fn new(start: Point2<f64>, angle: f64, length: f64) -> Self {
        Self {
            start,
            direction: Vector2::new(angle.cos(), angle.sin()),
            length,
        }
    }

    /// Range from `origin` along unit `d` to the segment, if hit.
    fn hit(&self, origin: &Point2<f64>, d: &Vector2<f64>) -> Option<f64> {
        // origin + t d = start + a u  →  solve for (t, a).
        let u = self.direction;
        let det = d.x * (-u.y) - d.y * (-u.x);
        if det.abs() < 1e-12 {
            return None;
        }
        let w = self.start - origin;
        let t = (w.x * (-u.y) - w.y * (-u.x)) / det;
        let a = (d.x * w.y - d.y * w.x) / det;
        (t > 0.0 && (0.0..=self.length).contains(&a)).then_some(t)
    }
}

/// The scan of `faces` from `origin` (nearest hit; 1 m max range).
fn synthetic_scan(origin: &Point2<f64>, faces: &[Segment]) -> Scan {
    let laser = Laser::new(&ScenarioConfig::default().laser).unwrap();
    laser.noiseless_with(origin, |o, d, max| {
        faces
            .iter()
            .filter_map(|f| f.hit(o, d))
            .filter(|t| *t <= max)
            .reduce(f64::min)
    })
}

/// Angle error (rad, modulo π) and the distance of `corner` from `line` (m).
fn errors(line: &FrontLine, corner: &Point2<f64>, angle: f64) -> (f64, f64) {
    let mut da = line.angle_rad - angle;
    while da > std::f64::consts::FRAC_PI_2 {
        da -= std::f64::consts::PI;
    }
    while da < -std::f64::consts::FRAC_PI_2 {
        da += std::f64::consts::PI;
    }
    (da.abs(), (corner - line.origin).dot(&line.normal()).abs())
}

/// The 1-σ angle and corner-offset errors of a least-squares line through
/// `points` (noise `sigma`), evaluated at `corner` (see the module docs).
fn sigmas(points: &[Point2<f64>], corner: &Point2<f64>, angle: f64, sigma: f64) -> (f64, f64) {
    let e1 = Vector2::new(angle.cos(), angle.sin());
    let a: Vec<f64> = points.iter().map(|p| (p - corner).dot(&e1)).collect();
    let n = a.len() as f64;
    let mean = a.iter().sum::<f64>() / n;
    let s: f64 = a.iter().map(|v| (v - mean) * (v - mean)).sum();
    (sigma / s.sqrt(), sigma * (1.0 / n + mean * mean / s).sqrt())
}

/// A target face (0.2 m, turned by 0.15 rad), a second face 6 cm behind it
/// to its left (turned by −0.1 rad relative), seen from the laser's start.
fn two_faces() -> (Point2<f64>, f64, Vec<Segment>) {
    let corner = Point2::new(0.03, 0.37);
    let angle: f64 = 0.15;
    let e1 = Vector2::new(angle.cos(), angle.sin());
    let e2 = Vector2::new(-e1.y, e1.x);
    let occ_corner = corner - 0.04 * e1 + 0.06 * e2;
    let occ_angle: f64 = angle - 0.1;
    let occ_dir = Vector2::new(occ_angle.cos(), occ_angle.sin());
    let faces = vec![
        Segment::new(corner, angle, 0.2),
        Segment::new(occ_corner - 0.16 * occ_dir, occ_angle, 0.16),
    ];
    (corner, angle, faces)
}

#[test]
fn known_line_without_noise_is_recovered_exactly() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    let (corner, angle, faces) = two_faces();
    let laser_origin = Point2::new(0.0, -0.1);
    let scan = synthetic_scan(&laser_origin, &faces);
    let fit = fit_front_face(&scan, &laser_origin, &config)?;
    let (da, offset) = errors(&fit.line, &corner, angle);
    assert!(da < 1e-9 && offset < 1e-9, "angle {da}, offset {offset}");
    assert!(fit.rms_m < 1e-9 && fit.inliers.len() >= 15, "{fit:?}");
    // s = 0 is the nominal corner's projection.
    let nominal = config.geometry.nominal_target_corner_m;
    assert!((fit.line.origin - nominal).dot(&fit.line.along()).abs() < 1e-12);
    Ok(())
}

#[test]
fn known_line_with_noise_outliers_and_a_second_face() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    let sigma = config.laser.noise_sigma_m;
    let (corner, angle, faces) = two_faces();
    let laser_origin = Point2::new(0.0, -0.1);
    let clean = synthetic_scan(&laser_origin, &faces);
    let target_points: Vec<Point2<f64>> = clean
        .endpoints(&laser_origin)
        .into_iter()
        .filter(|p| ((p - corner).dot(&Vector2::new(-angle.sin(), angle.cos()))).abs() < 1e-9)
        .collect();
    let (s_angle, s_offset) = sigmas(&target_points, &corner, angle, sigma);
    let noise = Normal::new(0.0, sigma).unwrap();
    let mut worst = (0.0_f64, 0.0_f64);
    for seed in 0..20 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut scan = clean.clone();
        for r in scan.ranges.iter_mut().filter(|r| **r < 1.0) {
            *r += noise.sample(&mut rng);
        }
        // Outliers: three rays read far too short.
        for (i, r) in [(5, 0.12), (31, 0.2), (47, 0.31)] {
            scan.ranges[i] = r;
        }
        let line = fit_front_line(&scan, &laser_origin, &config)?;
        let (da, offset) = errors(&line, &corner, angle);
        worst = (worst.0.max(da / s_angle), worst.1.max(offset / s_offset));
        assert!(
            da < 4.0 * s_angle,
            "seed {seed}: angle error {da} > 4 × {s_angle}"
        );
        assert!(
            offset < 4.0 * s_offset,
            "seed {seed}: offset {offset} > 4 × {s_offset}"
        );
    }
    eprintln!(
        "σ_angle {s_angle:.4} rad, σ_offset {s_offset:.4} m; worst errors {:.2}σ, {:.2}σ",
        worst.0, worst.1
    );
    Ok(())
}

#[test]
fn fit_is_deterministic_and_refit_keeps_the_line() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    let (corner, angle, faces) = two_faces();
    let laser_origin = Point2::new(0.0, -0.1);
    let mut scan = synthetic_scan(&laser_origin, &faces);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let noise = Normal::new(0.0, 0.01).unwrap();
    for r in scan.ranges.iter_mut().filter(|r| **r < 1.0) {
        *r += noise.sample(&mut rng);
    }
    let a = fit_front_face(&scan, &laser_origin, &config)?;
    let b = fit_front_face(&scan, &laser_origin, &config)?;
    assert_eq!(a, b);
    // From another viewpoint, the refit from the previous line finds the face.
    let moved = Point2::new(0.05, -0.08);
    let clean = synthetic_scan(&moved, &faces);
    let refit = refit_front_face(&clean, &moved, &a.line, &config)?;
    let (da, offset) = errors(&refit.line, &corner, angle);
    assert!(da < 1e-9 && offset < 1e-9, "angle {da}, offset {offset}");
    Ok(())
}

#[test]
fn a_scan_without_a_face_is_an_error() {
    let config = ScenarioConfig::default();
    let laser = Laser::new(&config.laser).unwrap();
    let scan = laser.noiseless_against(&Point2::new(0.0, -0.1), &[]);
    match fit_front_line(&scan, &Point2::new(0.0, -0.1), &config) {
        Err(SimError::NoFrontFace { reason }) => {
            assert!(reason.contains("min_inliers"), "{reason}");
            assert!(reason.contains("0 of its 60 rays hit"), "{reason}");
        }
        other => panic!("expected an error, got {other:?}"),
    }
}

/// The true target front line's angle error and the corner's distance from
/// the fitted line, for the world's scan of `scene`.
fn sampled_errors(
    config: &ScenarioConfig,
    contingency: Contingency,
    seed: u64,
    noisy: bool,
) -> Result<(f64, f64, f64, f64), SimError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let scene = sample_scene(config, contingency, &mut rng)?;
    let world = PhysicsWorld::new(config, &scene)?;
    let origin = world.laser_origin();
    let scan = if noisy {
        world.scan(&mut rng)
    } else {
        world.noiseless_scan()
    };
    let fit = fit_front_face(&scan, &origin, config)?;
    let (da, offset) = errors(&fit.line, &scene.target.corner, scene.target.angle_rad);
    // The statistical bounds from the fit's rays, at their true endpoints.
    let truth = world.noiseless_scan();
    let points: Vec<Point2<f64>> = fit
        .inliers
        .iter()
        .map(|&i| origin + Laser::direction(truth.angles[i]) * truth.ranges[i])
        .collect();
    let (s_angle, s_offset) = sigmas(
        &points,
        &scene.target.corner,
        scene.target.angle_rad,
        config.laser.noise_sigma_m,
    );
    Ok((da, offset, s_angle, s_offset))
}

#[test]
fn sampled_scenes_noiseless_scan_gives_the_true_face() -> Result<(), SimError> {
    // A noiseless scan's points lie exactly on faces: a 3 mm threshold
    // separates faces 3 mm apart.
    let mut config = ScenarioConfig::default();
    config.filter.ransac.inlier_threshold_m = 0.003;
    for contingency in Contingency::ALL {
        for seed in 0..12 {
            let (da, offset, _, _) = sampled_errors(&config, contingency, seed, false)?;
            assert!(
                da < 1f64.to_radians() && offset < 0.003,
                "{contingency} seed {seed}: angle error {:.3}°, offset {offset:.4} m",
                da.to_degrees()
            );
        }
    }
    Ok(())
}

#[test]
fn sampled_scenes_noisy_scan_within_the_statistical_bound() -> Result<(), SimError> {
    let config = ScenarioConfig::default();
    for contingency in Contingency::ALL {
        let mut worst = (0.0_f64, 0.0_f64);
        for seed in 0..12 {
            let (da, offset, s_angle, s_offset) = sampled_errors(&config, contingency, seed, true)?;
            worst = (worst.0.max(da.to_degrees()), worst.1.max(offset));
            assert!(
                da < 4.0 * s_angle && offset < 4.0 * s_offset,
                "{contingency} seed {seed}: angle {da:.4} (σ {s_angle:.4}), offset {offset:.4} (σ {s_offset:.4})"
            );
        }
        eprintln!(
            "{contingency}: worst angle error {:.2}°, worst corner offset {:.4} m",
            worst.0, worst.1
        );
    }
    Ok(())
}
