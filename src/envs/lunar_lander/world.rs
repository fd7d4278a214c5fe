//! The physics of one LunarLander episode on rapier2d: the moon's edges, the hull and its two
//! legs on motorised multibody hinges, Box2D's contact rule, and placing the lander at a pose.

use super::*;

/// Time each body has been below Box2D's sleep tolerances.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct SleepClock {
    pub(super) t: [f32; 3],
}

/// The physics of one episode.
pub(super) struct World {
    pub(super) w: PhysicsWorld,
    pub(super) lander: RigidBodyHandle,
    pub(super) legs: [RigidBodyHandle; 2],
    pub(super) hull_collider: ColliderHandle,
    pub(super) leg_colliders: [ColliderHandle; 2],
    /// The moon's edges: the bottom of the viewport and the terrain chunks.
    pub(super) ground: [ColliderHandle; CHUNKS],
    /// Their bounding boxes (the moon never moves).
    ground_boxes: [Aabb; CHUNKS],
}

impl World {
    /// (vx, vy, angular velocity) of the hull, legs[0] and legs[1] now. The multibody holds them
    /// as generalized velocities; the bodies' own velocities lag one substep behind after a step
    /// (rapier writes them back before the last substep's solve).
    pub(super) fn velocities(&self) -> [[f32; 3]; 3] {
        Self::velocities_in(&self.w, self.lander, self.legs)
    }

    pub(super) fn velocities_in(
        w: &PhysicsWorld,
        lander: RigidBodyHandle,
        legs: [RigidBodyHandle; 2],
    ) -> [[f32; 3]; 3] {
        let mut out = [[0.0; 3]; 3];
        let link = |h: RigidBodyHandle| w.multibody_joints.rigid_body_link(h).copied().expect("a multibody link");
        let mb = w.multibody_joints.get_multibody(link(lander).multibody).expect("the lander's multibody");
        let v = mb.generalized_velocity();
        let assembly = |h| mb.link(link(h).id).expect("a link").assembly_id();
        let r = assembly(lander);
        out[0] = [v[r], v[r + 1], v[r + 2]];
        let hull = &w.bodies[lander];
        let c_hull = hull.translation();
        let hinge = shift_by_com([c_hull.x, c_hull.y], hull.rotation().angle(), -1.0);
        for (k, leg) in legs.into_iter().enumerate() {
            let w_leg = v[r + 2] + v[assembly(leg)];
            let c = w.bodies[leg].translation();
            // the hinge moves with the hull; the leg turns about the hinge
            let vx = v[r] - v[r + 2] * (hinge[1] - c_hull.y) - w_leg * (c.y - hinge[1]);
            let vy = v[r + 1] + v[r + 2] * (hinge[0] - c_hull.x) + w_leg * (c.x - hinge[0]);
            out[k + 1] = [vx, vy, w_leg];
        }
        out
    }

    /// Box2D's body origin of the hull (the polygon's (0, 0)); rapier's hull body sits at its
    /// centre of mass.
    pub(super) fn hull_origin(b: &RigidBody) -> [f32; 2] {
        let t = b.translation();
        shift_by_com([t.x, t.y], b.rotation().angle(), -1.0)
    }
}

/// `p` + R(angle)·HULL_COM: the hull's centre of mass from Box2D's body origin (and back with −).
pub(super) fn shift_by_com(p: [f32; 2], angle: f32, sign: f32) -> [f32; 2] {
    let (s, c) = angle.sin_cos();
    [p[0] + sign * (c * HULL_COM[0] - s * HULL_COM[1]), p[1] + sign * (s * HULL_COM[0] + c * HULL_COM[1])]
}

/// Gymnasium's `i` of legs[0] and legs[1]: legs[0] hangs on the +x side.
pub(super) const LEG_SIDES: [f32; 2] = [-1.0, 1.0];

/// Box2D's joint limits of leg `i`.
pub(super) fn leg_limits(i: f32) -> [f32; 2] {
    if i < 0.0 {
        [0.9 - 0.5, 0.9]
    } else {
        [-0.9, -0.9 + 0.5]
    }
}

