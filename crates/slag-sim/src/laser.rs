//! The wrist laser scanner: a planar fan of rays from a point on the
//! paddle, looking `+y`, with Gaussian range noise.
//!
//! The *laser frame* has its origin at the laser's optical centre,
//! [`crate::LaserConfig::mount_offset_m`] behind the paddle tip, and its `y`
//! axis along the paddle (world `+y`: the paddle never rotates). A ray's
//! *bearing* is its counter-clockwise angle from the laser's `y` axis, so
//! positive bearings look to the left; the fan's bearings run from
//! `-fov/2` to `+fov/2`, evenly spaced, both ends included.
//!
//! Reading model (choice, documented for the robot's likelihood): a ray
//! that hits a box at true range `r <= max_range` reads
//! `clamp(r + N(0, σ²), 0, max_range)`; a ray that hits nothing within the
//! maximum range reads exactly `max_range` (a "no return", without noise).
//! One standard-normal number is drawn per ray, hit or not, so the random
//! stream a scan consumes does not depend on the scene.

use nalgebra::{Isometry2, Point2, Vector2};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::config::LaserConfig;
use crate::geometry::{PaddleGeometry, Rectangle};

/// One laser scan: a range per ray, with the ray's bearing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scan {
    /// Measured range of each ray (m), in `[0, max_range]`.
    pub ranges: Vec<f64>,
    /// Bearing of each ray in the laser frame (rad, counter-clockwise from
    /// the laser's forward axis, ascending: right to left).
    pub angles: Vec<f64>,
}

impl Scan {
    /// The number of rays.
    pub fn len(&self) -> usize {
        self.ranges.len()
    }

    /// Whether the scan has no rays.
    pub fn is_empty(&self) -> bool {
        self.ranges.is_empty()
    }

    /// The world point each reading corresponds to, for a laser whose origin
    /// is at `origin`.
    pub fn endpoints(&self, origin: &Point2<f64>) -> Vec<Point2<f64>> {
        self.ranges
            .iter()
            .zip(&self.angles)
            .map(|(r, a)| origin + Laser::direction(*a) * *r)
            .collect()
    }
}

/// The laser scanner's geometry and noise.
#[derive(Debug, Clone, PartialEq)]
pub struct Laser {
    config: LaserConfig,
    angles: Vec<f64>,
}

impl Laser {
    /// A laser with the given settings, checked first
    /// ([`LaserConfig::validate`]: a bad one is an error naming its field).
    pub fn new(config: &LaserConfig) -> Result<Self, SimError> {
        config.validate()?;
        let n = config.num_rays;
        let angles = if n < 2 {
            vec![0.0; n]
        } else {
            let half = 0.5 * config.fov_rad;
            (0..n)
                .map(|i| -half + config.fov_rad * i as f64 / (n - 1) as f64)
                .collect()
        };
        Ok(Self {
            config: config.clone(),
            angles,
        })
    }

    /// The settings.
    pub fn config(&self) -> &LaserConfig {
        &self.config
    }

    /// The rays' bearings (rad), ascending from `-fov/2` to `+fov/2`.
    pub fn angles(&self) -> &[f64] {
        &self.angles
    }

    /// The unit world direction of a ray of bearing `angle_rad`:
    /// `(-sin a, cos a)`.
    pub fn direction(angle_rad: f64) -> Vector2<f64> {
        Vector2::new(-angle_rad.sin(), angle_rad.cos())
    }

    /// The laser frame in the paddle frame (a pure translation back along
    /// the paddle).
    pub fn paddle_from_laser(&self) -> Isometry2<f64> {
        Isometry2::new(Vector2::new(0.0, -self.config.mount_offset_m), 0.0)
    }

    /// The laser's origin in the world when the paddle tip is at `tip`.
    pub fn origin(&self, tip: &Point2<f64>) -> Point2<f64> {
        PaddleGeometry::world_from_paddle(tip) * self.paddle_from_laser() * Point2::origin()
    }

