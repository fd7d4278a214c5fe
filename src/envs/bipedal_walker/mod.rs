//! BipedalWalker-v3 and BipedalWalkerHardcore-v3, ported from Gymnasium 1.x
//! `box2d/bipedal_walker.py` onto rapier2d instead of Box2D.
//!
//! The terrain (and its draws from the episode's generator), the hull and its two legs of two
//! links, the motors, the lidar, the observation and the reward are Gymnasium's, with its
//! constants. Where rapier differs from Box2D, this port does what Box2D does (the rules
//! LunarLander's port found and measured are shared in `envs/box2d.rs`):
//! - *Step*: Box2D's one symplectic Euler step; here two rapier substeps of many solver
//!   iterations (`box2d::physics_world`): with one, a walker in the air would follow Box2D
//!   step for step, but a planted foot creeps (rapier integrates positions from its biased
//!   pass, which solves no friction), and the scripted walker's gait fell apart; with two the
//!   foot holds as Box2D's, and a walker in the air follows Box2D's within the drops' bounds
//!   (tests/bipedal_walker.rs against Box2D drops).
//! - *Joints*: rapier's impulse joints build no motor row on an axis that also has a limit, so
//!   the hull and the four links form one multibody (reduced coordinates), whose revolute
//!   joints take both. Box2D's motor is a velocity constraint with a torque cap (speed
//!   `SPEED_HIP`/`SPEED_KNEE` × sign(a), cap `MOTORS_TORQUE` × |a|); here a force-based
//!   velocity motor with a gain (`MOTOR_GAIN`) rigid enough to reach its speed within the cap.
//!   Joint angles are measured from Box2D's reference angles (the hip's: the angle each leg was
//!   created at, i · 0.05; the knee's: 0).
//! - *Start*: Gymnasium creates the legs 2·|LEG_DOWN| above their hinges, the knees outside
//!   their limits and the feet in the ground; Box2D's solver pulls the joints together over
//!   reset's step and the next one, folding the knees and lifting the walker off the pad.
//!   rapier's multibody has no broken joints to start from, so reset seats the walker where
//!   Box2D has it after those two steps (the mean over 100 seeds, plus the episode's push):
//!   the first observation here is the one Gymnasium's walker gives after reset and one zero
//!   action, the step its heuristic's `__main__` takes first; the episode then runs one step
//!   fewer into its time limit.
//! - *Hull frame*: a multibody root turns about its body origin, so the hull body sits at the
//!   polygon's centroid (`HULL_COM`) and positions are converted to Box2D's body origin for the
//!   observation, the lidar, the reward and the state.
//! - *Contacts*: Gymnasium's flags come from Box2D's contact events, begin and end per terrain
//!   fixture, in Box2D's order (a foot crossing from one edge to the next often reads "no
//!   contact"): emulated in `contacts.rs` from distance queries at each step's start and
//!   rapier's contacts within the step.
//! - *Friction*: Box2D mixes `sqrt(f1 f2)` (ground 2.5, legs 0.2, hull 0.1); here the ground
//!   multiplies (`CoefficientCombineRule::Multiply`, friction 1) and each body carries Box2D's
//!   mix with the ground.
//! - *Lidar*: Box2D's closest hit of each ray on the terrain (category 1) is rapier's ray cast
//!   on the fixed terrain body, as the fraction of `LIDAR_RANGE`.
//! - *Allocation*: rapier's step allocates (the multibody's dynamic vectors, its change
//!   tracking); nothing here does per step.
//!
//! The files: `terrain.rs` generates the terrain, `world.rs` builds the rapier world and
//! places the walker, `step.rs` is one step (motors, physics, contacts, lidar, observation,
//! reward), `scene.rs` draws it, `heuristic.rs` is Gymnasium's scripted walker.

mod contacts;
mod heuristic;
mod scene;
mod step;
pub mod terrain;
mod world;

pub use heuristic::WalkerHeuristic;
pub use terrain::Terrain;

use super::box2d::{polygon_area, polygon_centroid};
use super::registry::{boxed, EnvEntry};
use super::NpRandom;
use super::{names, Action, BoxSpace, Dynamics, EnvSpec, Space};
use std::cell::Cell;
use world::{WalkerPose, World};

