//! The rapier bodies of the world: boxes with explicit table friction, and
//! the kinematic paddle.

use rapier2d_f64::pipeline::PhysicsWorld as RapierWorld;
use rapier2d_f64::prelude::{
    ColliderBuilder, ColliderHandle, MassProperties, RigidBodyBuilder, RigidBodyHandle,
};

use nalgebra::{Point2, Vector2};

use super::convert::{
    from_rapier_pose, from_rapier_vector, to_rapier_point, to_rapier_pose, to_rapier_vector,
};
use super::friction::TableFriction;
use crate::contingency::BoxPhysics;
use crate::geometry::{BoxAnchor, BoxPose, BoxSize, PaddleGeometry};

/// One simulated box.
#[derive(Debug)]
pub(super) struct SimBox {
    pub(super) body: RigidBodyHandle,
    pub(super) collider: ColliderHandle,
    pub(super) anchor: BoxAnchor,
    pub(super) size: BoxSize,
    friction: TableFriction,
    inv_mass: f64,
    inv_inertia: f64,
}

/// Inserts a dynamic box whose body frame is the box's centre frame, with
/// its centre of mass at the centre of friction.
pub(super) fn insert_box(
    rapier: &mut RapierWorld,
    pose: &BoxPose,
    size: &BoxSize,
    physics: &BoxPhysics,
    contact_friction: f64,
    quadrature_points: usize,
) -> SimBox {
    let half = size.half_extents();
    let c = physics.centre_of_friction_m;
    let m = physics.mass_kg;
    // Inertia about the centre of mass: a uniform box's about its centre,
    // moved by the parallel-axis theorem to the offset centre of mass.
    let inertia = m * (size.width_m.powi(2) + size.depth_m.powi(2)) / 12.0 - m * c.norm_squared();
    let body = rapier.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(to_rapier_pose(&pose.world_from_centre(size)))
            .can_sleep(false),
    );
    let collider = rapier.insert_collider(
        ColliderBuilder::cuboid(half.x, half.y)
            .mass_properties(MassProperties::new(to_rapier_vector(&c), m, inertia))
            .friction(contact_friction)
            .restitution(0.0),
        Some(body),
    );
    SimBox {
        body,
        collider,
        anchor: pose.anchor,
        size: *size,
        friction: TableFriction::new(size, &c, m, physics.table_friction, quadrature_points),
        inv_mass: 1.0 / m,
        inv_inertia: 1.0 / inertia,
    }
}

/// Applies one physics step's table friction impulse to a box.
pub(super) fn apply_table_friction(rapier: &mut RapierWorld, sim_box: &SimBox, h: f64) {
    let Some(body) = rapier.bodies.get_mut(sim_box.body) else {
        return;
    };
    let rotation = from_rapier_pose(body.position()).rotation;
    let linvel = from_rapier_vector(body.linvel());
    let (impulse, angular) = sim_box.friction.impulse(
        &rotation,
        &linvel,
        body.angvel(),
        sim_box.inv_mass,
        sim_box.inv_inertia,
        h,
    );
    if impulse != Vector2::zeros() || angular != 0.0 {
        body.apply_impulse(to_rapier_vector(&impulse), true);
        body.apply_torque_impulse(angular, true);
    }
}

/// Inserts the paddle: a position-based kinematic body whose frame is the
/// paddle frame (origin at the tip), with its footprint behind the tip.
pub(super) fn insert_paddle(
    rapier: &mut RapierWorld,
    paddle: &PaddleGeometry,
    tip: &Point2<f64>,
    contact_friction: f64,
) -> (RigidBodyHandle, ColliderHandle) {
    let body = rapier.insert_body(
        RigidBodyBuilder::kinematic_position_based().translation(to_rapier_point(tip)),
    );
    let collider = rapier.insert_collider(
        ColliderBuilder::cuboid(0.5 * paddle.width_m, 0.5 * paddle.length_m)
            .translation(to_rapier_vector(&paddle.centre_in_paddle()))
            .friction(contact_friction),
        Some(body),
    );
    (body, collider)
}
