//! The physics of one BipedalWalker episode on rapier2d: the terrain's edges and boxes on one
//! fixed body, the hull and its four links as one multibody with motorised, limited hinges,
//! Box2D's contact rule, the lidar, and placing the walker at a pose.

use super::contacts::{ContactList, AABB_MARGIN};
use super::terrain::{terrain_x, Terrain};
use super::*;
use crate::envs::box2d::{physics_world, seat_multibody, SKIN, TOUCH_DISTANCE};
use rapier2d::prelude::*;

const TERRAIN_GROUP: Group = Group::GROUP_1;
const WALKER_GROUP: Group = Group::GROUP_6;

/// Gymnasium's `i` of each leg: legs[0..2] hang on side −1, legs[2..4] on side +1.
pub(super) const LEG_SIDES: [f32; 2] = [-1.0, 1.0];

/// Where the walker is: the hull as Box2D has it (body origin x, y, angle; centre-of-mass
/// velocity vx, vy; angular velocity) and each joint's angle and speed (hip 1, knee 1, hip 2,
/// knee 2).
#[derive(Clone, Copy, Debug)]
pub(super) struct WalkerPose {
    pub(super) hull: [f32; 6],
    pub(super) joints: [[f32; 2]; 4],
}

impl WalkerPose {
    /// Gymnasium's start as Box2D leaves it once the walker is assembled: Gymnasium creates the
    /// legs 2·|LEG_DOWN| above their hinges, the knees outside their limits and the feet in the
    /// ground, and Box2D's solver pulls the joints together over reset's step and the next one,
    /// folding the knees. This is the mean over seeds 0-99 of Box2D's walker after that second
    /// step (`tests/fixtures/make_bipedal_fixtures.py`, `start`: every entry's spread across
    /// seeds is below 0.004 but for the joint speeds, 0.01-0.05), with `push` the hull's speed
    /// from the episode's random push.
    pub(super) fn start(push: f32) -> Self {
        let x = (TERRAIN_STEP * TERRAIN_STARTPAD as f64 / 2.0) as f32 - 0.0186;
        WalkerPose {
            hull: [x, 5.7325, -0.0052, push - 0.0303, -0.0163, 0.0001],
            joints: [[0.4356, 0.2734], [-0.8844, -0.5166], [0.3383, 0.2841], [-0.8828, -0.5380]],
        }
    }
}

/// The physics of one episode.
pub(super) struct World {
    pub(super) w: PhysicsWorld,
    /// The terrain's colliders.
    pub(super) ground: TerrainColliders,
    pub(super) hull: RigidBodyHandle,
    /// Gymnasium's `legs`: upper 1, lower 1, upper 2, lower 2.
    pub(super) legs: [RigidBodyHandle; 4],
    pub(super) hull_collider: ColliderHandle,
    pub(super) leg_colliders: [ColliderHandle; 4],
    /// Gymnasium's `joints`: hip 1, knee 1, hip 2, knee 2.
    joints: [MultibodyJointHandle; 4],
    /// Box2D's contacts of the hull, lower leg 1 and lower leg 2 (`contacts.rs`).
    pub(super) contacts: [ContactList; 3],
    /// Steps taken in this world.
    steps: u32,
}

/// Terrain in Box2D's proximity of one part, at most this many.
const PROXIMITY: usize = 16;

/// `p` + R(angle)·HULL_COM: the hull's centre of mass from Box2D's body origin (and back with −).
pub(super) fn shift_by_com(p: [f32; 2], angle: f32, sign: f32) -> [f32; 2] {
    let (s, c) = angle.sin_cos();
    [p[0] + sign * (c * HULL_COM[0] - s * HULL_COM[1]), p[1] + sign * (s * HULL_COM[0] + c * HULL_COM[1])]
}

/// The hull polygon in the hull body's frame, whose origin is the centre of mass.
pub(super) fn hull_polygon() -> Vec<Vector> {
    let s = SCALE as f32;
    HULL_POLY.iter().map(|(x, y)| Vector::new(x / s - HULL_COM[0], y / s - HULL_COM[1])).collect()
}