    /// Noise-free ranges from `origin`: `cast(origin, direction, max_range)`
    /// returns the distance to the nearest hit within `max_range`, or `None`;
    /// a miss reads `max_range`.
    pub fn noiseless_with<F>(&self, origin: &Point2<f64>, mut cast: F) -> Scan
    where
        F: FnMut(&Point2<f64>, &Vector2<f64>, f64) -> Option<f64>,
    {
        let max = self.config.max_range_m;
        let ranges = self
            .angles
            .iter()
            .map(|a| cast(origin, &Self::direction(*a), max).map_or(max, |r| r.min(max)))
            .collect();
        Scan {
            ranges,
            angles: self.angles.clone(),
        }
    }

    /// Noise-free ranges from `origin` against a set of rectangles, computed
    /// in closed form ([`Rectangle::ray_distance`]): the nearest hit wins.
    pub fn noiseless_against(&self, origin: &Point2<f64>, rectangles: &[Rectangle]) -> Scan {
        self.noiseless_with(origin, |o, d, max| {
            rectangles
                .iter()
                .filter_map(|r| r.ray_distance(o, d, max))
                .reduce(f64::min)
        })
    }

    /// `scan` with the reading model's noise: each reading below
    /// `max_range` gets `N(0, σ²)` and is clamped to `[0, max_range]`;
    /// readings at `max_range` (no return) stay as they are.
    pub fn add_noise<R: Rng + ?Sized>(&self, scan: &Scan, rng: &mut R) -> Scan {
        let max = self.config.max_range_m;
        let sigma = self.config.noise_sigma_m;
        let ranges = scan
            .ranges
            .iter()
            .map(|r| {
                let z: f64 = StandardNormal.sample(rng);
                if *r < max {
                    // (`max`/`min`, not `clamp`, which panics on a
                    // negative `max` from settings never validated.)
                    (r + sigma * z).max(0.0).min(max)
                } else {
                    max
                }
            })
            .collect();
        Scan {
            ranges,
            angles: scan.angles.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn laser() -> Laser {
        Laser::new(&LaserConfig::default()).unwrap()
    }

    #[test]
    fn bad_settings_are_an_error_naming_the_field() {
        type Edit = fn(&mut LaserConfig);
        let cases: [(&str, Edit); 3] = [
            ("laser.num_rays", |c| c.num_rays = 1 << 50),
            ("laser.fov_rad", |c| c.fov_rad = std::f64::consts::PI),
            ("laser.noise_sigma_m", |c| c.noise_sigma_m = -0.01),
        ];
        for (field, edit) in cases {
            let mut config = LaserConfig::default();
            edit(&mut config);
            match Laser::new(&config) {
                Err(SimError::InvalidConfig { field: f, .. }) => assert_eq!(f, field),
                other => panic!("{field}: expected an error, got {other:?}"),
            }
        }
    }

    #[test]
    fn fan_is_symmetric_and_spans_the_fov() {
        let l = laser();
        let a = l.angles();
        assert_eq!(a.len(), 60);
        assert!((a[0] + std::f64::consts::FRAC_PI_6).abs() < 1e-15);
        assert!((a[59] - std::f64::consts::FRAC_PI_6).abs() < 1e-15);
        // Positive bearings look left (-x).
        assert!(Laser::direction(a[59]).x < 0.0);
    }

    #[test]
    fn origin_is_behind_the_tip() {
        let o = laser().origin(&Point2::new(0.1, 0.2));
        assert!((o - Point2::new(0.1, 0.1)).norm() < 1e-15);
    }

    #[test]
    fn noise_has_the_configured_spread_and_misses_stay_at_max() {
        let l = laser();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let clean = Scan {
            ranges: vec![0.5, 1.0],
            angles: vec![0.0, 0.1],
        };
        let n = 4000;
        let mut sum = 0.0;
        let mut sum2 = 0.0;
        for _ in 0..n {
            let noisy = l.add_noise(&clean, &mut rng);
            assert_eq!(noisy.ranges[1], 1.0);
            let e = noisy.ranges[0] - 0.5;
            sum += e;
            sum2 += e * e;
        }
        let mean = sum / n as f64;
        let sd = (sum2 / n as f64 - mean * mean).sqrt();
        // Standard errors: mean 0.01/sqrt(4000) = 1.6e-4, sd ~ 1.1e-4.
        assert!(mean.abs() < 6e-4, "mean {mean}");
        assert!((sd - 0.01).abs() < 5e-4, "sd {sd}");
    }
}