/// Where the lander is: the hull as Box2D has it (body origin x, y, angle; centre-of-mass
/// velocity vx, vy; angular velocity) and each leg's joint angle and rate.
pub(super) struct LanderPose {
    pub(super) hull: [f32; 6],
    pub(super) joints: [[f32; 2]; 2],
}

impl LanderPose {
    /// Gymnasium's start: the hull at the top centre, at rest. Box2D creates each leg at its
    /// reference angle, joint angle 0, outside its limits, and its position solver moves it
    /// inside within the first step without adding velocity; rapier's multibody limit pushes
    /// with velocity and flings one leg to its far limit, spinning the hull at ~1 rad/s. So
    /// the legs start at the limit Box2D moves them to.
    pub(super) fn start() -> Self {
        let at_limit = |i: f32| {
            let [lo, hi] = leg_limits(i);
            if lo > 0.0 {
                lo
            } else {
                hi
            }
        };
        LanderPose {
            hull: [VIEWPORT_W / SCALE / 2.0, VIEWPORT_H / SCALE, 0.0, 0.0, 0.0, 0.0],
            joints: LEG_SIDES.map(|i| [at_limit(i), 0.0]),
        }
    }
}

/// Put the lander at `pose`: the hull's free joint and each leg's hinge.
fn seat(w: &mut PhysicsWorld, lander: RigidBodyHandle, legs: [RigidBodyHandle; 2], pose: &LanderPose) {
    let [x, y, angle, vx, vy, omega] = pose.hull;
    let com = shift_by_com([x, y], angle, 1.0);
    let hinges = [(legs[0], pose.joints[0]), (legs[1], pose.joints[1])];
    super::super::box2d::seat_multibody(w, lander, [com[0], com[1], angle, vx, vy, omega], &hinges);
}

/// The hull polygon in the hull body's frame, whose origin is the centre of mass.
pub(super) fn hull_polygon() -> Vec<Vector> {
    LANDER_POLY.iter().map(|(x, y)| Vector::new(x / SCALE - HULL_COM[0], y / SCALE - HULL_COM[1])).collect()
}

pub(super) fn chunk_x(i: usize) -> f32 {
    W / (CHUNKS - 1) as f32 * i as f32
}

/// The moon: the bottom of the viewport and the terrain's edges, on one fixed body.
fn insert_ground(w: &mut PhysicsWorld, smooth_y: &[f32; CHUNKS]) -> [ColliderHandle; CHUNKS] {
    let ground_groups = InteractionGroups::new(GROUND_GROUP, Group::ALL, InteractionTestMode::And);
    let moon = w.bodies.insert(RigidBodyBuilder::fixed());
    let edge = |a: Vector, b: Vector| {
        ColliderBuilder::segment(a, b)
            .friction(0.1)
            .restitution(0.0)
            .density(0.0)
            .contact_skin(SKIN)
            .collision_groups(ground_groups)
    };
    let mut ground = [ColliderHandle::invalid(); CHUNKS];
    ground[0] = w.colliders.insert_with_parent(edge(Vector::new(0.0, 0.0), Vector::new(W, 0.0)), moon, &mut w.bodies);
    for i in 0..CHUNKS - 1 {
        let (p1, p2) = (Vector::new(chunk_x(i), smooth_y[i]), Vector::new(chunk_x(i + 1), smooth_y[i + 1]));
        ground[i + 1] = w.colliders.insert_with_parent(edge(p1, p2), moon, &mut w.bodies);
    }
    ground
}

/// A dynamic body whose pose comes from the multibody (`seat`).
fn lander_body() -> RigidBodyBuilder {
    RigidBodyBuilder::dynamic().can_sleep(false)
}

/// The hull's body and collider.
fn insert_hull(w: &mut PhysicsWorld) -> (RigidBodyHandle, ColliderHandle) {
    let lander = w.bodies.insert(lander_body());
    let collider = w.colliders.insert_with_parent(
        ColliderBuilder::convex_hull(&hull_polygon())
            .expect("the lander polygon is convex")
            .density(5.0)
            .friction(0.1)
            .restitution(0.0)
            .contact_skin(SKIN)
            .collision_groups(InteractionGroups::new(LANDER_GROUP, GROUND_GROUP, InteractionTestMode::And)),
        lander,
        &mut w.bodies,
    );
    (lander, collider)
}