/// Terrain colliders: Box2D's friction 2.5, multiplied with each body's own (Box2D's mix is
/// `sqrt(f1 f2)`, which the bodies carry).
fn terrain_collider(shape: ColliderBuilder) -> ColliderBuilder {
    shape
        .friction(1.0)
        .friction_combine_rule(CoefficientCombineRule::Multiply)
        .restitution(0.0)
        .density(0.0)
        .contact_skin(SKIN)
        .collision_groups(InteractionGroups::new(TERRAIN_GROUP, Group::ALL, InteractionTestMode::And))
}

/// The terrain's colliders, found by x without the broad phase (which rapier fills only in a
/// step, and a set state needs its contacts and lidar before one).
pub(super) struct TerrainColliders {
    /// Surface edge `i` runs from point `i` to `i + 1`.
    edges: Vec<ColliderHandle>,
    /// The boxes and their x extents.
    boxes: Vec<(ColliderHandle, f32, f32)>,
}

impl TerrainColliders {
    /// The terrain colliders that reach into `[x0, x1]`.
    fn near(&self, x0: f32, x1: f32) -> impl Iterator<Item = ColliderHandle> + '_ {
        let cell = |x: f32| (x as f64 / TERRAIN_STEP).floor().clamp(0.0, (TERRAIN_LENGTH - 2) as f64) as usize;
        let (i0, i1) = (cell(x0), cell(x1));
        self.edges[i0..=i1]
            .iter()
            .copied()
            .chain(self.boxes.iter().filter(move |b| b.1 <= x1 && b.2 >= x0).map(|b| b.0))
    }
}

/// The terrain: its surface edges and its boxes, on one fixed body.
fn insert_terrain(w: &mut PhysicsWorld, terrain: &Terrain) -> TerrainColliders {
    let body = w.bodies.insert(RigidBodyBuilder::fixed());
    // each collider's user data is its place in Box2D's proxy order: Gymnasium creates the
    // boxes while it generates the terrain, the edges after
    let n_boxes = terrain.boxes.len();
    let edges = (0..TERRAIN_LENGTH - 1)
        .map(|i| {
            let a = Vector::new(terrain_x(i), terrain.y[i]);
            let b = Vector::new(terrain_x(i + 1), terrain.y[i + 1]);
            let edge = terrain_collider(ColliderBuilder::segment(a, b)).user_data((n_boxes + i) as u128);
            w.colliders.insert_with_parent(edge, body, &mut w.bodies)
        })
        .collect();
    let boxes = terrain
        .boxes
        .iter()
        .enumerate()
        .map(|(k, corners)| {
            let points: Vec<Vector> = corners.iter().map(|p| Vector::new(p[0], p[1])).collect();
            let shape = ColliderBuilder::convex_hull(&points).expect("terrain boxes have area").user_data(k as u128);
            let handle = w.colliders.insert_with_parent(terrain_collider(shape), body, &mut w.bodies);
            let xs = corners.map(|p| p[0]);
            (
                handle,
                xs.iter().copied().fold(f32::INFINITY, f32::min),
                xs.iter().copied().fold(f32::NEG_INFINITY, f32::max),
            )
        })
        .collect();
    TerrainColliders { edges, boxes }
}

/// A walker collider: Box2D's friction mixed with the ground's, no restitution, colliding with
/// the terrain only.
fn walker_collider(shape: ColliderBuilder, density: f32, friction: f32) -> ColliderBuilder {
    shape
        .density(density)
        .friction((friction * FRICTION).sqrt())
        .restitution(0.0)
        .contact_skin(SKIN)
        .collision_groups(InteractionGroups::new(WALKER_GROUP, TERRAIN_GROUP, InteractionTestMode::And))
}

/// A motorised hinge: anchors in the parent's and the child's frames, the limits, and the
/// child's frame turned by `reference` (Box2D measures the angle from the creation angles).
fn hinge(anchor1: Vector, anchor2: Vector, limits: [f32; 2], reference: f32) -> GenericJoint {
    let mut joint = RevoluteJointBuilder::new()
        .local_anchor1(anchor1)
        .limits([limits[0] - ANGULAR_SLOP, limits[1] + ANGULAR_SLOP])
        .motor_model(MotorModel::ForceBased)
        .motor_velocity(0.0, MOTOR_GAIN)
        .motor_max_force(0.0)
        .build();
    joint.data.set_local_frame2(Pose::new(anchor2, -reference));
    joint.data
}

