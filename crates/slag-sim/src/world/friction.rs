//! Planar Coulomb friction between a box and the table.
//!
//! The top-down world has no gravity in its plane, so the table's friction
//! is modelled explicitly. The table presses on the box's footprint with a
//! pressure `p(r)` whose integral is the weight `m g` and whose centroid,
//! the *centre of friction*, lies under the centre of mass (moment balance
//! of a rigid box resting on a plane). The pressure is the linear field
//! with that centroid — the pressure of a rigid box on a uniformly
//! compliant table — which stays non-negative while the offset satisfies
//! `|c_x|/width + |c_y|/depth <= 1/6`.
//!
//! Each footprint element slides with the velocity of its point,
//! `v_i = v + ω × r_i`, and Coulomb's law gives it the force
//! `-μ p_i A_i v_i / |v_i|`. Summing over an `n × n` midpoint grid gives the
//! friction force and its torque about the centre of mass: the exact
//! Coulomb wrench of the pressure field, up to quadrature (no limit-surface
//! approximation; translation is exact, a spinning square's torque is
//! within 0.4 % at `n = 10`).
//!
//! Coulomb friction is discontinuous at rest. Applied explicitly over a
//! physics step `h`, the impulse `J = h W` could overshoot and reverse the
//! motion; it is therefore scaled by `s = min(1, -Jᵀν / (Jᵀ M⁻¹ J))`, the
//! factor at which the kinetic energy along `J` is smallest (`ν` the twist,
//! `M` the mass matrix). For a sliding box this stops it exactly where
//! Coulomb friction would, and a box at rest stays at rest (static
//! friction: no impulse at zero velocity).
//!
//! Why not rapier's own mechanisms: linear and angular damping are viscous
//! (force proportional to speed), so a released box creeps on instead of
//! stopping at `v² / (2 μ g)`; a joint to the ground with zero-velocity
//! motors and a capped force caps each axis separately (a box sliding
//! diagonally feels `√2` times too much friction) and couples translation
//! and rotation only through that cap, so an off-centre push would not turn
//! the box about its centre of friction.

use nalgebra::{UnitComplex, Vector2};

use crate::geometry::BoxSize;

/// Standard gravity pressing the boxes on the table (m/s²).
pub const STANDARD_GRAVITY_MPS2: f64 = 9.806_65;

/// Slip speeds below this are treated as sticking (m/s).
const STICK_SPEED_MPS: f64 = 1e-12;

/// The friction a box feels from the table: quadrature points of its
/// footprint with their share of the normal load.
#[derive(Debug, Clone, PartialEq)]
pub struct TableFriction {
    /// Points relative to the centre of mass, in the box's axes (m), each
    /// with its fraction of the load (the fractions sum to 1).
    points: Vec<(Vector2<f64>, f64)>,
    /// The largest friction force, `μ m g` (N).
    max_force_n: f64,
}

