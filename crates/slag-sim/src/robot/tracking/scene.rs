//! The two hypothesised boxes' visible faces in the robot's coordinates.
//!
//! For `w = (s, dx, dy, dθ)` on the front line (origin `o`, directions
//! `e₁`, `e₂`):
//! * the target's corner is `T = o + s e₁`; its front face runs along `e₁`
//!   for its width and its left side along `e₂` for its depth;
//! * the occluder's corner is `O = o + (s + dx) e₁ + dy e₂`, turned by
//!   `dθ` (`f₁`, `f₂`); its front face runs along `−f₁` for its width and
//!   its right side along `f₂` for its depth.
//!
//! The target's far (right) side and the back faces are not modelled: a
//! ray that passes the target's front face beyond its width meets what is
//! behind it (the other box, or nothing). The occluder's far (left) side,
//! at its unknown width, is met in profile (see `far_side`) when
//! `filter.beam.occluder_far_side` is on.

use nalgebra::{Point2, Vector2};
use slag_core::belief::Grid;

use super::faces::{CellSpread, Extent, FaceFrame};
use super::far_side::FarSide;
use super::offset::OffsetPrior;
use super::width::SharedWidth;
use crate::config::GeometryConfig;
use crate::robot::FrontLine;

/// The faces' frames, extents and cell spreads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct BoxFaces {
    origin: Point2<f64>,
    e1: Vector2<f64>,
    e2: Vector2<f64>,
    line_angle: f64,
    width: Extent,
    depth: Extent,
    target_spread: CellSpread,
    occluder_spread: CellSpread,
    offset: Option<OffsetPrior>,
    far_side: Option<FarSide>,
    shared_width: Option<SharedWidth>,
}

impl BoxFaces {
    /// The faces for `line`, with box sizes from `geometry` and, if
    /// `bin_spread`, the cell spreads of `grid` (dimensions `(s, dx, dy,
    /// dθ)`). With `profile_widths` each ray takes the unknown widths at
    /// their most favourable for its reading (see `Extent::given`). With
    /// `common_offset = Some(flush)` (and `bin_spread`) the occluder's `dy`
    /// and `dθ` offsets within a cell are marginalised once per scan (see
    /// `offset`, `flush` the prior probability of the flush pose in the
    /// cells that hold it) rather than spread over its front face's rays. Without
    /// `corner_spread` the corners are not spread along the faces.
    pub fn new(
        line: &FrontLine,
        geometry: &GeometryConfig,
        grid: &Grid,
        bin_spread: bool,
        profile_widths: bool,
        common_offset: Option<f64>,
        corner_spread: bool,
    ) -> Self {
        let width = |j: usize| grid.widths().get(j).copied().unwrap_or(0.0);
        let var = |j: usize| {
            if bin_spread {
                width(j) * width(j) / 12.0
            } else {
                0.0
            }
        };
        // The corners' spread along the faces: from the `s` and `dx` bins.
        let along = |j: usize| if corner_spread { var(j) } else { 0.0 };
        Self {
            origin: line.origin,
            e1: line.along(),
            e2: line.normal(),
            line_angle: line.angle_rad,
            width: Extent {
                certain: geometry.box_width_m.min,
                max: geometry.box_width_m.max,
                profile: profile_widths,
            },
            // (Depths stay averaged: a ray past a side face's end often
            // returns from the other box behind it, so a return does not
            // say the side face reached it.)
            depth: Extent::uniform(geometry.box_depth_m.min, geometry.box_depth_m.max),
            target_spread: CellSpread {
                along: along(0),
                normal: 0.0,
                rotation: 0.0,
            },
            occluder_spread: CellSpread {
                along: along(0) + along(1),
                normal: var(2),
                rotation: var(3),
            },
            offset: common_offset
                .filter(|_| bin_spread)
                .map(|flush| OffsetPrior::new(width(2), width(3), flush)),
            far_side: None,
            shared_width: None,
        }
    }

    /// With `on` and the offset marginalised (see [`BoxFaces::new`]), the
    /// occluder's `dy` and `dθ` within a cell are its front face's range's
    /// alone: its faces' coverage and its side face's range are taken at
    /// the cell centre instead of spread over those bins per ray.
    pub fn with_occluder_faces_at_centre(self, on: bool) -> Self {
        if !(on && self.offset.is_some()) {
            return self;
        }
        Self {
            occluder_spread: CellSpread {
                normal: 0.0,
                rotation: 0.0,
                ..self.occluder_spread
            },
            ..self
        }
    }

    /// With `on`, the occluder's far side is modelled (see `far_side`),
    /// met only by readings at least `margin` (m) behind the lines.
    pub fn with_far_side(self, on: bool, margin: f64) -> Self {
        Self {
            far_side: on.then_some(FarSide {
                width: self.width,
                depth_max: self.depth.max,
                margin,
                origin: self.origin,
                e2: self.e2,
            }),
            ..self
        }
    }

    /// With `on`, the occluder's width is one unknown per cell (see
    /// `width`), its corner offset within a cell by up to `offset` (m)
    /// either way.
    pub fn with_shared_width(self, on: bool, offset: f64) -> Self {
        Self {
            shared_width: on.then(|| {
                SharedWidth::new(
                    self.width.certain,
                    self.width.max,
                    offset,
                    self.depth.certain,
                    self.depth.max,
                )
            }),
            ..self
        }
    }

    /// The occluder's width's prior, when it is one unknown per cell.
    #[inline]
    pub fn shared_width(&self) -> Option<&SharedWidth> {
        self.shared_width.as_ref()
    }

    /// The occluder's far side, when it is modelled.
    #[inline]
    pub fn far_side(&self) -> Option<&FarSide> {
        self.far_side.as_ref()
    }

    /// The prior of the occluder's offset within a cell, when it is
    /// marginalised once per scan.
    #[inline]
    pub fn offset(&self) -> Option<&OffsetPrior> {
        self.offset.as_ref()
    }

    /// The target's front-left corner at `s`.
    #[inline]
    pub fn target_corner(&self, s: f64) -> Point2<f64> {
        self.origin + s * self.e1
    }

    /// The occluder's front-right corner at `u = s + dx` and `dy`.
    #[inline]
    pub fn occluder_corner(&self, u: f64, dy: f64) -> Point2<f64> {
        self.origin + u * self.e1 + dy * self.e2
    }

    /// The target's front face and left side.
    pub fn target_frames(&self) -> [FaceFrame; 2] {
        let frame = |t, n, extent| FaceFrame {
            t,
            n,
            e1: self.e1,
            e2: self.e2,
            spread: self.target_spread,
            extent,
            common_offset: false,
        };
        [
            frame(self.e1, self.e2, self.width),
            frame(self.e2, self.e1, self.depth),
        ]
    }

    /// The occluder's front face and right side when it is turned by
    /// `dtheta` from the target.
    pub fn occluder_frames(&self, dtheta: f64) -> [FaceFrame; 2] {
        let angle = self.line_angle + dtheta;
        let f1 = Vector2::new(angle.cos(), angle.sin());
        let f2 = Vector2::new(-f1.y, f1.x);
        let frame = |t, n, extent, common_offset| FaceFrame {
            t,
            n,
            e1: self.e1,
            e2: self.e2,
            spread: self.occluder_spread,
            extent,
            common_offset,
        };
        // (The side face's range moves with `dy`, `dθ` only to the order of
        // `dθ`: it keeps its per-ray spread.)
        [
            frame(-f1, f2, self.width, self.offset.is_some()),
            frame(f2, -f1, self.depth, false),
        ]
    }
}
