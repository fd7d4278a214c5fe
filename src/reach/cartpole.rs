//! CartPole-v1's Euler step over boxes, in `envs/cartpole.rs`'s operation order (all f64).

use super::dynamics::{ActionSet, BoxDynamics, Termination};
use super::interval::{Iv, IvBox};

const GRAVITY: f64 = 9.8;
const MASS_POLE: f64 = 0.1;
const TOTAL_MASS: f64 = MASS_POLE + 1.0;
const LENGTH: f64 = 0.5;
const POLE_MASS_LENGTH: f64 = MASS_POLE * LENGTH;
const FORCE_MAG: f64 = 10.0;
const TAU: f64 = 0.02;
/// Gymnasium's 12 degrees (12 * 2 * pi / 360) and 2.4 m: beyond either the episode ends.
pub const THETA_THRESHOLD: f64 = 12.0 * 2.0 * std::f64::consts::PI / 360.0;
pub const X_THRESHOLD: f64 = 2.4;

/// CartPole-v1 over boxes of (x, x_dot, theta, theta_dot).
pub struct CartPoleBox;

impl BoxDynamics for CartPoleBox {
    fn env_id(&self) -> &'static str {
        "CartPole-v1"
    }
    fn state_names(&self) -> &'static [&'static str] {
        &["x", "x_dot", "theta", "theta_dot"]
    }
    fn observe(&self, s: &[Iv]) -> IvBox {
        s.iter().map(|v| v.to_f32()).collect()
    }
    fn step(&self, s: &[Iv], action: &ActionSet) -> IvBox {
        let force = match action {
            ActionSet::Discrete(1) => FORCE_MAG,
            _ => -FORCE_MAG,
        };
        let (x, x_dot, theta, theta_dot) = (s[0], s[1], s[2], s[3]);
        let (sintheta, costheta) = (theta.sin(), theta.cos());
        let total_mass = Iv::point(TOTAL_MASS);
        let temp = Iv::point(force).add(theta_dot.sqr().scale(POLE_MASS_LENGTH).mul(sintheta)).div(total_mass);
        let denom = Iv::point(4.0 / 3.0).sub(costheta.sqr().scale(MASS_POLE).div(total_mass)).scale(LENGTH);
        let thetaacc = sintheta.scale(GRAVITY).sub(costheta.mul(temp)).div(denom);
        let xacc = temp.sub(thetaacc.scale(POLE_MASS_LENGTH).mul(costheta).div(total_mass));
        vec![
            x.add(x_dot.scale(TAU)),
            x_dot.add(xacc.scale(TAU)),
            theta.add(theta_dot.scale(TAU)),
            theta_dot.add(thetaacc.scale(TAU)),
        ]
    }
    fn termination(&self, s: &[Iv]) -> Termination {
        let (x, th) = (s[0], s[2]);
        let inside = |v: Iv, t: f64| v.within(Iv::new(-t, t));
        let outside = |v: Iv, t: f64| v.lo > t || v.hi < -t;
        if outside(x, X_THRESHOLD) || outside(th, THETA_THRESHOLD) {
            Termination::Always
        } else if inside(x, X_THRESHOLD) && inside(th, THETA_THRESHOLD) {
            Termination::Never
        } else {
            Termination::Maybe
        }
    }
    fn continuing(&self, s: &[Iv]) -> Option<IvBox> {
        let x = s[0].intersect(Iv::new(-X_THRESHOLD, X_THRESHOLD))?;
        let th = s[2].intersect(Iv::new(-THETA_THRESHOLD, THETA_THRESHOLD))?;
        Some(vec![x, s[1], th, s[3]])
    }
    fn max_steps(&self) -> usize {
        500
    }
}