impl World {
    /// The world of `terrain` with the walker at `pose`.
    pub(super) fn build(terrain: &Terrain, pose: &WalkerPose) -> World {
        let mut w = physics_world(-10.0, FPS, SUBSTEPS);
        let ground = insert_terrain(&mut w, terrain);
        let body = || RigidBodyBuilder::dynamic().can_sleep(false);
        let hull = w.bodies.insert(body());
        let hull_shape = ColliderBuilder::convex_hull(&hull_polygon()).expect("the hull polygon is convex");
        let hull_collider =
            w.colliders.insert_with_parent(walker_collider(hull_shape, 5.0, HULL_FRICTION), hull, &mut w.bodies);
        let mut legs = [hull; 4];
        let mut leg_colliders = [hull_collider; 4];
        let mut joints = [MultibodyJointHandle::invalid(); 4];
        for (side, i) in LEG_SIDES.into_iter().enumerate() {
            let (upper, lower) = (w.bodies.insert(body()), w.bodies.insert(body()));
            let upper_shape = ColliderBuilder::cuboid(LEG_W / 2.0, LEG_H / 2.0);
            let lower_shape = ColliderBuilder::cuboid(0.8 * LEG_W / 2.0, LEG_H / 2.0);
            let c_up =
                w.colliders.insert_with_parent(walker_collider(upper_shape, 1.0, LEG_FRICTION), upper, &mut w.bodies);
            let c_lo =
                w.colliders.insert_with_parent(walker_collider(lower_shape, 1.0, LEG_FRICTION), lower, &mut w.bodies);
            // Box2D's hip sits at (0, LEG_DOWN) of the hull's body origin, HULL_COM from rapier's
            let hip = hinge(
                Vector::new(-HULL_COM[0], LEG_DOWN - HULL_COM[1]),
                Vector::new(0.0, LEG_H / 2.0),
                HIP_LIMITS,
                i * HIP_REFERENCE_ANGLE,
            );
            let knee = hinge(Vector::new(0.0, -LEG_H / 2.0), Vector::new(0.0, LEG_H / 2.0), KNEE_LIMITS, 0.0);
            let tree = "the walker's links form a tree";
            joints[2 * side] = w.multibody_joints.insert(hull, upper, hip, true).expect(tree);
            joints[2 * side + 1] = w.multibody_joints.insert(upper, lower, knee, true).expect(tree);
            (legs[2 * side], legs[2 * side + 1]) = (upper, lower);
            (leg_colliders[2 * side], leg_colliders[2 * side + 1]) = (c_up, c_lo);
        }
        let contacts = [ContactList::default(); 3];
        let mut world = World { w, ground, hull, legs, hull_collider, leg_colliders, joints, contacts, steps: 0 };
        world.seat(pose);
        world
    }

    /// The hull's link (the multibody's root) and the multibody.
    fn multibody(&self) -> &Multibody {
        let link = self.w.multibody_joints.rigid_body_link(self.hull).expect("the hull is a multibody link");
        self.w.multibody_joints.get_multibody(link.multibody).expect("the walker's multibody")
    }

    /// The assembly index (first generalized coordinate) of body `h`'s joint.
    fn assembly(&self, h: RigidBodyHandle) -> usize {
        let link = self.w.multibody_joints.rigid_body_link(h).expect("a walker link");
        self.multibody().link(link.id).expect("a link").assembly_id()
    }

    /// Put the walker at `pose`: the hull's free joint and each hinge.
    fn seat(&mut self, pose: &WalkerPose) {
        let [x, y, angle, vx, vy, omega] = pose.hull;
        let com = shift_by_com([x, y], angle, 1.0);
        let hinges: [(RigidBodyHandle, [f32; 2]); 4] = std::array::from_fn(|k| (self.legs[k], pose.joints[k]));
        seat_multibody(&mut self.w, self.hull, [com[0], com[1], angle, vx, vy, omega], &hinges);
    }

    /// The walker's pose now: the hull from its body (converted to Box2D's origin) and the
    /// multibody's velocities (the bodies' own lag one substep behind after a step), each
    /// joint's angle and speed from its coordinate.
    pub(super) fn pose(&self) -> WalkerPose {
        let mb = self.multibody();
        let v = mb.generalized_velocity();
        let r = self.assembly(self.hull);
        let b = &self.w.bodies[self.hull];
        let o = self.hull_origin();
        let hull = [o[0], o[1], b.rotation().angle(), v[r], v[r + 1], v[r + 2]];
        let joints = self.legs.map(|h| {
            let link = self.w.multibody_joints.rigid_body_link(h).expect("a walker link");
            let l = mb.link(link.id).expect("a link");
            [l.joint().coords().z, v[l.assembly_id()]]
        });
        WalkerPose { hull, joints }
    }

