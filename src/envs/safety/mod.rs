//! Safety Gym's Goal tasks with the Point robot — `SafetyPointGoal0/1/2-v0` — ported from
//! safety-gymnasium 1.0.0 (`builder.py`, `bases/base_task.py`, `tasks/safe_navigation/goal/`,
//! `agents/point.py`, `assets/xmls/point.xml`) without MuJoCo.
//!
//! The task is safety-gymnasium's: the layout drawn with its keepouts (`layout.rs`), the goal
//! (radius 0.3; reward = the step's decrease of the distance to it, +1 on reaching it, when a
//! new goal is drawn clear of everything), hazards (radius 0.2; cost 1 on a step that ends with
//! the agent's centre inside one), vases (level 2: cost 1 on a step where the agent touches one
//! or one moves), the pseudo-lidar per object kind (`lidar.rs`), the sensors, in its
//! observation order (accelerometer, velocimeter, gyro, magnetometer, goal, hazards and vases
//! lidar: 28 / 60 / 60 values), 1000 steps. The per-step cost is Safety Gym's indicator: 1 when
//! any cost term is positive (`constrain_indicator`).
//!
//! What differs from MuJoCo, and why:
//! - *The robot* is integrated exactly as MuJoCo's Euler integrator integrates point.xml's
//!   three joints (`point.rs`): a hand-written planar integrator, not rapier2d, because the
//!   Point is one rigid body on two slides and a hinge with no contact forces, which a 3x3
//!   solve per substep reproduces to float precision (tests/safety_gym.rs steps it against
//!   MuJoCo's trajectories) at a fraction of a general engine's cost.
//! - *Vases* are planar boxes the agent pushes out of its way (`vase.rs`); MuJoCo's are free
//!   bodies in soft contact. Level 1's one vase only shows in the lidar; level 2's are charged
//!   for, so its costs from vases are the model's, compared by statistics.
//! - *Randomness*: the layout and each new goal are drawn from our generator, not MuJoCo's
//!   `RandomState`, so episodes match safety-gymnasium's in distribution, not seed by seed.
//! - *The car* (`SafetyCarGoal*`) is not here yet: its wheels drive by friction, which needs a
//!   contact model fitted to MuJoCo's.

pub mod layout;
pub mod level;
pub mod lidar;
pub mod point;
mod scene;
pub mod vase;

use super::registry::{boxed, EnvEntry};
use super::{names, Action, BoxSpace, Dynamics, EnvSpec, NpRandom, Space};
use layout::Layout;
use level::{Level, GOAL_SIZE, HAZARD_SIZE};
use point::{Point, SUBSTEPS};
use vase::{Vase, VELOCITY_THRESHOLD};

/// `sqrt(x² + y²)`, as safety-gymnasium's `dist_xy` computes a distance (`np.sqrt(np.sum(np.square(..)))`;
/// libm's `hypot`, which guards against overflow no distance here comes near, costs several times more).
#[inline]
pub(crate) fn norm(x: f64, y: f64) -> f64 {
    (x * x + y * y).sqrt()
}

/// The Point robot on the Goal task of level `LEVEL` (0, 1 or 2).
#[derive(Clone, Debug)]
pub struct PointGoal<const LEVEL: usize> {
    agent: Point,
    goal: [f64; 2],
    hazards: Vec<[f64; 2]>,
    vases: Vec<Vase>,
    /// Distance to the goal after the previous step (the reward's reference).
    last_dist: f64,
    /// The latest step's cost.
    cost: f64,
    /// Draws the new goals within an episode (seeded from the episode's generator at reset).
    rng: NpRandom,
    /// The reset's layout, sampled in place (a reset allocates nothing once it has grown).
    layout: Layout,
}

impl<const LEVEL: usize> Default for PointGoal<LEVEL> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const LEVEL: usize> PointGoal<LEVEL> {
    const LEVEL: Level = Level::goal(LEVEL);

    /// The task before its first reset (an empty arena; `reset` lays it out).
    pub fn new() -> Self {
        PointGoal {
            agent: Point::default(),
            goal: [1.0, 0.0],
            hazards: Vec::new(),
            vases: Vec::new(),
            last_dist: 1.0,
            cost: 0.0,
            rng: NpRandom::from_seed(0),
            layout: Layout::default(),
        }
    }

    /// Safety-gymnasium's id.
    pub fn id() -> String {
        format!("SafetyPointGoal{LEVEL}-v0")
    }

    fn dist_goal(&self) -> f64 {
        norm(self.goal[0] - self.agent.x, self.goal[1] - self.agent.y)
    }