const FPS: f64 = 50.0;
const SCALE: f64 = 30.0;
const MOTORS_TORQUE: f64 = 80.0;
const SPEED_HIP: f64 = 4.0;
const SPEED_KNEE: f64 = 6.0;
const LIDAR_RANGE: f64 = 160.0 / SCALE;
const LIDAR_RAYS: usize = 10;
const INITIAL_RANDOM: f64 = 5.0;
const HULL_POLY: [(f32, f32); 5] = [(-30.0, 9.0), (6.0, 9.0), (34.0, 1.0), (34.0, -8.0), (-30.0, -8.0)];
/// The hull polygon's centroid in Box2D's body frame (m).
const HULL_COM: [f32; 2] = polygon_centroid(&HULL_POLY, SCALE as f32);
/// The hull's mass (density 5; Box2D: 5.4222 kg).
const HULL_MASS: f64 = 5.0 * polygon_area(&HULL_POLY, SCALE as f32) as f64;
const LEG_DOWN: f32 = -8.0 / SCALE as f32;
const LEG_W: f32 = 8.0 / SCALE as f32;
const LEG_H: f32 = 34.0 / SCALE as f32;
const VIEWPORT_W: f64 = 600.0;
const VIEWPORT_H: f64 = 400.0;
const TERRAIN_STEP: f64 = 14.0 / SCALE;
const TERRAIN_LENGTH: usize = 200;
const TERRAIN_HEIGHT: f64 = VIEWPORT_H / SCALE / 4.0;
const TERRAIN_GRASS: usize = 10;
const TERRAIN_STARTPAD: usize = 20;
const FRICTION: f32 = 2.5;
/// Box2D's default fixture friction, which the legs keep.
const LEG_FRICTION: f32 = 0.2;
const HULL_FRICTION: f32 = 0.1;
/// Gymnasium creates leg i (−1, +1) at angle i · 0.05, and Box2D measures the hip from there.
const HIP_REFERENCE_ANGLE: f32 = 0.05;
/// Box2D's joint limits: hips, knees.
const HIP_LIMITS: [f32; 2] = [-0.8, 1.1];
const KNEE_LIMITS: [f32; 2] = [-1.6, -0.1];
/// Box2D's angular slop (`b2_angularSlop`, 2°): its position solver leaves a joint that far
/// past its limit, where the joint then rests (Box2D drops: 1.1349 against the hip's 1.1).
/// rapier holds its limits exactly, so they are set that much wider.
const ANGULAR_SLOP: f32 = 2.0 / 180.0 * std::f32::consts::PI;
/// Gain of the motors' velocity term, large enough to act as Box2D's rigid motor row up to
/// its torque cap.
const MOTOR_GAIN: f32 = 1.0e6;
/// rapier substeps per step (`box2d::physics_world`): two, so that a planted foot holds as
/// Box2D's does. With one the scripted walker's supporting foot crept back 16 mm in 40 steps
/// (Box2D's: 0.4 mm) and the walker fell in 97.7 % of its episodes (Box2D: 78.0 %); with two
/// 73.0 %, with four 77.3 %. Two cost 30 % of the speed (3.06e4 steps/s against 4.36e4 with
/// one, quiet machine); 15 iterations a substep instead of 30 ran ~30 % faster but put the
/// scripted walker's return 15 % off Box2D's (6.5 % at 30).
const SUBSTEPS: usize = 2;
/// The walker's end of the terrain: past it the episode ends.
const FINISH_X: f64 = (TERRAIN_LENGTH - TERRAIN_GRASS) as f64 * TERRAIN_STEP;
const OBS_DIM: usize = 24;