impl TableFriction {
    /// The friction of a box of `size` and `mass_kg` with coefficient `mu`,
    /// whose centre of friction (and of mass) is `centre_of_friction_m` from
    /// its geometric centre, integrated on an `n × n` grid (`n >= 1`).
    pub fn new(
        size: &BoxSize,
        centre_of_friction_m: &Vector2<f64>,
        mass_kg: f64,
        mu: f64,
        n: usize,
    ) -> Self {
        let n = n.max(1);
        let cell = |i: usize, len: f64| -0.5 * len + (i as f64 + 0.5) * len / n as f64;
        let grid: Vec<Vector2<f64>> = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| Vector2::new(cell(i, size.width_m), cell(j, size.depth_m)))
            .collect();
        // Second moments of the grid, so that the discrete centroid of the
        // linear pressure is exactly the centre of friction.
        let count = grid.len() as f64;
        let m2x = grid.iter().map(|r| r.x * r.x).sum::<f64>() / count;
        let m2y = grid.iter().map(|r| r.y * r.y).sum::<f64>() / count;
        let c = centre_of_friction_m;
        let linear = |r: &Vector2<f64>| {
            let gx = if m2x > 0.0 { c.x * r.x / m2x } else { 0.0 };
            let gy = if m2y > 0.0 { c.y * r.y / m2y } else { 0.0 };
            (1.0 + gx + gy).max(0.0)
        };
        let total: f64 = grid.iter().map(linear).sum();
        let points = grid.iter().map(|r| (r - c, linear(r) / total)).collect();
        Self {
            points,
            max_force_n: mu * mass_kg * STANDARD_GRAVITY_MPS2,
        }
    }

    /// The largest friction force, `μ m g` (N).
    pub fn max_force_n(&self) -> f64 {
        self.max_force_n
    }

    /// The centroid of the load relative to the centre of mass, in the box's
    /// axes (m): zero by construction.
    pub fn load_centroid(&self) -> Vector2<f64> {
        self.points.iter().map(|(r, w)| r * *w).sum()
    }

    /// The friction force (N, world frame) and torque about the centre of
    /// mass (N·m) on a box with orientation `rotation`, centre-of-mass
    /// velocity `linvel` (m/s) and angular velocity `angvel` (rad/s).
    pub fn wrench(
        &self,
        rotation: &UnitComplex<f64>,
        linvel: &Vector2<f64>,
        angvel: f64,
    ) -> (Vector2<f64>, f64) {
        let mut force = Vector2::zeros();
        let mut torque = 0.0;
        for (r_local, weight) in &self.points {
            let r = rotation * r_local;
            let v = linvel + angvel * Vector2::new(-r.y, r.x);
            let speed = v.norm();
            if speed > STICK_SPEED_MPS {
                let f = v * (-self.max_force_n * weight / speed);
                force += f;
                torque += r.x * f.y - r.y * f.x;
            }
        }
        (force, torque)
    }

    /// The friction impulse over a step of `h` seconds (N·s, world frame)
    /// and its angular impulse about the centre of mass (N·m·s), scaled
    /// down where the full impulse would reverse the motion (see the module
    /// docs). `inv_mass` (1/kg) and `inv_inertia` (1/(kg·m²)) are the box's.
    pub fn impulse(
        &self,
        rotation: &UnitComplex<f64>,
        linvel: &Vector2<f64>,
        angvel: f64,
        inv_mass: f64,
        inv_inertia: f64,
        h: f64,
    ) -> (Vector2<f64>, f64) {
        let (force, torque) = self.wrench(rotation, linvel, angvel);
        let (j, jw) = (force * h, torque * h);
        let power = j.dot(linvel) + jw * angvel; // <= 0: friction dissipates
        let curvature = j.norm_squared() * inv_mass + jw * jw * inv_inertia;
        if curvature <= 0.0 {
            return (Vector2::zeros(), 0.0);
        }
        let scale = (-power / curvature).clamp(0.0, 1.0);
        (j * scale, jw * scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE: BoxSize = BoxSize {
        width_m: 0.2,
        depth_m: 0.2,
    };

    fn centred(n: usize) -> TableFriction {
        TableFriction::new(&SQUARE, &Vector2::zeros(), 0.5, 0.4, n)
    }

    #[test]
    fn sliding_box_feels_mu_m_g_against_its_velocity() {
        let f = centred(10);
        let rot = UnitComplex::new(0.3);
        let (force, torque) = f.wrench(&rot, &Vector2::new(0.03, -0.04), 0.0);
        let expected = Vector2::new(-0.6, 0.8) * (0.4 * 0.5 * STANDARD_GRAVITY_MPS2);
        assert!((force - expected).norm() < 1e-12);
        assert!(torque.abs() < 1e-12);
    }

    #[test]
    fn spinning_square_torque_matches_closed_form() {
        // Mean distance from the centre of a square of side a:
        // a (sqrt 2 + ln(1 + sqrt 2)) / 6.
        let a = SQUARE.width_m;
        let mean_r = a * (2f64.sqrt() + (1.0 + 2f64.sqrt()).ln()) / 6.0;
        // Midpoint quadrature converges at second order: 0.37 % at n = 10.
        for (n, tolerance) in [(10, 4e-3), (20, 1e-3)] {
            let f = centred(n);
            let (force, torque) = f.wrench(&UnitComplex::identity(), &Vector2::zeros(), 1.0);
            let expected = -f.max_force_n() * mean_r;
            assert!(force.norm() < 1e-12);
            let rel = (torque - expected).abs() / expected.abs();
            assert!(rel < tolerance, "n = {n}: relative error {rel}");
        }
    }

    #[test]
    fn load_centroid_is_the_centre_of_mass() {
        let size = BoxSize::new(0.2, 0.12);
        let c = Vector2::new(0.2 * 0.08, -0.12 * 0.08);
        let f = TableFriction::new(&size, &c, 1.0, 0.5, 7);
        assert!(f.load_centroid().norm() < 1e-15);
        let total: f64 = f.points.iter().map(|(_, w)| w).sum();
        assert!((total - 1.0).abs() < 1e-12);
        assert!(f.points.iter().all(|(_, w)| *w >= 0.0));
    }

    #[test]
    fn impulse_stops_a_slow_box_without_reversing_it() {
        let f = centred(10);
        let (m, i) = (0.5, 0.5 * (0.04 + 0.04) / 12.0);
        let v = Vector2::new(0.0, 1e-3);
        let (j, jw) = f.impulse(&UnitComplex::identity(), &v, 0.0, 1.0 / m, 1.0 / i, 0.01);
        let v_after = v + j / m;
        assert!(v_after.norm() < 1e-15, "{v_after:?}");
        assert!(jw.abs() < 1e-15);
        // A fast box loses exactly mu g h of speed.
        let v = Vector2::new(0.0, 0.5);
        let (j, _) = f.impulse(&UnitComplex::identity(), &v, 0.0, 1.0 / m, 1.0 / i, 0.01);
        let dv = (v + j / m - v).norm();
        assert!((dv - 0.4 * STANDARD_GRAVITY_MPS2 * 0.01).abs() < 1e-12);
    }

    #[test]
    fn box_at_rest_feels_nothing() {
        let f = centred(4);
        let (j, jw) = f.impulse(
            &UnitComplex::identity(),
            &Vector2::zeros(),
            0.0,
            2.0,
            100.0,
            0.01,
        );
        assert_eq!((j, jw), (Vector2::zeros(), 0.0));
    }
}
