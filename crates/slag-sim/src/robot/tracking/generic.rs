//! The likelihood of one state, ray by ray and face by face (the reference
//! the grid's fast path must agree with), and what the model expects of
//! each ray, for diagnostics.

use nalgebra::{Point2, Vector2};
use serde::{Deserialize, Serialize};

use super::beam::{
    BoxComponents, Component, RayReading, exclusive, first_hit_probabilities, pair_ratio, reaches,
    second_front_term,
};
use super::faces::{FaceFrame, FaceRay};
use super::far_side::FarSide;
use super::offset::OffsetSums;
use super::scene::BoxFaces;
use super::width::{OccluderRay, WidthSteps};

/// One scan's rays: the laser's origin, the unit ray directions and their
/// readings.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rays<'a> {
    /// The laser's origin (world, m).
    pub laser: Point2<f64>,
    /// Unit direction of each ray.
    pub dirs: &'a [Vector2<f64>],
    /// Each ray's reading.
    pub readings: &'a [RayReading],
}

/// The four faces of state `w` with their anchors on the laser.
struct StateFaces {
    frames: [FaceFrame; 4],
    anchors: [(f64, f64); 4],
}

impl StateFaces {
    fn new(faces: &BoxFaces, laser: &Point2<f64>, w: &[f64]) -> Self {
        let [tf, ts] = faces.target_frames();
        let [of, os] = faces.occluder_frames(w[3]);
        let tc = faces.target_corner(w[0]);
        let oc = faces.occluder_corner(w[0] + w[1], w[2]);
        Self {
            frames: [tf, ts, of, os],
            anchors: [
                tf.anchor(&tc, laser),
                ts.anchor(&tc, laser),
                of.anchor(&oc, laser),
                os.anchor(&oc, laser),
            ],
        }
    }

    fn rays(&self, d: &Vector2<f64>, hit_var: f64) -> [FaceRay; 4] {
        self.frames.map(|f| f.ray(d, hit_var))
    }

    /// The target's and the occluder's components on one ray; `far`: the
    /// occluder's far side, if the reading can be its
    /// (`FarSide::reachable`).
    fn components(
        &self,
        far: Option<&FarSide>,
        rays: &[FaceRay; 4],
        reading: &RayReading,
    ) -> (BoxComponents, BoxComponents) {
        let c = |f: usize| rays[f].component(self.anchors[f].0, self.anchors[f].1, reading);
        (
            exclusive([c(0), c(1)]),
            self.occluder(far, rays).profile(reading),
        )
    }

    /// The occluder on one ray (`far` as in [`StateFaces::components`]).
    fn occluder<'a>(&self, far: Option<&'a FarSide>, rays: &'a [FaceRay; 4]) -> OccluderRay<'a> {
        OccluderRay {
            front: &rays[2],
            anchor: self.anchors[2],
            side: &rays[3],
            side_anchor: self.anchors[3],
            far,
        }
    }
}

/// `Σ_rays ln ρ` of state `w` (4 values), plus the cell's occluder offset
/// factor `ln F` when `faces` marginalises it (see `offset`), and the
/// occluder width's factor of this scan alone when `faces` takes it as one
/// unknown (see `width`).
pub(crate) fn log_likelihood(faces: &BoxFaces, hit_var: f64, rays: &Rays<'_>, w: &[f64]) -> f64 {
    let mut sums = OffsetSums::default();
    let mut steps = WidthSteps::default();
    let ll: f64 = ray_terms(faces, hit_var, rays, w, &mut sums, Some(&mut steps)).sum();
    let width_factor = match faces.shared_width() {
        Some(width) if steps.any() => steps.evaluate(width, width.support(), |_| false).ln_factor,
        _ => 0.0,
    };
    ll + width_factor
        + faces.offset().map_or(0.0, |prior| {
            let flush = match w {
                [_, _, dy, dtheta, ..] => prior.flush_offset(*dy, *dtheta),
                _ => None,
            };
            prior.ln_factor_in(&sums, flush)
        })
}