/// Leg `i` (−1 or +1): its body, its collider, and its motorised hinge on the hull.
fn insert_leg(w: &mut PhysicsWorld, lander: RigidBodyHandle, i: f32) -> (RigidBodyHandle, ColliderHandle) {
    let leg = w.bodies.insert(lander_body());
    // Box2D mixes friction as sqrt(0.2 * 0.1); rapier averages with the ground's 0.1
    let leg_friction = 2.0 * (0.2f32 * 0.1).sqrt() - 0.1;
    let collider = w.colliders.insert_with_parent(
        ColliderBuilder::cuboid(LEG_W / SCALE, LEG_H / SCALE)
            .density(1.0)
            .friction(leg_friction)
            .restitution(0.0)
            .contact_skin(SKIN)
            .collision_groups(InteractionGroups::new(LEG_GROUP, GROUND_GROUP, InteractionTestMode::And)),
        leg,
        &mut w.bodies,
    );
    let mut joint = RevoluteJointBuilder::new()
        // Box2D's hinge sits at the hull's body origin, HULL_COM below rapier's
        .local_anchor1(Vector::new(-HULL_COM[0], -HULL_COM[1]))
        .limits(leg_limits(i))
        .motor_model(MotorModel::ForceBased)
        .motor_velocity(0.3 * i, MOTOR_GAIN)
        .motor_max_force(LEG_SPRING_TORQUE)
        .build();
    // Box2D measures the joint angle from the angle the leg was created at (its reference
    // angle, i · 0.05): the leg's joint frame is turned by it
    joint
        .data
        .set_local_frame2(Pose::new(Vector::new(i * LEG_AWAY / SCALE, LEG_DOWN / SCALE), -i * LEG_REFERENCE_ANGLE));
    w.multibody_joints.insert(lander, leg, joint, true).expect("the lander and its legs form a tree");
    (leg, collider)
}

impl World {
    /// The world of the terrain `smooth_y` with the lander at `pose`.
    pub(super) fn build(gravity: f32, smooth_y: &[f32; CHUNKS], pose: &LanderPose) -> World {
        let mut w = super::super::box2d::physics_world(gravity, FPS, SUBSTEPS);
        let ground = insert_ground(&mut w, smooth_y);
        let (lander, hull_collider) = insert_hull(&mut w);
        let mut legs = [lander; 2];
        let mut leg_colliders = [hull_collider; 2];
        for (k, i) in LEG_SIDES.into_iter().enumerate() {
            (legs[k], leg_colliders[k]) = insert_leg(&mut w, lander, i);
        }
        seat(&mut w, lander, legs, pose);
        let ground_boxes = ground.map(|g| w.colliders[g].compute_aabb());
        World { w, lander, legs, hull_collider, leg_colliders, ground, ground_boxes }
    }

    /// Whether collider `c` touched the ground in the step just taken: Box2D flags a contact
    /// when it begins in a step (at the step's start or, for a fast body, at its time of impact)
    /// and unflags it only at the next step's start. Here: a contact with the ground pushed it
    /// during the step, or it lies within Box2D's touching distance at the pose after the step
    /// (rapier's manifolds are those found before the step moved the bodies).
    pub(super) fn touching(&self, c: ColliderHandle) -> bool {
        let w = &self.w;
        let pushed = w
            .narrow_phase
            .contact_pairs_with(c)
            .any(|p| p.manifolds().iter().any(|m| m.points.iter().any(|pt| pt.data.impulse > 0.0)));
        if pushed {
            return true;
        }
        let collider = &w.colliders[c];
        let body = &w.bodies[collider.parent().expect("the lander's colliders have bodies")];
        let pose = *body.position() * *collider.position_wrt_parent().expect("attached");
        // a ground edge whose box is farther than the touching distance from the collider's
        // box is farther from the collider too: only the edges near it are measured
        let near = collider.shape().compute_aabb(&pose).loosened(TOUCH_DISTANCE);
        self.ground.iter().zip(&self.ground_boxes).any(|(g, g_box)| {
            let g = &w.colliders[*g];
            g_box.intersects(&near)
                && rapier2d::parry::query::distance(&pose, collider.shape(), g.position(), g.shape())
                    .is_ok_and(|d| d.distance < TOUCH_DISTANCE)
        })
    }
}