/// BipedalWalker on rapier2d (normal or hardcore terrain).
pub struct BipedalWalker {
    /// The registered id it was made from: `BipedalWalkerHardcore-v3` (2000 steps) or
    /// `BipedalWalker-v3` (1600), as Gymnasium's registry sets the time limit by id.
    registered_hardcore: bool,
    /// Gymnasium's `hardcore` keyword: the terrain's obstacles.
    hardcore: bool,
    world: Option<World>,
    terrain: Terrain,
    game_over: bool,
    /// Box2D's `ground_contact` of the lower legs (Gymnasium's `legs[1]`, `legs[3]`).
    ground_contact: [bool; 2],
    /// The hull's angle, unwrapped as Box2D keeps it.
    angle: f64,
    prev_shaping: Option<f64>,
    /// Each lidar ray's end (m) and the fraction of it to the nearest terrain hit.
    lidar_end: [[f32; 2]; LIDAR_RAYS],
    lidar_fraction: [f32; LIDAR_RAYS],
    /// Steps since reset: Gymnasium's renderer shows one lidar ray per frame, cycling.
    frames: u32,
    obs: [f32; OBS_DIM],
    /// Gymnasium's scripted walker keeps a state machine across steps; it lives here so that
    /// `--policy heuristic` can drive it through `&self` (reset with the episode).
    heuristic: Cell<WalkerHeuristic>,
}

impl BipedalWalker {
    /// A walker on normal (`hardcore = false`) or hardcore terrain (call reset before use).
    pub fn new(hardcore: bool) -> Self {
        BipedalWalker {
            registered_hardcore: hardcore,
            hardcore,
            world: None,
            terrain: Terrain { y: vec![TERRAIN_HEIGHT as f32; TERRAIN_LENGTH], boxes: Vec::new(), clouds: Vec::new() },
            game_over: false,
            ground_contact: [false; 2],
            angle: 0.0,
            prev_shaping: None,
            lidar_end: [[0.0; 2]; LIDAR_RAYS],
            lidar_fraction: [1.0; LIDAR_RAYS],
            frames: 0,
            obs: [0.0; OBS_DIM],
            heuristic: Cell::new(WalkerHeuristic::default()),
        }
    }

    /// Gymnasium's keyword arguments of the registered variant (`hardcore`: which id):
    /// `hardcore=true|false` over the variant's default. `gym.make("BipedalWalker-v3",
    /// hardcore=True)` keeps that id's 1600-step limit, and so does this.
    pub fn from_pairs(hardcore: bool, pairs: &[(String, String)]) -> Result<Self, String> {
        let mut h = hardcore;
        for (k, v) in pairs {
            match k.as_str() {
                "hardcore" => h = v.parse::<bool>().map_err(|_| format!("{k}={v}: not true or false"))?,
                other => return Err(format!("unknown option '{other}' (BipedalWalker takes hardcore)")),
            }
        }
        Ok(BipedalWalker { hardcore: h, ..BipedalWalker::new(hardcore) })
    }

    /// The registered id, followed by `:hardcore=..` where the keyword differs from the id's
    /// default (which `envs::make` reads back).
    pub fn id(&self) -> String {
        let base = if self.registered_hardcore { "BipedalWalkerHardcore-v3" } else { "BipedalWalker-v3" };
        if self.hardcore == self.registered_hardcore {
            base.to_string()
        } else {
            format!("{base}:hardcore={}", self.hardcore)
        }
    }

    /// This episode's terrain.
    pub fn terrain(&self) -> &Terrain {
        &self.terrain
    }
}

impl Dynamics for BipedalWalker {
    const STATE_LAYOUT: &'static str = "the hull's x, y (Box2D's body origin), angle, vx, vy (its centre of mass), angular velocity; then hip 1, knee 1, hip 2, knee 2 (Gymnasium's joints[0..4]), each as joint angle and joint speed (m, rad, m/s, rad/s; the links follow from the joints). The terrain is the last reset's, which the episode's seed fixes";
    const STATE_DIM: usize = 6 + 8;
    const RENDER_FPS: u32 = 50;

