//! CartPole-v1's Euler step over boxes, in `envs/cartpole.rs`'s operation order (all f64).

use super::{ActionSet, BoxDynamics, Termination};
use crate::interval::{Iv, IvBox};

use crate::envs::cartpole::{
    FORCE_MAG, GRAVITY, LENGTH, MASS_POLE, POLE_MASS_LENGTH, TAU, THETA_THRESHOLD, TOTAL_MASS, X_THRESHOLD,
};

/// CartPole-v1 over boxes of (x, x_dot, theta, theta_dot).
pub struct CartPoleBox;

impl BoxDynamics for CartPoleBox {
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
}
