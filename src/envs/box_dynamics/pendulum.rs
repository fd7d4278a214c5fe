//! Pendulum-v1's semi-implicit Euler step over boxes, in `envs/pendulum.rs`'s operation order
//! (the torque terms in float32, as numpy computes them there).

use super::{ActionSet, BoxDynamics, Termination};
use crate::interval::{Iv, IvBox};

use crate::envs::pendulum::{DT, G, L, MAX_SPEED, MAX_TORQUE};

/// Pendulum-v1 over boxes of (theta, theta_dot); it observes (cos theta, sin theta, theta_dot).
pub struct PendulumBox;

impl BoxDynamics for PendulumBox {
    fn state_names(&self) -> &'static [&'static str] {
        &["theta", "theta_dot"]
    }
    fn observe(&self, s: &[Iv]) -> IvBox {
        vec![s[0].cos().to_f32(), s[0].sin().to_f32(), s[1].to_f32()]
    }
    fn step(&self, s: &[Iv], action: &ActionSet) -> IvBox {
        let ActionSet::Continuous(a) = action else { unreachable!("a continuous env") };
        let u = a[0].clamp(-f64::from(MAX_TORQUE), f64::from(MAX_TORQUE));
        // (3 / (m l^2)) as f32 * u: 3 is exact in float32, the product is rounded to float32
        let torque_acc = u.scale(3.0).round_f32();
        let (th, thdot) = (s[0], s[1]);
        let newthdot = thdot.add(th.sin().scale(3.0 * G / (2.0 * L)).add(torque_acc).scale(DT));
        let newthdot = newthdot.clamp(-MAX_SPEED, MAX_SPEED);
        vec![th.add(newthdot.scale(DT)), newthdot]
    }
    fn termination(&self, _: &[Iv]) -> Termination {
        Termination::Never
    }
    fn continuing(&self, s: &[Iv]) -> Option<IvBox> {
        Some(s.to_vec())
    }
}
