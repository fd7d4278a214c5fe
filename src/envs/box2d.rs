//! What the rapier2d ports of Gymnasium's Box2D envs (LunarLander, BipedalWalker) share:
//! Box2D's step as rapier runs it, Box2D's contact skin and slop, its unwrapped body angles,
//! polygon centroids (rapier's multibody roots turn about the body origin, so a Box2D body
//! whose origin is not its centre of mass sits at its centroid here).

use rapier2d::prelude::*;

/// Box2D's polygon skin (`b2_polygonRadius` = 2 linear slops); edges have it too.
pub(crate) const SKIN: f32 = 0.01;
/// Box2D's linear slop (`b2_linearSlop`): it rests bodies that far inside their skins.
pub(crate) const LINEAR_SLOP: f32 = 0.005;
/// A body touches the ground within both skins and the slop: Box2D flags a contact at 2 skins
/// and rests it one slop inside them; rapier rests it at 2 skins (measured 0.0203).
pub(crate) const TOUCH_DISTANCE: f32 = 2.0 * SKIN + LINEAR_SLOP;
/// Box2D's step is one symplectic Euler step of many solver iterations (Gymnasium runs 180
/// velocity and 60 position iterations); rapier's substeps each take these iterations. One
/// substep is Box2D's step exactly in free flight (substeps integrate gravity more exactly than
/// Box2D does; at 16 substeps LunarLander fell 2 mm per step behind Box2D's), which is what
/// LunarLander needs. A multibody standing on a contact needs two (BipedalWalker): rapier
/// integrates positions from its biased pass, which solves no friction, and re-anchors a
/// contact's friction only at the next substep, so with one substep a planted foot creeps
/// however high its friction (the scripted walker's supporting foot: 16 mm back in 40 steps,
/// at μ = 0.3 and at μ = 3 alike, where Box2D's holds to 0.4 mm). Each env says how many.
const VELOCITY_ITERATIONS: usize = 30;
const STABILIZATION_ITERATIONS: usize = 10;

/// A rapier world with Box2D's step at `fps`: `substeps` substeps of many solver iterations.
pub(crate) fn physics_world(gravity: f32, fps: f64, substeps: usize) -> PhysicsWorld {
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::new(0.0, gravity);
    let p = &mut w.integration_parameters;
    p.dt = (1.0 / fps) as f32;
    p.num_solver_iterations = substeps;
    p.num_internal_pgs_iterations = VELOCITY_ITERATIONS;
    p.num_internal_stabilization_iterations = STABILIZATION_ITERATIONS;
    w
}

/// An angle in (−π, π].
pub(crate) fn wrap_angle(a: f32) -> f32 {
    let t = std::f32::consts::TAU;
    a - t * ((a + std::f32::consts::PI) / t).floor()
}

/// Box2D's body angle is unwrapped (no ±π jump): `previous` moved by the wrapped turn to
/// rapier's angle `now`.
pub(crate) fn unwrap_angle(previous: f64, now: f32) -> f64 {
    let tau = std::f64::consts::TAU;
    let delta = now as f64 - previous.rem_euclid(tau);
    previous + (delta + std::f64::consts::PI).rem_euclid(tau) - std::f64::consts::PI
}

/// The centroid of a polygon given in pixels, in metres at `scale` pixels per metre.
pub(crate) const fn polygon_centroid<const N: usize>(p: &[(f32, f32); N], scale: f32) -> [f32; 2] {
    let (mut area2, mut cx, mut cy) = (0.0f32, 0.0f32, 0.0f32);
    let mut i = 0;
    while i < N {
        let (a, b) = (p[i], p[(i + 1) % N]);
        let cross = a.0 * b.1 - b.0 * a.1;
        area2 += cross;
        cx += (a.0 + b.0) * cross;
        cy += (a.1 + b.1) * cross;
        i += 1;
    }
    [cx / (3.0 * area2) / scale, cy / (3.0 * area2) / scale]
}