/// Each ray's `ln ρ` of state `w`, adding its share of the offset sums to
/// `sums` as it goes (when `faces` marginalises the offset), and its
/// factors of the occluder's width to `widths` (when given and `faces`
/// takes the width as one unknown: the rays the target does not also
/// reach, see `width`).
pub(crate) fn ray_terms<'a>(
    faces: &'a BoxFaces,
    hit_var: f64,
    rays: &'a Rays<'a>,
    w: &[f64],
    sums: &'a mut OffsetSums,
    mut widths: Option<&'a mut WidthSteps>,
) -> impl Iterator<Item = f64> + 'a {
    let state = StateFaces::new(faces, &rays.laser, w);
    let inv_var = 1.0 / hit_var;
    rays.dirs
        .iter()
        .zip(rays.readings)
        .enumerate()
        .map(move |(r, (d, reading))| {
            let face_rays = state.rays(d, hit_var);
            let far = faces
                .far_side()
                .filter(|far| far.reachable(&rays.laser, d, reading));
            let (t, o) = state.components(far, &face_rays, reading);
            let rho = pair_ratio(&t, &o);
            if let (Some(width), Some(steps)) = (faces.shared_width(), widths.as_deref_mut())
                && !(reaches(&t) && reaches(&o))
            {
                width.add_ray(r, &state.occluder(far, &face_rays), reading, steps);
            }
            if faces.offset().is_some() && !reading.no_return {
                let term = second_front_term(&t, &o);
                if term > 0.0 {
                    let front = &face_rays[2];
                    let mu = o[0].mu;
                    let g_t = front.dmu_dtheta(mu, state.anchors[2].1);
                    sums.add(term / rho, reading.z - mu, front.dmu_dy, g_t, inv_var);
                }
            }
            rho.ln()
        })
}

/// Which face of which box.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaceId {
    /// The target's front face (on the fitted front line).
    TargetFront,
    /// The target's left side face.
    TargetSide,
    /// The occluder's front face.
    OccluderFront,
    /// The occluder's right side face.
    OccluderSide,
}

/// A surface a ray may meet first.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RaySurface {
    /// Which face.
    pub face: FaceId,
    /// Probability that it is the first surface the ray meets (over the
    /// box sizes and, with `filter.beam.bin_width_spread`, the grid cell).
    pub probability: f64,
    /// Expected range (m): the middle of the ranges the cell can produce.
    pub range_m: f64,
    /// Half-width of those ranges over the grid cell (m; 0 without
    /// `filter.beam.bin_width_spread`): a reading within `range_m ±
    /// half_width_m` is equally likely (see the beam model).
    pub half_width_m: f64,
}

/// What the tracking model expects of one ray.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RayMixture {
    /// The surfaces with a positive probability, nearest first.
    pub surfaces: Vec<RaySurface>,
    /// Probability that the ray meets no modelled surface (reads "no
    /// return" unless an outlier).
    pub miss_probability: f64,
}

/// The mixture of every ray for state `w`.
pub(crate) fn mixtures(
    faces: &BoxFaces,
    hit_var: f64,
    laser: &Point2<f64>,
    dirs: &[Vector2<f64>],
    w: &[f64],
) -> Vec<RayMixture> {
    const IDS: [FaceId; 4] = [
        FaceId::TargetFront,
        FaceId::TargetSide,
        FaceId::OccluderFront,
        FaceId::OccluderSide,
    ];
    let state = StateFaces::new(faces, laser, w);
    dirs.iter()
        .map(|d| {
            let rays = state.rays(d, hit_var);
            let mut half = [0.0; 4];
            let mut comps = [Component::NONE; 4];
            for f in 0..4 {
                let (k, j) = state.anchors[f];
                if let Some((mu, h, q)) = rays[f].range(k, j).filter(|r| r.2 > 0.0) {
                    comps[f] = Component { q, mu, beta: 0.0 };
                    half[f] = h;
                }
            }
            let t = exclusive([comps[0], comps[1]]);
            let o = exclusive([comps[2], comps[3]]);
            let pi = first_hit_probabilities(&t, &o);
            let all = [t[0], t[1], o[0], o[1]];
            let mut surfaces: Vec<RaySurface> = (0..4)
                .filter(|&f| pi[f] > 0.0)
                .map(|f| RaySurface {
                    face: IDS[f],
                    probability: pi[f],
                    range_m: all[f].mu,
                    half_width_m: half[f],
                })
                .collect();
            surfaces.sort_by(|a, b| a.range_m.total_cmp(&b.range_m));
            let miss_probability = (1.0 - pi.iter().sum::<f64>()).max(0.0);
            RayMixture {
                surfaces,
                miss_probability,
            }
        })
        .collect()
}
