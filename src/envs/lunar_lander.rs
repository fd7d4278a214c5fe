//! LunarLander-v3 (discrete) and LunarLanderContinuous-v3, ported from Gymnasium 1.x
//! `lunar_lander.py` onto rapier2d instead of Box2D.
//!
//! The world, terrain, bodies, joints, engines, observation and reward are Gymnasium's, with
//! their constants. Where rapier differs from Box2D, this file does what Box2D does:
//! - *Step*: Box2D's step is one symplectic Euler step (Gymnasium: 180 velocity and 60 position
//!   iterations); here one rapier substep with `VELOCITY_ITERATIONS` and
//!   `STABILIZATION_ITERATIONS`, so a free flight follows Box2D's trajectory to the digits the
//!   observation shows (tests/lunar_lander.rs against Box2D drops). Per-step engine impulses
//!   are forces for that one step, cleared after it, as Box2D clears its forces.
//! - *Legs*: rapier's impulse joints build no motor row on an axis that also has a limit, so
//!   the legs hang on multibody (reduced-coordinate) revolute joints, which take both; the
//!   motor is a force-based velocity motor with a gain (`MOTOR_GAIN`) that makes it as rigid
//!   as Box2D's, capped at Box2D's 40 N·m. The joint angle is measured from Box2D's reference
//!   angle (each leg's angle at creation, i · 0.05). Box2D creates the legs outside their
//!   limits and moves them in without velocity; rapier's limit would fling one leg and spin
//!   the hull, so the legs start at the limit instead (`LanderPose::start`).
//! - *Hull frame*: a multibody root turns about its body origin, not its centre of mass
//!   (measured: a spinning hull's centre of mass circled the origin), so the rapier hull body
//!   sits at the polygon's centroid (`HULL_COM`) and positions are converted to Box2D's body
//!   origin for the observation, the engines and the state.
//! - *Velocities*: after a step the bodies' velocities lag one substep behind the multibody's
//!   own (rapier writes them back before its last solve); they are read from the multibody.
//! - *Contacts*: Box2D flags a leg (or the hull: game over) when a contact begins in the step,
//!   within the polygons' and edges' skin (0.01 m each), and unflags it at the next step's
//!   start; rapier's manifolds after a step are those found before it moved the bodies. So a
//!   contact counts here if it pushed during the step or if a distance query at the pose after
//!   the step finds the ground within `TOUCH_DISTANCE`. Polygons and edges get Box2D's skin.
//! - *At rest*: Box2D puts an island to sleep after 0.5 s with every body below 0.01 m/s and
//!   2°/s, and Gymnasium ends the episode (+100) when the lander sleeps. rapier's own sleeping
//!   is off here; the same rule runs on the lander and its legs (`SleepClock`).
//! - *Friction mixing*: Box2D mixes `sqrt(f1 f2)`, rapier averages; legs get the friction that
//!   makes the average equal Box2D's mix with the ground (0.1 ground, 0.2 legs: 0.1414).
//! - *Allocation*: rapier's step allocates (~25 times a step: the multibody's dynamic vectors,
//!   its continuous-collision pass, its change tracking); nothing here does.
//! - The exhaust particles are left out of the physics (they never touch the lander); the
//!   scene draws flames instead. The angle is unwrapped as Box2D's is (no ±π jump).

use super::{names, Action, BoxSpace, Dynamics, EnvSpec, Space};
use crate::seeds::Rng;
use crate::scene::{pygame_view, Rgba, Scene, Shape};
use rand::{RngExt, SeedableRng};
use rapier2d::prelude::*;

const FPS: f64 = 50.0;
const SCALE: f32 = 30.0;
const MAIN_ENGINE_POWER: f64 = 13.0;
const SIDE_ENGINE_POWER: f64 = 0.6;
const INITIAL_RANDOM: f64 = 1000.0;
const LANDER_POLY: [(f32, f32); 6] =
    [(-14.0, 17.0), (-17.0, 0.0), (-17.0, -10.0), (17.0, -10.0), (17.0, 0.0), (14.0, 17.0)];