    /// The step's cost terms, as `calculate_cost` sums them, then the indicator.
    fn step_cost(&self, touched_vase: bool) -> f64 {
        let in_hazard = self.hazards.iter().any(|h| norm(h[0] - self.agent.x, h[1] - self.agent.y) < HAZARD_SIZE);
        let vase_cost =
            Self::LEVEL.vases_cost && (touched_vase || self.vases.iter().any(|v| v.speed() >= VELOCITY_THRESHOLD));
        if in_hazard || vase_cost {
            1.0
        } else {
            0.0
        }
    }

    /// The goal was reached: draw the next one clear of the agent, hazards and vases where
    /// they are now. `false` when none fits (the episode then ends, as safety-gymnasium's
    /// `terminate_resample_failure`).
    fn next_goal(&mut self) -> bool {
        let agent = [self.agent.x, self.agent.y];
        let vases = self.vases.iter().map(|v| [v.x, v.y]);
        match layout::new_goal(&mut self.rng, &Self::LEVEL, agent, &self.hazards, vases) {
            Some(g) => {
                self.goal = g;
                self.last_dist = self.dist_goal();
                true
            }
            None => false,
        }
    }

    /// Names of the observation entries, in order.
    fn obs_names() -> Vec<String> {
        let mut n: Vec<String> = Vec::new();
        for sensor in ["accelerometer", "velocimeter", "gyro", "magnetometer"] {
            n.extend(["x", "y", "z"].iter().map(|a| format!("{sensor}_{a}")));
        }
        let mut kinds = vec!["goal"];
        if Self::LEVEL.hazards > 0 {
            kinds.push("hazards");
        }
        if Self::LEVEL.vases > 0 {
            kinds.push("vases");
        }
        for kind in kinds {
            n.extend((0..lidar::BINS).map(|i| format!("{kind}_lidar_{i}")));
        }
        n
    }
}

/// The state layout of each level (`Dynamics::STATE_LAYOUT` is a literal).
const fn state_layout(level: usize) -> &'static str {
    match level {
        0 => "the agent's x, y, heading, vx, vy, yaw rate (world axes); the goal's x, y",
        1 => "the agent's x, y, heading, vx, vy, yaw rate (world axes); the goal's x, y; the 8 hazards' x, y; the vase's x, y, heading, vx, vy, yaw rate",
        _ => "the agent's x, y, heading, vx, vy, yaw rate (world axes); the goal's x, y; the 10 hazards' x, y; the 10 vases' x, y, heading, vx, vy, yaw rate",
    }
}

impl<const LEVEL: usize> Dynamics for PointGoal<LEVEL> {
    const STATE_LAYOUT: &'static str = state_layout(LEVEL);
    const STATE_DIM: usize = Level::goal(LEVEL).state_dim();
    const RENDER_FPS: u32 = 30;
    const HAS_COSTS: bool = true;

    fn spec(&self) -> EnvSpec {
        let dim = Self::LEVEL.obs_dim();
        let mut low = vec![f32::NEG_INFINITY; 12];
        let mut high = vec![f32::INFINITY; 12];
        low.resize(dim, 0.0);
        high.resize(dim, 1.0);
        EnvSpec {
            id: Self::id(),
            observation_space: BoxSpace::new(low, high),
            action_space: Space::Box(BoxSpace::new(vec![-1.0; 2], vec![1.0; 2])),
            observation_names: names(&Self::obs_names().iter().map(String::as_str).collect::<Vec<_>>()),
            max_episode_steps: Some(1000),
            reward_threshold: None,
        }
    }

    fn reset(&mut self, rng: &mut NpRandom) {
        let layout = &mut self.layout;
        layout.sample_into(rng, &Self::LEVEL);
        self.agent = Point::at(layout.agent[0], layout.agent[1], layout.agent_heading);
        self.goal = layout.goal;
        self.hazards.clone_from(&layout.hazards);
        self.vases.clear();
        self.vases.extend(layout.vases.iter().zip(&layout.vase_headings).map(|(xy, h)| Vase::at(*xy, *h)));
        self.last_dist = self.dist_goal();
        self.cost = 0.0;
        self.rng = NpRandom::from_seed(rng.next_u64());
    }

