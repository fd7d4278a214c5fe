//! MountainCar-v0 and MountainCarContinuous-v0 over boxes, in the envs' operation order.
//! MountainCar is all f64. MountainCarContinuous mixes numpy float32 and Python floats (see
//! `envs/mountain_car_continuous.rs`): every operation there is widened to hold its float32
//! rounding and every constant to hold its float32 value, which covers both promotions.

use super::{ActionSet, BoxDynamics, Termination};
use crate::interval::{Iv, IvBox};

use crate::envs::mountain_car::{FORCE, GOAL_POSITION, GRAVITY, MAX_POSITION, MAX_SPEED, MIN_POSITION};
use crate::envs::mountain_car_continuous as continuous;
use continuous::{GOAL_POSITION as GOAL_CONTINUOUS, MAX_ACTION, MIN_ACTION, POWER};

/// MountainCar-v0 over boxes of (position, velocity).
pub struct MountainCarBox;

/// MountainCarContinuous-v0 over boxes of (position, velocity).
pub struct MountainCarContinuousBox;

/// `velocity = 0` where the car stands at the left wall moving left, over boxes.
fn wall_stop(position: Iv, velocity: Iv) -> Iv {
    if position.lo > MIN_POSITION || velocity.lo >= 0.0 {
        velocity
    } else if position.hi == MIN_POSITION {
        Iv::new(velocity.lo.max(0.0), velocity.hi.max(0.0))
    } else {
        Iv::new(velocity.lo, velocity.hi.max(0.0))
    }
}

/// Termination at `position >= goal && velocity >= 0`.
fn termination(s: &[Iv], goal: f64) -> Termination {
    if s[0].lo >= goal && s[1].lo >= 0.0 {
        Termination::Always
    } else if s[0].hi >= goal && s[1].hi >= 0.0 {
        Termination::Maybe
    } else {
        Termination::Never
    }
}

/// The states of `s` that do not terminate at `goal`, as a box.
fn continuing(s: &[Iv], goal: f64) -> Option<IvBox> {
    match termination(s, goal) {
        Termination::Always => None,
        Termination::Never => Some(s.to_vec()),
        // moving right: not yet at the goal; at or past the goal: moving left
        Termination::Maybe if s[1].lo >= 0.0 => Some(vec![Iv::new(s[0].lo, goal.next_down()), s[1]]),
        Termination::Maybe if s[0].lo >= goal => Some(vec![s[0], Iv::new(s[1].lo, (-0.0f64).next_down())]),
        Termination::Maybe => Some(s.to_vec()),
    }
}

impl BoxDynamics for MountainCarBox {
    fn state_names(&self) -> &'static [&'static str] {
        &["position", "velocity"]
    }
    fn observe(&self, s: &[Iv]) -> IvBox {
        s.iter().map(|v| v.to_f32()).collect()
    }
    fn step(&self, s: &[Iv], action: &ActionSet) -> IvBox {
        let a = match action {
            ActionSet::Discrete(a) => *a as f64,
            ActionSet::Continuous(_) => unreachable!("a discrete env"),
        };
        let (position, velocity) = (s[0], s[1]);
        let push = Iv::point((a - 1.0) * FORCE);
        let hill = position.scale(3.0).cos().scale(-GRAVITY);
        let velocity = velocity.add(push.add(hill)).clamp(-MAX_SPEED, MAX_SPEED);
        let position = position.add(velocity).clamp(MIN_POSITION, MAX_POSITION);
        vec![position, wall_stop(position, velocity)]
    }
    fn termination(&self, s: &[Iv]) -> Termination {
        termination(s, GOAL_POSITION)
    }
    fn continuing(&self, s: &[Iv]) -> Option<IvBox> {
        continuing(s, GOAL_POSITION)
    }
}

impl BoxDynamics for MountainCarContinuousBox {
    fn state_names(&self) -> &'static [&'static str] {
        &["position", "velocity"]
    }
    fn observe(&self, s: &[Iv]) -> IvBox {
        s.iter().map(|v| v.to_f32()).collect()
    }
    fn step(&self, s: &[Iv], action: &ActionSet) -> IvBox {
        let ActionSet::Continuous(a) = action else { unreachable!("a continuous env") };
        let c = Iv::const_f32_or_f64;
        let (position, velocity) = (s[0], s[1]);
        let force = a[0].clamp(MIN_ACTION, MAX_ACTION);
        let three_pos = c(3.0).mul(position).round_f32();
        let hill = three_pos.cos().scale(continuous::GRAVITY).round_f32();
        let velocity = velocity.add(force.mul(c(POWER)).round_f32().sub(hill).round_f32()).round_f32();
        let velocity = clamp_either(velocity, -MAX_SPEED, MAX_SPEED);
        let position = clamp_either(position.add(velocity).round_f32(), MIN_POSITION, MAX_POSITION);
        // the wall test compares with -1.2 in float32 or f64: either counts
        let at_wall = position.lo <= MIN_POSITION.max(MIN_POSITION as f32 as f64);
        let velocity = if at_wall && velocity.lo < 0.0 { Iv::new(velocity.lo, velocity.hi.max(0.0)) } else { velocity };
        // the state is stored as float32 after the step
        vec![position.to_f32(), velocity.to_f32()]
    }
    fn termination(&self, s: &[Iv]) -> Termination {
        // the env decides on the values before their float32 storage, in float32 or f64:
        // certain only a float32 step past 0.45, possible from one float32 step below it
        let (sure, maybe) = (GOAL_CONTINUOUS + 1e-7, GOAL_CONTINUOUS - 1e-7);
        if s[0].lo >= sure && s[1].lo > 1e-30 {
            Termination::Always
        } else if s[0].hi >= maybe && s[1].hi >= -1e-30 {
            Termination::Maybe
        } else {
            Termination::Never
        }
    }
    fn continuing(&self, s: &[Iv]) -> Option<IvBox> {
        (self.termination(s) != Termination::Always).then(|| s.to_vec())
    }
}

/// `clamp(v, lo, hi)` where each bound may be its f64 or its float32 value (the hull of all four).
fn clamp_either(v: Iv, lo: f64, hi: f64) -> Iv {
    let los = [lo, lo as f32 as f64];
    let his = [hi, hi as f32 as f64];
    let (mut a, mut b) = (f64::INFINITY, f64::NEG_INFINITY);
    for l in los {
        for h in his {
            a = a.min(v.lo.clamp(l, h));
            b = b.max(v.hi.clamp(l, h));
        }
    }
    Iv::new(a, b)
}
