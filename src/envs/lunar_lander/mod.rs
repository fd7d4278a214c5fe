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
//!
//! The files: `world.rs` builds the rapier world and places the lander, `step.rs` is one step
//! (engines, physics, contacts, sleep, observation, reward), `scene.rs` draws it,
//! `heuristic.rs` is Gymnasium's scripted controller.

mod heuristic;
mod scene;
mod step;
mod world;

pub use heuristic::heuristic;

use super::box2d::{polygon_centroid, wrap_angle, SKIN, TOUCH_DISTANCE};
use super::registry::{boxed, EnvEntry};
use super::NpRandom;
use super::{names, Action, BoxSpace, Dynamics, EnvSpec, Space};
use crate::scene::{pygame_view, Rgba, Scene, Shape};
use rapier2d::prelude::*;
use world::{LanderPose, SleepClock, World, LEG_SIDES};

const FPS: f64 = 50.0;
const SCALE: f32 = 30.0;
const MAIN_ENGINE_POWER: f64 = 13.0;
const SIDE_ENGINE_POWER: f64 = 0.6;
const INITIAL_RANDOM: f64 = 1000.0;
const LANDER_POLY: [(f32, f32); 6] =
    [(-14.0, 17.0), (-17.0, 0.0), (-17.0, -10.0), (17.0, -10.0), (17.0, 0.0), (14.0, 17.0)];
/// The hull polygon's centroid in Box2D's body frame (m).
const HULL_COM: [f32; 2] = polygon_centroid(&LANDER_POLY, SCALE);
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
/// Gain of the leg motors' velocity term, large enough to act as Box2D's rigid motor row up
/// to its torque cap.
const MOTOR_GAIN: f32 = 1.0e6;
/// rapier substeps per step (`box2d::physics_world`): one, Box2D's step, so a free flight
/// follows Box2D's trajectory to the observation's digits.
const SUBSTEPS: usize = 1;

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

    /// Gymnasium's keyword arguments (`key=value` pairs) over the defaults of the discrete or
    /// the continuous variant.
    pub fn from_pairs(continuous: bool, pairs: &[(String, String)]) -> Result<Self, String> {
        let mut o = LunarLanderOptions { continuous, ..Default::default() };
        for (k, v) in pairs {
            let num = || v.parse::<f64>().map_err(|_| format!("{k}={v}: not a number"));
            let flag = || v.parse::<bool>().map_err(|_| format!("{k}={v}: not true or false"));
            match k.as_str() {
                "continuous" => o.continuous = flag()?,
                "gravity" => o.gravity = num()? as f32,
                "enable_wind" => o.enable_wind = flag()?,
                "wind_power" => o.wind_power = num()?,
                "turbulence_power" => o.turbulence_power = num()?,
                other => {
                    return Err(format!(
                        "unknown option '{other}' (LunarLander takes continuous, gravity, enable_wind, wind_power, turbulence_power)"
                    ))
                }
            }
        }
        o.validate()?;
        Ok(o)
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
    /// The episode's generator after reset's draws: the engines' dispersion continues it, as
    /// Gymnasium's step draws from the env's `np_random`.
    rng: NpRandom,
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

impl LunarLander {
    /// A lander with Gymnasium's options (call reset before use).
    pub fn new(opts: LunarLanderOptions) -> Self {
        LunarLander {
            opts,
            world: None,
            smooth_y: [H / 4.0; CHUNKS],
            helipad_y: H / 4.0,
            rng: NpRandom::from_seed(0),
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
}

impl Dynamics for LunarLander {
    const STATE_LAYOUT: &'static str = "x, y, angle, vx, vy, angular velocity of the hull, then of Gymnasium's legs[0] (which hangs on the +x side), then of legs[1] (18: Box2D's body origins, centre-of-mass velocities; m, rad, m/s, rad/s; set_state takes a leg's angle and angular velocity and hangs it on its hinge); the 11 smoothed terrain heights; wind_idx, torque_idx";
    const STATE_DIM: usize = 18 + CHUNKS + 2;
    const RENDER_FPS: u32 = 50;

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

    fn reset(&mut self, rng: &mut NpRandom) {
        let mut height = [0.0f32; CHUNKS + 1];
        for h in height.iter_mut() {
            *h = rng.uniform(0.0, (H / 2.0) as f64) as f32;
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
        self.world = Some(World::build(self.opts.gravity, &self.smooth_y, &LanderPose::start()));
        let fx = rng.uniform(-INITIAL_RANDOM, INITIAL_RANDOM);
        let fy = rng.uniform(-INITIAL_RANDOM, INITIAL_RANDOM);
        let world = self.world.as_mut().expect("built");
        world.w.bodies[world.lander].add_force(Vector::new(fx as f32, fy as f32), true);
        if self.opts.enable_wind {
            self.wind_idx = rng.integers(-9999, 9999);
            self.torque_idx = rng.integers(-9999, 9999);
        }
        // a copy: the env's own stream (for the next unseeded reset) does not see the
        // dispersion draws, where Gymnasium's does — LunarLander's steps are not bit-exact anyway
        self.rng = rng.clone();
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
        let pose = LanderPose { hull, joints: [joint(0, LEG_SIDES[0]), joint(1, LEG_SIDES[1])] };
        self.world = Some(World::build(self.opts.gravity, &self.smooth_y, &pose));
        self.wind_idx = state[29] as i64;
        self.torque_idx = state[30] as i64;
        self.angle = state[2];
        self.game_over = false;
        self.awake = true;
        self.sleep = SleepClock::default();
        self.prev_shaping = None;
        let world = self.world.as_ref().expect("built");
        let touching = |c| world.touching(c);
        self.leg_contact = [touching(world.leg_colliders[0]), touching(world.leg_colliders[1])];
        let hull = world.velocities()[0];
        self.update_obs(hull);
    }

    fn scene(&self) -> Scene {
        self.draw()
    }

    fn heuristic(&self, obs: &[f32], out: &mut [f32]) -> Option<i64> {
        if self.opts.continuous {
            heuristic(obs, Some(out));
            None
        } else {
            Some(heuristic(obs, None))
        }
    }
}

/// The registry's entries of the discrete and the continuous lander.
pub(super) const ENTRY: EnvEntry =
    EnvEntry::native("LunarLander-v3", "lunarlander", include_str!("../../../assets/lunarlander.toml"), || {
        boxed(LunarLander::new(LunarLanderOptions::default()))
    })
    .with_options(|o| Ok(boxed(LunarLander::new(LunarLanderOptions::from_pairs(false, o)?))));
pub(super) const CONTINUOUS_ENTRY: EnvEntry = EnvEntry::native(
    "LunarLanderContinuous-v3",
    "lunarlander-continuous",
    include_str!("../../../assets/lunarlander-continuous.toml"),
    || boxed(LunarLander::new(LunarLanderOptions { continuous: true, ..Default::default() })),
)
.with_options(|o| Ok(boxed(LunarLander::new(LunarLanderOptions::from_pairs(true, o)?))));