/// The hull polygon's centroid in Box2D's body frame (m).
const HULL_COM: [f32; 2] = polygon_centroid(&LANDER_POLY);
const LEG_AWAY: f32 = 20.0;
const LEG_DOWN: f32 = 18.0;
/// Gymnasium creates leg i (−1, +1) at angle i · 0.05, and Box2D measures the joint from there.
const LEG_REFERENCE_ANGLE: f32 = 0.05;
const LEG_W: f32 = 2.0;
const LEG_H: f32 = 8.0;
const LEG_SPRING_TORQUE: f32 = 40.0;
const SIDE_ENGINE_HEIGHT: f64 = 14.0;
const SIDE_ENGINE_AWAY: f64 = 12.0;
const MAIN_ENGINE_Y_LOCATION: f64 = 4.0;
const VIEWPORT_W: f32 = 600.0;
const VIEWPORT_H: f32 = 400.0;
const W: f32 = VIEWPORT_W / SCALE;
const H: f32 = VIEWPORT_H / SCALE;
const CHUNKS: usize = 11;

/// Box2D's sleep rule: `b2_timeToSleep`, `b2_linearSleepTolerance`, `b2_angularSleepTolerance`.
const TIME_TO_SLEEP: f32 = 0.5;
const LINEAR_SLEEP_TOL: f32 = 0.01;
const ANGULAR_SLEEP_TOL: f32 = 2.0 / 180.0 * std::f32::consts::PI;
/// Box2D's polygon skin (`b2_polygonRadius` = 2 linear slops).
const SKIN: f32 = 0.01;
/// Box2D's linear slop (`b2_linearSlop`): it rests bodies that far inside their skins.
const LINEAR_SLOP: f32 = 0.005;
/// A leg (or the hull) touches the ground within both skins and the slop: Box2D flags a contact
/// at 2 skins and rests it one slop inside them; rapier rests it at 2 skins (measured 0.0203).
const TOUCH_DISTANCE: f32 = 2.0 * SKIN + LINEAR_SLOP;
/// One rapier substep per step with many solver iterations, like Box2D's step (Gymnasium runs
/// 180 velocity and 60 position iterations): the same symplectic Euler step, so free flight
/// follows Box2D's trajectory (substeps integrate gravity more exactly than Box2D does; at 16
/// substeps the lander fell 2 mm per step behind Box2D's).
const SUBSTEPS: usize = 1;
const VELOCITY_ITERATIONS: usize = 30;
const STABILIZATION_ITERATIONS: usize = 10;
/// Gain of the leg motors' velocity term, large enough to act as Box2D's rigid motor row up
/// to its torque cap.
const MOTOR_GAIN: f32 = 1.0e6;

const GROUND_GROUP: Group = Group::GROUP_1;
const LANDER_GROUP: Group = Group::GROUP_5;
const LEG_GROUP: Group = Group::GROUP_6;

/// Options of Gymnasium's constructor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LunarLanderOptions {
    pub continuous: bool,
    /// In (−12, 0).
    pub gravity: f32,
    pub enable_wind: bool,
    pub wind_power: f64,
    pub turbulence_power: f64,
}

impl Default for LunarLanderOptions {
    fn default() -> Self {
        LunarLanderOptions {
            continuous: false,
            gravity: -10.0,
            enable_wind: false,
            wind_power: 15.0,
            turbulence_power: 1.5,
        }
    }
}

impl LunarLanderOptions {
    /// Gymnasium's checks: gravity strictly between −12 and 0 (wind powers are only warned about there).
    pub fn validate(&self) -> Result<(), String> {
        if !(self.gravity > -12.0 && self.gravity < 0.0) {
            return Err(format!("gravity must be between -12 and 0, got {}", self.gravity));
        }
        if !(self.wind_power.is_finite() && self.turbulence_power.is_finite()) {
            return Err("wind_power and turbulence_power must be finite".into());
        }
        Ok(())
    }
}

/// Time each body has been below Box2D's sleep tolerances.
#[derive(Clone, Copy, Debug, Default)]
struct SleepClock {
    t: [f32; 3],
}

/// The physics of one episode.
struct World {
    w: PhysicsWorld,
    lander: RigidBodyHandle,
    legs: [RigidBodyHandle; 2],
    hull_collider: ColliderHandle,
    leg_colliders: [ColliderHandle; 2],
    /// The moon's edges: the bottom of the viewport and the terrain chunks.
    ground: [ColliderHandle; CHUNKS],
}

impl World {
    /// (vx, vy, angular velocity) of the hull, legs[0] and legs[1] now. The multibody holds them
    /// as generalized velocities; the bodies' own velocities lag one substep behind after a step
    /// (rapier writes them back before the last substep's solve).
    fn velocities(&self) -> [[f32; 3]; 3] {
        Self::velocities_in(&self.w, self.lander, self.legs)
    }