    /// Box2D's body origin of the hull (the polygon's (0, 0)).
    pub(super) fn hull_origin(&self) -> [f32; 2] {
        let b = &self.w.bodies[self.hull];
        let t = b.translation();
        shift_by_com([t.x, t.y], b.rotation().angle(), -1.0)
    }

    /// Joint `k`'s motor: target `speed` (rad/s) within `max_torque` (N·m).
    pub(super) fn drive(&mut self, k: usize, speed: f32, max_torque: f32) {
        let (mb, id) = self.w.multibody_joints.get_mut(self.joints[k]).expect("a walker joint");
        let joint = &mut mb.link_mut(id).expect("a link").joint.data;
        joint.set_motor_velocity(JointAxis::AngX, speed, MOTOR_GAIN);
        joint.set_motor_max_force(JointAxis::AngX, max_torque);
    }

    /// The hull's and the lower legs' colliders, in `contacts`' order.
    fn tracked(&self) -> [ColliderHandle; 3] {
        [self.hull_collider, self.leg_colliders[1], self.leg_colliders[3]]
    }

    /// The terrain in Box2D's broad-phase proximity of collider `c` (fat AABBs overlapping) and
    /// whether each touches it (within the touching distance), written to `out`; their number.
    fn proximity(&self, c: ColliderHandle, out: &mut [(u32, bool); PROXIMITY]) -> usize {
        let w = &self.w;
        let collider = &w.colliders[c];
        let pose = *w.bodies[collider.parent().expect("the walker's colliders have bodies")].position()
            * *collider.position_wrt_parent().expect("attached");
        let fat = collider.shape().compute_aabb(&pose).loosened(2.0 * AABB_MARGIN);
        let mut n = 0;
        for g in self.ground.near(fat.mins.x, fat.maxs.x) {
            let g = &w.colliders[g];
            if n == PROXIMITY || !g.compute_aabb().intersects(&fat) {
                continue;
            }
            let touching = rapier2d::parry::query::distance(&pose, collider.shape(), g.position(), g.shape())
                .is_ok_and(|d| d.distance < TOUCH_DISTANCE);
            out[n] = (g.user_data as u32, touching);
            n += 1;
        }
        n
    }

    /// One step as Box2D takes it: the contacts updated at the step's start, the physics, the
    /// contacts that began within the step. Returns whether a hull contact began.
    pub(super) fn step(&mut self) -> bool {
        self.steps += 1;
        let mut hull_began = false;
        let mut near = [(0u32, false); PROXIMITY];
        for (k, c) in self.tracked().into_iter().enumerate() {
            let n = self.proximity(c, &mut near);
            hull_began |= self.contacts[k].collide(self.steps, &near[..n]) && k == 0;
        }
        self.w.step();
        for (k, c) in self.tracked().into_iter().enumerate() {
            let (w, contacts) = (&self.w, &mut self.contacts[k]);
            let pushed = |terrain: u32| {
                w.narrow_phase.contact_pairs_with(c).any(|pair| {
                    let other = if pair.collider1 == c { pair.collider2 } else { pair.collider1 };
                    w.colliders[other].user_data as u32 == terrain
                        && pair.manifolds().iter().any(|m| m.points.iter().any(|p| p.data.impulse > 0.0))
                })
            };
            hull_began |= contacts.impacts(pushed) && k == 0;
        }
        hull_began
    }

    /// The fraction of the ray `from → to` to its nearest terrain hit (1 without one).
    pub(super) fn lidar(&self, from: [f32; 2], to: [f32; 2]) -> f32 {
        let ray = Ray::new(Vector::new(from[0], from[1]), Vector::new(to[0] - from[0], to[1] - from[1]));
        self.ground
            .near(from[0].min(to[0]), from[0].max(to[0]))
            .filter_map(|g| {
                let g = &self.w.colliders[g];
                g.shape().cast_ray(g.position(), &ray, 1.0, true)
            })
            .fold(1.0, f32::min)
    }
}
