//! Gymnasium's scripted walker (`BipedalWalkerHeuristics` in `bipedal_walker.py`): stand on
//! one leg and swing the other forward, put it down, push off, switch legs; a PD on each
//! joint's target and on the hull's angle. Driven as the file's `__main__` drives it: from
//! the observation after reset's zero action (which is this env's first observation, see
//! the `Start` note in `mod.rs`), the heuristic of each observation.

/// Which phase of the gait the walker is in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Gait {
    StayOnOneLeg,
    PutOtherDown,
    PushOff,
}

/// The controller's state across steps (a fresh one per episode).
#[derive(Clone, Copy, Debug)]
pub struct WalkerHeuristic {
    gait: Gait,
    moving_leg: usize,
    supporting_knee_angle: f64,
}

/// Faster than this the walker falls forward.
const SPEED: f64 = 0.29;
const SUPPORT_KNEE_ANGLE: f64 = 0.1;

impl Default for WalkerHeuristic {
    fn default() -> Self {
        WalkerHeuristic { gait: Gait::StayOnOneLeg, moving_leg: 0, supporting_knee_angle: SUPPORT_KNEE_ANGLE }
    }
}

/// An optional target as Python's `if target:` takes it: `None` and `0.0` are false.
fn truthy(t: Option<f64>) -> Option<f64> {
    t.filter(|v| *v != 0.0)
}

impl WalkerHeuristic {
    /// The action at observation `obs` (written to `out`, clipped to [−1, 1]).
    pub fn act(&mut self, obs: &[f32], out: &mut [f32]) {
        let s = |i: usize| obs[i] as f64;
        let moving = self.moving_leg;
        let supporting = 1 - moving;
        let (moving_base, supporting_base) = (4 + 5 * moving, 4 + 5 * supporting);
        let mut hip_targ: [Option<f64>; 2] = [None, None];
        let mut knee_targ: [Option<f64>; 2] = [None, None];
        if self.gait == Gait::StayOnOneLeg {
            hip_targ[moving] = Some(1.1);
            knee_targ[moving] = Some(-0.6);
            self.supporting_knee_angle += 0.03;
            if s(2) > SPEED {
                self.supporting_knee_angle += 0.03;
            }
            self.supporting_knee_angle = self.supporting_knee_angle.min(SUPPORT_KNEE_ANGLE);
            knee_targ[supporting] = Some(self.supporting_knee_angle);
            if s(supporting_base) < 0.10 {
                self.gait = Gait::PutOtherDown;
            }
        }
        if self.gait == Gait::PutOtherDown {
            hip_targ[moving] = Some(0.1);
            knee_targ[moving] = Some(SUPPORT_KNEE_ANGLE);
            knee_targ[supporting] = Some(self.supporting_knee_angle);
            if s(moving_base + 4) != 0.0 {
                self.gait = Gait::PushOff;
                self.supporting_knee_angle = s(moving_base + 2).min(SUPPORT_KNEE_ANGLE);
            }
        }
        if self.gait == Gait::PushOff {
            knee_targ[moving] = Some(self.supporting_knee_angle);
            knee_targ[supporting] = Some(1.0);
            if s(supporting_base + 2) > 0.88 || s(2) > 1.2 * SPEED {
                self.gait = Gait::StayOnOneLeg;
                self.moving_leg = 1 - self.moving_leg;
            }
        }
        let mut hip_todo = [0.0f64; 2];
        let mut knee_todo = [0.0f64; 2];
        for leg in 0..2 {
            let base = 4 + 5 * leg;
            if let Some(t) = truthy(hip_targ[leg]) {
                hip_todo[leg] = 0.9 * (t - s(base)) - 0.25 * s(base + 1);
            }
            if let Some(t) = truthy(knee_targ[leg]) {
                knee_todo[leg] = 4.0 * (t - s(base + 2)) - 0.25 * s(base + 3);
            }
            // PID to keep the head straight; the vertical speed damps oscillations
            hip_todo[leg] -= 0.9 * (0.0 - s(0)) - 1.5 * s(1);
            knee_todo[leg] -= 15.0 * s(3);
        }
        let a = [hip_todo[0], knee_todo[0], hip_todo[1], knee_todo[1]];
        for (o, v) in out.iter_mut().zip(a) {
            *o = (0.5 * v).clamp(-1.0, 1.0) as f32;
        }
    }
}