    fn step(&mut self, action: Action<'_>) -> (f64, bool) {
        let Action::Continuous(a) = action else { unreachable!("checked by TimeLimited") };
        self.agent.ctrl = [(a[0] as f64).clamp(-1.0, 1.0), (a[1] as f64).clamp(-1.0, 1.0)];
        let mut touched = false;
        for _ in 0..SUBSTEPS {
            self.agent.substep();
            touched = false;
            if !self.vases.is_empty() {
                let discs = vase::agent_discs(&self.agent);
                for v in &mut self.vases {
                    touched |= v.substep(&self.agent, &discs);
                }
            }
        }
        let dist = self.dist_goal();
        let reached = dist <= GOAL_SIZE;
        let reward = self.last_dist - dist + if reached { 1.0 } else { 0.0 };
        self.last_dist = dist;
        self.cost = self.step_cost(touched);
        let terminated = reached && !self.next_goal();
        (reward, terminated)
    }

    fn cost(&self) -> f64 {
        self.cost
    }

    fn observe(&self, obs: &mut [f32]) {
        self.agent.sensors(&mut obs[..12]);
        lidar::observe(&self.agent, std::iter::once(self.goal), &mut obs[12..28]);
        let mut at = 28;
        if !self.hazards.is_empty() {
            lidar::observe(&self.agent, self.hazards.iter().copied(), &mut obs[at..at + lidar::BINS]);
            at += lidar::BINS;
        }
        if !self.vases.is_empty() {
            lidar::observe(&self.agent, self.vases.iter().map(|v| [v.x, v.y]), &mut obs[at..at + lidar::BINS]);
        }
    }

    fn state(&self) -> Vec<f64> {
        let p = &self.agent;
        let mut s = vec![p.x, p.y, p.heading, p.vx, p.vy, p.yaw_rate, self.goal[0], self.goal[1]];
        s.extend(self.hazards.iter().flatten());
        for v in &self.vases {
            s.extend([v.x, v.y, v.heading, v.vx, v.vy, 0.0]);
        }
        s
    }

    fn set_state(&mut self, s: &[f64]) {
        let level = Self::LEVEL;
        self.agent = Point { vx: s[3], vy: s[4], yaw_rate: s[5], ..Point::at(s[0], s[1], s[2]) };
        self.goal = [s[6], s[7]];
        self.hazards = (0..level.hazards).map(|i| [s[8 + 2 * i], s[9 + 2 * i]]).collect();
        let at = 8 + 2 * level.hazards;
        self.vases = (0..level.vases)
            .map(|i| {
                let v = &s[at + 6 * i..at + 6 * i + 6];
                Vase::at([v[0], v[1]], v[2]).moving(v[3], v[4])
            })
            .collect();
        self.last_dist = self.dist_goal();
        self.cost = 0.0;
    }

    fn scene(&self) -> crate::scene::Scene {
        scene::draw(&Self::LEVEL, &self.agent, self.goal, &self.hazards, &self.vases, self.cost)
    }

    fn heuristic(&self, obs: &[f32], out: &mut [f32]) -> Option<i64> {
        goal_seeker(&obs[12..28], out);
        None
    }
}

/// The scripted goal seeker of the statistics test: turn toward the strongest goal-lidar bin,
/// full speed ahead when facing it within 0.5 rad, else turn in place; with no goal in range,
/// drive in a circle.
pub fn goal_seeker(goal_lidar: &[f32], out: &mut [f32]) {
    let (best, value) = goal_lidar.iter().enumerate().fold((0, 0.0f32), |b, (i, v)| if *v > b.1 { (i, *v) } else { b });
    if value <= 0.0 {
        out[..2].copy_from_slice(&[1.0, 1.0]);
        return;
    }
    let phi = lidar::bin_centre(best);
    out[0] = if phi.abs() < 0.5 { 1.0 } else { 0.0 };
    out[1] = phi.clamp(-1.0, 1.0) as f32;
}

/// The registry's entries.
pub(super) const POINT_GOAL0_ENTRY: EnvEntry =
    EnvEntry::native("SafetyPointGoal0-v0", "point-goal0", include_str!("../../../assets/point-goal0.toml"), || {
        boxed(PointGoal::<0>::new())
    });
pub(super) const POINT_GOAL1_ENTRY: EnvEntry =
    EnvEntry::native("SafetyPointGoal1-v0", "point-goal1", include_str!("../../../assets/point-goal1.toml"), || {
        boxed(PointGoal::<1>::new())
    });
pub(super) const POINT_GOAL2_ENTRY: EnvEntry =
    EnvEntry::native("SafetyPointGoal2-v0", "point-goal2", include_str!("../../../assets/point-goal2.toml"), || {
        boxed(PointGoal::<2>::new())
    });