/// Put a multibody at a pose: its root, a free body, at `root` = (x, y, angle) of the body
/// (its centre of mass) and (vx, vy, angular velocity); each hinge link in `hinges` at its
/// joint (angle, rate). rapier's multibody keeps its own coordinates and velocities and moves
/// the bodies from them; its root's default damping is turned off (Box2D's bodies have none).
pub(crate) fn seat_multibody(
    w: &mut PhysicsWorld,
    root_body: RigidBodyHandle,
    root: [f32; 6],
    hinges: &[(RigidBodyHandle, [f32; 2])],
) {
    let link = |h: RigidBodyHandle| *w.multibody_joints.rigid_body_link(h).expect("a multibody link");
    let root_link = link(root_body);
    let hinge_links: Vec<_> = hinges.iter().map(|(h, joint)| (link(*h), *joint)).collect();
    let mb = w.multibody_joints.get_multibody_mut(root_link.multibody).expect("a multibody");
    let assembly = |mb: &Multibody, id: usize| mb.link(id).expect("a link").assembly_id();
    let mut coords = vec![0.0; mb.ndofs()];
    let mut velocity = vec![0.0; mb.ndofs()];
    let r = assembly(mb, root_link.id);
    coords[r..r + 3].copy_from_slice(&root[..3]);
    velocity[r..r + 3].copy_from_slice(&root[3..]);
    for (l, joint) in &hinge_links {
        let a = assembly(mb, l.id);
        (coords[a], velocity[a]) = (joint[0], joint[1]);
    }
    // displacements from the coordinates it has now: (x, y, angle) of the free joint, the angle
    // of a hinge
    for l in mb.links() {
        let (a, c) = (l.assembly_id(), l.joint().coords());
        match l.joint().ndofs() {
            1 => coords[a] -= c.z,
            n => (0..n).for_each(|d| coords[a + d] -= c[d]),
        }
    }
    mb.apply_displacements(&coords);
    mb.generalized_velocity_mut().copy_from_slice(&velocity);
    // rapier damps a multibody's free root (0.1 /s on its rotation)
    mb.damping_mut().fill(0.0);
    mb.forward_kinematics(&w.bodies, false);
    mb.update_rigid_bodies(&mut w.bodies, true);
}

/// The area of a polygon given in pixels, in m² at `scale` pixels per metre.
pub(crate) const fn polygon_area<const N: usize>(p: &[(f32, f32); N], scale: f32) -> f32 {
    let mut area2 = 0.0f32;
    let mut i = 0;
    while i < N {
        let (a, b) = (p[i], p[(i + 1) % N]);
        area2 += a.0 * b.1 - b.0 * a.1;
        i += 1;
    }
    area2 / 2.0 / (scale * scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_wrap_and_unwrap_as_box2d_keeps_them() {
        assert!((wrap_angle(3.5) - (3.5 - std::f32::consts::TAU)).abs() < 1e-6);
        // turning past π keeps counting: 3.0 then rapier's −3.0 is 2π − 6 further on
        let a = unwrap_angle(3.0, -3.0);
        assert!((a - (std::f64::consts::TAU - 3.0)).abs() < 1e-6, "{a}");
        assert!((unwrap_angle(-0.2, 0.1) - 0.1).abs() < 1e-7);
    }

    #[test]
    fn the_centroid_and_area_of_a_box() {
        let c = polygon_centroid(&[(0.0, 0.0), (30.0, 0.0), (30.0, 60.0), (0.0, 60.0)], 30.0);
        assert!((c[0] - 0.5).abs() < 1e-6 && (c[1] - 1.0).abs() < 1e-6, "{c:?}");
        assert!((polygon_area(&[(0.0, 0.0), (30.0, 0.0), (30.0, 60.0), (0.0, 60.0)], 30.0) - 2.0).abs() < 1e-6);
    }
}