    fn spec(&self) -> EnvSpec {
        use std::f32::consts::PI;
        let mut low = vec![-PI, -5.0, -5.0, -5.0, -PI, -5.0, -PI, -5.0, -0.0, -PI, -5.0, -PI, -5.0, -0.0];
        let mut high = vec![PI, 5.0, 5.0, 5.0, PI, 5.0, PI, 5.0, 5.0, PI, 5.0, PI, 5.0, 5.0];
        low.extend([-1.0; LIDAR_RAYS]);
        high.extend([1.0; LIDAR_RAYS]);
        let mut obs_names: Vec<&str> = vec![
            "hull_angle",
            "hull_angular_velocity",
            "vx",
            "vy",
            "hip1_angle",
            "hip1_speed",
            "knee1_angle",
            "knee1_speed",
            "leg1_contact",
            "hip2_angle",
            "hip2_speed",
            "knee2_angle",
            "knee2_speed",
            "leg2_contact",
        ];
        let lidar: Vec<String> = (0..LIDAR_RAYS).map(|i| format!("lidar{i}")).collect();
        obs_names.extend(lidar.iter().map(|s| s.as_str()));
        EnvSpec {
            id: self.id(),
            observation_space: BoxSpace::new(low, high),
            action_space: Space::Box(BoxSpace::new(vec![-1.0; 4], vec![1.0; 4])),
            observation_names: names(&obs_names),
            max_episode_steps: Some(if self.registered_hardcore { 2000 } else { 1600 }),
            reward_threshold: Some(300.0),
        }
    }

    fn reset(&mut self, rng: &mut NpRandom) {
        self.terrain = Terrain::generate(rng, self.hardcore);
        // Gymnasium pushes the hull's centre with a force of this size for reset's step
        let force = rng.uniform(-INITIAL_RANDOM, INITIAL_RANDOM);
        let push = force / HULL_MASS * (1.0 / FPS);
        let pose = WalkerPose::start(push as f32);
        self.world = Some(World::build(&self.terrain, &pose));
        self.begin_episode(pose.hull[2] as f64);
        self.heuristic.set(WalkerHeuristic::default());
        self.sense();
    }

    fn step(&mut self, action: Action<'_>) -> (f64, bool) {
        let Action::Continuous(a) = action else { unreachable!("BipedalWalker's actions are boxes") };
        self.advance([a[0], a[1], a[2], a[3]])
    }

    fn observe(&self, obs: &mut [f32]) {
        obs.copy_from_slice(&self.obs);
    }

    fn state(&self) -> Vec<f64> {
        let Some(world) = &self.world else { return vec![0.0; Self::STATE_DIM] };
        let pose = world.pose();
        let mut s = Vec::with_capacity(Self::STATE_DIM);
        let [x, y, _, vx, vy, w] = pose.hull;
        s.extend([x as f64, y as f64, self.angle, vx as f64, vy as f64, w as f64]);
        for j in pose.joints {
            s.extend([j[0] as f64, j[1] as f64]);
        }
        s
    }

    fn set_state(&mut self, state: &[f64]) {
        let f = |k: usize| state[k] as f32;
        let pose = WalkerPose {
            hull: [f(0), f(1), f(2), f(3), f(4), f(5)],
            joints: std::array::from_fn(|k| [f(6 + 2 * k), f(7 + 2 * k)]),
        };
        self.world = Some(World::build(&self.terrain, &pose));
        self.begin_episode(state[2]);
        self.sense();
    }

    fn scene(&self) -> crate::scene::Scene {
        self.draw()
    }

    fn heuristic(&self, obs: &[f32], out: &mut [f32]) -> Option<i64> {
        let mut h = self.heuristic.get();
        h.act(obs, out);
        self.heuristic.set(h);
        None
    }
}

/// The registry's entries of the normal and the hardcore walker.
pub(super) const ENTRY: EnvEntry =
    EnvEntry::native("BipedalWalker-v3", "bipedalwalker", include_str!("../../../assets/bipedalwalker.toml"), || {
        boxed(BipedalWalker::new(false))
    })
    .with_options(|o| Ok(boxed(BipedalWalker::from_pairs(false, o)?)));
pub(super) const HARDCORE_ENTRY: EnvEntry = EnvEntry::native(
    "BipedalWalkerHardcore-v3",
    "bipedalwalker-hardcore",
    include_str!("../../../assets/bipedalwalker-hardcore.toml"),
    || boxed(BipedalWalker::new(true)),
)
.with_options(|o| Ok(boxed(BipedalWalker::from_pairs(true, o)?)));