    fn velocities_in(w: &PhysicsWorld, lander: RigidBodyHandle, legs: [RigidBodyHandle; 2]) -> [[f32; 3]; 3] {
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
    fn hull_origin(b: &RigidBody) -> [f32; 2] {
        let t = b.translation();
        shift_by_com([t.x, t.y], b.rotation().angle(), -1.0)
    }
}

/// LunarLander on rapier2d.
pub struct LunarLander {
    opts: LunarLanderOptions,
    world: Option<World>,
    /// Terrain: the smoothed heights at the chunk borders, and the helipad.
    smooth_y: [f32; CHUNKS],
    helipad_y: f32,
    /// The stream of engine dispersions, seeded at reset from the env's RNG.
    rng: Rng,
    wind_idx: i64,
    torque_idx: i64,
    game_over: bool,
    leg_contact: [bool; 2],
    awake: bool,
    sleep: SleepClock,
    angle: f64,
    prev_shaping: Option<f64>,
    /// Engine powers of the last step (for the flames of the scene).
    last_main: f64,
    last_side: f64,
    last_dir: f64,
    obs: [f64; 8],
}

/// The centroid of a polygon given in pixels, in metres.
const fn polygon_centroid(p: &[(f32, f32); 6]) -> [f32; 2] {
    let (mut area2, mut cx, mut cy) = (0.0f32, 0.0f32, 0.0f32);
    let mut i = 0;
    while i < p.len() {
        let (a, b) = (p[i], p[(i + 1) % p.len()]);
        let cross = a.0 * b.1 - b.0 * a.1;
        area2 += cross;
        cx += (a.0 + b.0) * cross;
        cy += (a.1 + b.1) * cross;
        i += 1;
    }
    [cx / (3.0 * area2) / SCALE, cy / (3.0 * area2) / SCALE]
}

/// `p` + R(angle)·HULL_COM: the hull's centre of mass from Box2D's body origin (and back with −).
fn shift_by_com(p: [f32; 2], angle: f32, sign: f32) -> [f32; 2] {
    let (s, c) = angle.sin_cos();
    [p[0] + sign * (c * HULL_COM[0] - s * HULL_COM[1]), p[1] + sign * (s * HULL_COM[0] + c * HULL_COM[1])]
}

/// An angle in (−π, π].
fn wrap_angle(a: f32) -> f32 {
    let t = std::f32::consts::TAU;
    a - t * ((a + std::f32::consts::PI) / t).floor()
}

/// Gymnasium's `i` of legs[0] and legs[1]: legs[0] hangs on the +x side.
const LEG_SIDES: [f32; 2] = [-1.0, 1.0];

/// Box2D's joint limits of leg `i`.
fn leg_limits(i: f32) -> [f32; 2] {
    if i < 0.0 {
        [0.9 - 0.5, 0.9]
    } else {
        [-0.9, -0.9 + 0.5]
    }
}

/// Where the lander is: the hull as Box2D has it (body origin x, y, angle; centre-of-mass
/// velocity vx, vy; angular velocity) and each leg's joint angle and rate.
struct LanderPose {
    hull: [f32; 6],
    joints: [[f32; 2]; 2],
}

impl LanderPose {
    /// Gymnasium's start: the hull at the top centre, at rest. Box2D creates each leg at its
    /// reference angle, joint angle 0, outside its limits, and its position solver moves it
    /// inside within the first step without adding velocity; rapier's multibody limit pushes
    /// with velocity and flings one leg to its far limit, spinning the hull at ~1 rad/s. So
    /// the legs start at the limit Box2D moves them to.
    fn start() -> Self {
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

/// Put the lander at `pose`. rapier's multibody keeps its own coordinates and velocities (the
/// hull's free joint, each leg's hinge) and moves the bodies from them.
fn seat(w: &mut PhysicsWorld, lander: RigidBodyHandle, legs: [RigidBodyHandle; 2], pose: &LanderPose) {
    let link = |h: RigidBodyHandle| w.multibody_joints.rigid_body_link(h).copied().expect("a multibody link");
    let (root, leg_links) = (link(lander), legs.map(link));
    let mb = w.multibody_joints.get_multibody_mut(root.multibody).expect("the lander's multibody");
    let assembly = |mb: &Multibody, id: usize| mb.link(id).expect("a link").assembly_id();
    let mut coords = vec![0.0; mb.ndofs()];
    let mut velocity = vec![0.0; mb.ndofs()];
    let r = assembly(mb, root.id);
    let [x, y, angle, vx, vy, omega] = pose.hull;
    let com = shift_by_com([x, y], angle, 1.0);
    coords[r..r + 3].copy_from_slice(&[com[0], com[1], angle]);
    velocity[r..r + 3].copy_from_slice(&[vx, vy, omega]);
    for (l, joint) in leg_links.iter().zip(pose.joints) {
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
    // rapier damps a multibody's free root (0.1 /s on its rotation); Box2D's bodies are undamped
    mb.damping_mut().fill(0.0);
    mb.forward_kinematics(&w.bodies, false);
    mb.update_rigid_bodies(&mut w.bodies, true);
}

/// The hull polygon in the hull body's frame, whose origin is the centre of mass.
fn hull_polygon() -> Vec<Vector> {
    LANDER_POLY.iter().map(|(x, y)| Vector::new(x / SCALE - HULL_COM[0], y / SCALE - HULL_COM[1])).collect()
}

fn chunk_x(i: usize) -> f32 {
    W / (CHUNKS - 1) as f32 * i as f32
}

impl LunarLander {
    /// A lander with Gymnasium's options (call reset before use).
    pub fn new(opts: LunarLanderOptions) -> Self {
        LunarLander {
            opts,
            world: None,
            smooth_y: [H / 4.0; CHUNKS],
            helipad_y: H / 4.0,
            rng: Rng::seed_from_u64(0),
            wind_idx: 0,
            torque_idx: 0,
            game_over: false,
            leg_contact: [false; 2],
            awake: true,
            sleep: SleepClock::default(),
            angle: 0.0,
            prev_shaping: None,
            last_main: 0.0,
            last_side: 0.0,
            last_dir: 0.0,
            obs: [0.0; 8],
        }
    }

    /// The options it was made with.
    pub fn options(&self) -> LunarLanderOptions {
        self.opts
    }

    /// `LunarLander-v3` or `LunarLanderContinuous-v3`, followed by the options that differ from
    /// Gymnasium's defaults (`:enable_wind=true,gravity=-5`), which `envs::make` reads back.
    pub fn id(&self) -> String {
        let d = LunarLanderOptions::default();
        let o = self.opts;
        let mut parts = Vec::new();
        if o.gravity != d.gravity {
            parts.push(format!("gravity={}", o.gravity));
        }
        if o.enable_wind {
            parts.push("enable_wind=true".to_string());
        }
        if o.wind_power != d.wind_power {
            parts.push(format!("wind_power={}", o.wind_power));
        }
        if o.turbulence_power != d.turbulence_power {
            parts.push(format!("turbulence_power={}", o.turbulence_power));
        }
        let base = if o.continuous { "LunarLanderContinuous-v3" } else { "LunarLander-v3" };
        if parts.is_empty() {
            base.to_string()
        } else {
            format!("{base}:{}", parts.join(","))
        }
    }

    /// The world of the current terrain with the lander at `pose`.
    fn build_world(&mut self, pose: &LanderPose) {
        let mut w = PhysicsWorld::new();
        w.gravity = Vector::new(0.0, self.opts.gravity);
        let p = &mut w.integration_parameters;
        p.dt = (1.0 / FPS) as f32;
        p.num_solver_iterations = SUBSTEPS;
        p.num_internal_pgs_iterations = VELOCITY_ITERATIONS;
        p.num_internal_stabilization_iterations = STABILIZATION_ITERATIONS;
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
        ground[0] =
            w.colliders.insert_with_parent(edge(Vector::new(0.0, 0.0), Vector::new(W, 0.0)), moon, &mut w.bodies);
        for i in 0..CHUNKS - 1 {
            let (p1, p2) =
                (Vector::new(chunk_x(i), self.smooth_y[i]), Vector::new(chunk_x(i + 1), self.smooth_y[i + 1]));
            ground[i + 1] = w.colliders.insert_with_parent(edge(p1, p2), moon, &mut w.bodies);
        }
        // the bodies' poses come from the multibody (`seat`)
        let body = || RigidBodyBuilder::dynamic().can_sleep(false);
        let lander = w.bodies.insert(body());
        let hull_collider = w.colliders.insert_with_parent(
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
        let mut legs = [lander; 2];
        let mut leg_colliders = [hull_collider; 2];
        for (k, i) in LEG_SIDES.into_iter().enumerate() {
            let leg = w.bodies.insert(body());
            // Box2D mixes friction as sqrt(0.2 * 0.1); rapier averages with the ground's 0.1
            let leg_friction = 2.0 * (0.2f32 * 0.1).sqrt() - 0.1;
            leg_colliders[k] = w.colliders.insert_with_parent(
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
            // Box2D measures the joint angle from the angle the leg was created at (its
            // reference angle, i · 0.05): the leg's joint frame is turned by it
            joint.data.set_local_frame2(Pose::new(
                Vector::new(i * LEG_AWAY / SCALE, LEG_DOWN / SCALE),
                -i * LEG_REFERENCE_ANGLE,
            ));
            w.multibody_joints.insert(lander, leg, joint, true).expect("the lander and its legs form a tree");
            legs[k] = leg;
        }
        seat(&mut w, lander, legs, pose);
        self.world = Some(World { w, lander, legs, hull_collider, leg_colliders, ground });
    }

    /// Gymnasium's observation from the hull, the unwrapped angle and the leg contacts.
    /// `vel`: the hull's (vx, vy, angular velocity), from `World::velocities`.
    fn update_obs(&mut self, vel: [f32; 3]) {
        let world = self.world.as_ref().expect("built");
        let b = &world.w.bodies[world.lander];
        let (p, v) = (World::hull_origin(b), Vector::new(vel[0], vel[1]));
        let (w2, h2) = ((VIEWPORT_W / SCALE / 2.0) as f64, (VIEWPORT_H / SCALE / 2.0) as f64);
        self.obs = [
            (p[0] as f64 - w2) / w2,
            (p[1] as f64 - (self.helipad_y as f64 + (LEG_DOWN / SCALE) as f64)) / h2,
            v.x as f64 * w2 / FPS,
            v.y as f64 * h2 / FPS,
            self.angle,
            20.0 * vel[2] as f64 / FPS,
            self.leg_contact[0] as u8 as f64,
            self.leg_contact[1] as u8 as f64,
        ];
    }

    /// Whether collider `c` touched the ground in the step just taken: Box2D flags a contact
    /// when it begins in a step (at the step's start or, for a fast body, at its time of impact)
    /// and unflags it only at the next step's start. Here: a contact with the ground pushed it
    /// during the step, or it lies within Box2D's touching distance at the pose after the step
    /// (rapier's manifolds are those found before the step moved the bodies).
    fn touching(w: &PhysicsWorld, c: ColliderHandle, ground: &[ColliderHandle]) -> bool {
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
        ground.iter().any(|g| {
            let g = &w.colliders[*g];
            rapier2d::parry::query::distance(&pose, collider.shape(), g.position(), g.shape())
                .is_ok_and(|d| d.distance < TOUCH_DISTANCE)
        })
    }

    /// Apply the action's engines, step the world, update contacts, sleep and the observation;
    /// returns (reward, terminated).
    fn advance(&mut self, main: f64, lateral: f64, discrete: Option<i64>) -> (f64, bool) {
        let dt = (1.0 / FPS) as f32;
        let world = self.world.as_mut().expect("reset before step");
        let w = &mut world.w;
        if self.opts.enable_wind && !(self.leg_contact[0] || self.leg_contact[1]) {
            let wave = |i: i64| ((0.02 * i as f64).sin() + (std::f64::consts::PI * 0.01 * i as f64).sin()).tanh();
            let wind = wave(self.wind_idx) * self.opts.wind_power;
            self.wind_idx += 1;
            let torque = wave(self.torque_idx) * self.opts.turbulence_power;
            self.torque_idx += 1;
            let body = &mut w.bodies[world.lander];
            body.add_force(Vector::new(wind as f32, 0.0), true);
            body.add_torque(torque as f32, true);
        }
        let body = &w.bodies[world.lander];
        let o = World::hull_origin(body);
        let pos = Vector::new(o[0], o[1]);
        let a = body.rotation().angle() as f64;
        let tip = (a.sin(), a.cos());
        let side = (-tip.1, tip.0);
        let disp = [self.rng.random_range(-1.0..1.0) / SCALE as f64, self.rng.random_range(-1.0..1.0) / SCALE as f64];
        let mut m_power = 0.0;
        let fire_main = match discrete {
            Some(d) => d == 2,
            None => main > 0.0,
        };
        if fire_main {
            m_power = if discrete.is_some() { 1.0 } else { (main.clamp(0.0, 1.0) + 1.0) * 0.5 };
            let ox = tip.0 * (MAIN_ENGINE_Y_LOCATION / SCALE as f64 + 2.0 * disp[0]) + side.0 * disp[1];
            let oy = -tip.1 * (MAIN_ENGINE_Y_LOCATION / SCALE as f64 + 2.0 * disp[0]) - side.1 * disp[1];
            let at = Vector::new((pos.x as f64 + ox) as f32, (pos.y as f64 + oy) as f32);
            let imp =
                Vector::new((-ox * MAIN_ENGINE_POWER * m_power) as f32, (-oy * MAIN_ENGINE_POWER * m_power) as f32);
            w.bodies[world.lander].add_force_at_point(imp / dt, at, true);
        }
        let mut s_power = 0.0;
        let mut direction = 0.0;
        let fire_side = match discrete {
            Some(d) => d == 1 || d == 3,
            None => lateral.abs() > 0.5,
        };
        if fire_side {
            (direction, s_power) = match discrete {
                Some(d) => ((d - 2) as f64, 1.0),
                None => (lateral.signum(), lateral.abs().clamp(0.5, 1.0)),
            };
            let ox = tip.0 * disp[0] + side.0 * (3.0 * disp[1] + direction * SIDE_ENGINE_AWAY / SCALE as f64);
            let oy = -tip.1 * disp[0] - side.1 * (3.0 * disp[1] + direction * SIDE_ENGINE_AWAY / SCALE as f64);
            let at = Vector::new(
                (pos.x as f64 + ox - tip.0 * 17.0 / SCALE as f64) as f32,
                (pos.y as f64 + oy + tip.1 * SIDE_ENGINE_HEIGHT / SCALE as f64) as f32,
            );
            let imp =
                Vector::new((-ox * SIDE_ENGINE_POWER * s_power) as f32, (-oy * SIDE_ENGINE_POWER * s_power) as f32);
            w.bodies[world.lander].add_force_at_point(imp / dt, at, true);
        }
        (self.last_main, self.last_side, self.last_dir) = (m_power, s_power, direction);
        w.step();
        // Box2D clears forces after every step; so do we (they are per-step impulses / dt)
        w.bodies[world.lander].reset_forces(false);
        w.bodies[world.lander].reset_torques(false);

        if Self::touching(w, world.hull_collider, &world.ground) {
            self.game_over = true;
        }
        for k in 0..2 {
            self.leg_contact[k] = Self::touching(w, world.leg_colliders[k], &world.ground);
        }
        // Box2D's island sleep: every body of the island below the tolerances for 0.5 s
        let mut min_sleep = f32::MAX;
        let velocities = World::velocities_in(w, world.lander, world.legs);
        for (k, v) in velocities.into_iter().enumerate() {
            if v[0] * v[0] + v[1] * v[1] > LINEAR_SLEEP_TOL * LINEAR_SLEEP_TOL
                || v[2] * v[2] > ANGULAR_SLEEP_TOL * ANGULAR_SLEEP_TOL
            {
                self.sleep.t[k] = 0.0;
            } else {
                self.sleep.t[k] += dt;
            }
            min_sleep = min_sleep.min(self.sleep.t[k]);
        }
        if min_sleep >= TIME_TO_SLEEP {
            self.awake = false;
        }

        let new_angle = w.bodies[world.lander].rotation().angle() as f64;
        let mut delta = new_angle - self.angle.rem_euclid(std::f64::consts::TAU);
        delta = (delta + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        self.angle += delta;
        self.update_obs(velocities[0]);
        let s = &self.obs;
        let shaping = -100.0 * (s[0] * s[0] + s[1] * s[1]).sqrt()
            - 100.0 * (s[2] * s[2] + s[3] * s[3]).sqrt()
            - 100.0 * s[4].abs()
            + 10.0 * s[6]
            + 10.0 * s[7];
        let mut reward = match self.prev_shaping {
            Some(prev) => shaping - prev,
            None => 0.0,
        };
        self.prev_shaping = Some(shaping);
        reward -= m_power * 0.30;
        reward -= s_power * 0.03;
        let mut terminated = false;
        if self.game_over || s[0].abs() >= 1.0 {
            terminated = true;
            reward = -100.0;
        }
        if !self.awake {
            terminated = true;
            reward = 100.0;
        }
        (reward, terminated)
    }
}

impl Dynamics for LunarLander {
    const STATE_LAYOUT: &'static str = "x, y, angle, vx, vy, angular velocity of the hull, then of Gymnasium's legs[0] (which hangs on the +x side), then of legs[1] (18: Box2D's body origins, centre-of-mass velocities; m, rad, m/s, rad/s; set_state takes a leg's angle and angular velocity and hangs it on its hinge); the 11 smoothed terrain heights; wind_idx, torque_idx";
    const STATE_DIM: usize = 18 + CHUNKS + 2;

    fn spec(&self) -> EnvSpec {
        let low = [-2.5f32, -2.5, -10.0, -10.0, -2.0 * std::f32::consts::PI, -10.0, -0.0, -0.0];
        let high = [2.5f32, 2.5, 10.0, 10.0, 2.0 * std::f32::consts::PI, 10.0, 1.0, 1.0];
        EnvSpec {
            id: self.id(),
            observation_space: BoxSpace::new(low.to_vec(), high.to_vec()),
            action_space: if self.opts.continuous {
                Space::Box(BoxSpace::new(vec![-1.0, -1.0], vec![1.0, 1.0]))
            } else {
                Space::Discrete(4)
            },
            observation_names: names(&[
                "x",
                "y",
                "vx",
                "vy",
                "angle",
                "angular_velocity",
                "leg1_contact",
                "leg2_contact",
            ]),
            max_episode_steps: Some(1000),
            reward_threshold: Some(200.0),
        }
    }

    fn reset(&mut self, rng: &mut Rng) {
        let mut height = [0.0f32; CHUNKS + 1];
        for h in height.iter_mut() {
            *h = rng.random_range(0.0..H / 2.0);
        }
        self.helipad_y = H / 4.0;
        for k in CHUNKS / 2 - 2..=CHUNKS / 2 + 2 {
            height[k] = self.helipad_y;
        }
        for i in 0..CHUNKS {
            // Python's height[-1] at i = 0: the last entry
            let prev = if i == 0 { height[CHUNKS] } else { height[i - 1] };
            self.smooth_y[i] = 0.33 * (prev + height[i] + height[i + 1]);
        }
        self.build_world(&LanderPose::start());
        let fx = rng.random_range(-INITIAL_RANDOM..INITIAL_RANDOM);
        let fy = rng.random_range(-INITIAL_RANDOM..INITIAL_RANDOM);
        let world = self.world.as_mut().expect("built");
        world.w.bodies[world.lander].add_force(Vector::new(fx as f32, fy as f32), true);
        if self.opts.enable_wind {
            self.wind_idx = rng.random_range(-9999..9999);
            self.torque_idx = rng.random_range(-9999..9999);
        }
        self.rng = Rng::seed_from_u64(rng.random());
        self.game_over = false;
        self.leg_contact = [false; 2];
        self.awake = true;
        self.sleep = SleepClock::default();
        self.angle = 0.0;
        self.prev_shaping = None;
        // Gymnasium's reset ends with one no-op step, whose observation it returns
        self.advance(0.0, 0.0, if self.opts.continuous { None } else { Some(0) });
    }

    fn step(&mut self, action: Action<'_>) -> (f64, bool) {
        match action {
            Action::Discrete(a) => self.advance(0.0, 0.0, Some(a)),
            Action::Continuous(v) => {
                let c = |x: f32| (x as f64).clamp(-1.0, 1.0);
                self.advance(c(v[0]), c(v[1]), None)
            }
        }
    }

    fn observe(&self, obs: &mut [f32]) {
        for (o, s) in obs.iter_mut().zip(&self.obs) {
            *o = *s as f32;
        }
    }

    fn state(&self) -> Vec<f64> {
        let mut s = Vec::with_capacity(Self::STATE_DIM);
        if let Some(world) = &self.world {
            let velocities = world.velocities();
            let hull = &world.w.bodies[world.lander];
            for (k, h) in [world.lander, world.legs[0], world.legs[1]].into_iter().enumerate() {
                let b = &world.w.bodies[h];
                let t = b.translation();
                let p = if k == 0 { World::hull_origin(b) } else { [t.x, t.y] };
                // the legs' angles unwrapped alongside the hull's
                let turn = wrap_angle(b.rotation().angle() - hull.rotation().angle()) as f64;
                let angle = if k == 0 { self.angle } else { self.angle + turn };
                let v = velocities[k];
                s.extend([p[0] as f64, p[1] as f64, angle, v[0] as f64, v[1] as f64, v[2] as f64]);
            }
        } else {
            s.extend([0.0; 18]);
        }
        s.extend(self.smooth_y.iter().map(|v| *v as f64));
        s.extend([self.wind_idx as f64, self.torque_idx as f64]);
        s
    }

    fn set_state(&mut self, state: &[f64]) {
        for (i, v) in self.smooth_y.iter_mut().enumerate() {
            *v = state[18 + i] as f32;
        }
        let f = |k: usize| state[k] as f32;
        let hull = [f(0), f(1), f(2), f(3), f(4), f(5)];
        // each leg hangs on its hinge: its angle and angular velocity set the joint, its
        // position and linear velocity follow from them and the hull's
        let joint = |k: usize, i: f32| {
            let b = 6 * (k + 1);
            [wrap_angle(f(b + 2) - hull[2] - i * LEG_REFERENCE_ANGLE), f(b + 5) - hull[5]]
        };
        self.build_world(&LanderPose { hull, joints: [joint(0, LEG_SIDES[0]), joint(1, LEG_SIDES[1])] });
        self.wind_idx = state[29] as i64;
        self.torque_idx = state[30] as i64;
        self.angle = state[2];
        self.game_over = false;
        self.awake = true;
        self.sleep = SleepClock::default();
        self.prev_shaping = None;
        let world = self.world.as_ref().expect("built");
        let touching = |c| Self::touching(&world.w, c, &world.ground);
        self.leg_contact = [touching(world.leg_colliders[0]), touching(world.leg_colliders[1])];
        let hull = world.velocities()[0];
        self.update_obs(hull);
    }

    fn scene(&self) -> Scene {
        let mut sc = Scene::new(pygame_view(VIEWPORT_W, VIEWPORT_H), Rgba::WHITE);
        let px = |x: f32, y: f32| [x * SCALE, y * SCALE];
        // each chunk's sky reaches half a pixel into its neighbours: no seams between them
        let seam = 0.5 / SCALE;
        for i in 0..CHUNKS - 1 {
            let (x1, x2) = (chunk_x(i) - seam, chunk_x(i + 1) + seam);
            sc.push(Shape::Polygon {
                points: vec![px(x1, self.smooth_y[i]), px(x2, self.smooth_y[i + 1]), px(x2, H), px(x1, H)],
                fill: Rgba::BLACK,
            });
        }
        let Some(world) = &self.world else { return sc };
        let body_poly = |h: RigidBodyHandle, local: &[Vector]| -> Vec<[f32; 2]> {
            let b = &world.w.bodies[h];
            let (t, a) = (b.translation(), b.rotation().angle());
            let (s, c) = a.sin_cos();
            local.iter().map(|v| px(t.x + v.x * c - v.y * s, t.y + v.x * s + v.y * c)).collect()
        };
        let fill = Rgba::rgb(128, 102, 230);
        let outline = Rgba::rgb(77, 77, 128);
        // flames where the engines fired, below the hull
        let b = &world.w.bodies[world.lander];
        let (t, a) = (b.translation(), b.rotation().angle());
        let (s, c) = a.sin_cos();
        // (x, y) in Box2D's hull frame, whose origin lies HULL_COM below the body's
        let local = |x: f32, y: f32| {
            let (x, y) = (x - HULL_COM[0], y - HULL_COM[1]);
            px(t.x + x * c - y * s, t.y + x * s + y * c)
        };
        if self.last_main > 0.0 {
            let len = (10.0 + 12.0 * self.last_main as f32) / SCALE;
            sc.push(Shape::Polygon {
                points: vec![
                    local(-6.0 / SCALE, -10.0 / SCALE),
                    local(6.0 / SCALE, -10.0 / SCALE),
                    local(0.0, -10.0 / SCALE - len),
                ],
                fill: Rgba::rgb(255, 140, 40),
            });
        }
        if self.last_side > 0.0 {
            let d = -self.last_dir as f32;
            let len = (6.0 + 6.0 * self.last_side as f32) / SCALE;
            let (x, y) = (d * 17.0 / SCALE, SIDE_ENGINE_HEIGHT as f32 / SCALE - 6.0 / SCALE);
            sc.push(Shape::Polygon {
                points: vec![local(x, y + 3.0 / SCALE), local(x, y - 3.0 / SCALE), local(x + d * len, y)],
                fill: Rgba::rgb(255, 140, 40),
            });
        }
        let hull = hull_polygon();
        let (lw, lh) = (LEG_W / SCALE, LEG_H / SCALE);
        let leg: Vec<Vector> =
            vec![Vector::new(-lw, -lh), Vector::new(lw, -lh), Vector::new(lw, lh), Vector::new(-lw, lh)];
        for (h, shape) in [(world.lander, &hull), (world.legs[0], &leg), (world.legs[1], &leg)] {
            let pts = body_poly(h, shape);
            let mut ring = pts.clone();
            ring.push(pts[0]);
            sc.push(Shape::Polygon { points: pts, fill });
            sc.push(Shape::Line { points: ring, width: 1.0, color: outline });
        }
        for x in [chunk_x(CHUNKS / 2 - 1), chunk_x(CHUNKS / 2 + 1)] {
            let x = x * SCALE;
            let y1 = self.helipad_y * SCALE;
            let y2 = y1 + 50.0;
            sc.push(Shape::Line { points: vec![[x, y1], [x, y2]], width: 1.0, color: Rgba::WHITE });
            sc.push(Shape::Polygon {
                points: vec![[x, y2], [x, y2 - 10.0], [x + 25.0, y2 - 5.0]],
                fill: Rgba::rgb(204, 204, 0),
            });
        }
        sc
    }
}
