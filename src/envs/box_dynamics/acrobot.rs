//! Acrobot-v1's RK4 step over boxes, in `envs/acrobot.rs`'s operation order (all f64): the
//! four stages of `_dsdt` in interval arithmetic, then the angle wrap and velocity clip.
//!
//! How far it gets: RK4 evaluated naively over boxes re-uses the state in every stage, so
//! each step multiplies a box's width by roughly (1 + dt·L + ...) where L is the interval
//! Lipschitz bound of the accelerations (about 10 per rad near hanging). The tube is useful
//! for the first seconds of an episode (docs/reach.md), not for a swing-up.

use super::{ActionSet, BoxDynamics, Termination};
use crate::envs::acrobot::{AVAIL_TORQUE, DT, G, I1, I2, L1, LC1, LC2, M1, M2, MAX_VEL_1, MAX_VEL_2};
use crate::interval::{Iv, IvBox};
use std::f64::consts::PI;

/// Acrobot-v1 over boxes of (theta1, theta2, dtheta1, dtheta2).
pub struct AcrobotBox;

/// `_dsdt` over a box, in the env's operation order (constants folded as Python folds them).
fn dsdt(s: [Iv; 4], a: f64) -> [Iv; 4] {
    let [theta1, theta2, dtheta1, dtheta2] = s;
    let (sin2, cos2) = (theta2.sin(), theta2.cos());
    let d1 = Iv::point((L1 * L1) + (LC2 * LC2))
        .add(cos2.scale(2.0 * L1 * LC2))
        .scale(M2)
        .shift(M1 * (LC1 * LC1))
        .shift(I1)
        .shift(I2);
    let d2 = cos2.scale(L1 * LC2).shift(LC2 * LC2).scale(M2).shift(I2);
    let phi2 = theta1.add(theta2).shift(-PI / 2.0).cos().scale(M2 * LC2 * G);
    let phi1 = dtheta2
        .sqr()
        .scale(-M2 * L1 * LC2)
        .mul(sin2)
        .sub(dtheta2.scale(2.0 * M2 * L1 * LC2).mul(dtheta1).mul(sin2))
        .add(theta1.shift(-PI / 2.0).cos().scale((M1 * LC1 + M2 * L1) * G))
        .add(phi2);
    let num = Iv::point(a).add(d2.div(d1).mul(phi1)).sub(dtheta1.sqr().scale(M2 * L1 * LC2).mul(sin2)).sub(phi2);
    let ddtheta2 = num.div(Iv::point(M2 * (LC2 * LC2) + I2).sub(d2.sqr().div(d1)));
    let ddtheta1 = d2.mul(ddtheta2).add(phi1).div(d1).neg();
    [dtheta1, dtheta2, ddtheta1, ddtheta2]
}

/// `y + h * k`, elementwise.
fn axpy(y: [Iv; 4], h: f64, k: [Iv; 4]) -> [Iv; 4] {
    std::array::from_fn(|i| y[i].add(k[i].scale(h)))
}

/// Gymnasium's `wrap` into [-pi, pi] over an interval: shifted by whole periods where the
/// whole interval moves alike, else the hull of both sides, [-pi, pi].
fn wrap(x: Iv) -> Iv {
    let diff = PI - (-PI);
    if x.width() >= diff {
        return Iv::new(-PI, PI);
    }
    let mut x = x;
    while x.lo > PI {
        x = x.shift(-diff);
    }
    while x.hi < -PI {
        x = x.shift(diff);
    }
    if x.lo >= -PI && x.hi <= PI {
        x
    } else {
        Iv::new(-PI, PI)
    }
}

/// The tip's height above the pivot in link lengths, −cos θ1 − cos(θ2 + θ1): above 1 ends the episode.
fn tip_height(s: &[Iv]) -> Iv {
    s[0].cos().neg().sub(s[1].add(s[0]).cos())
}

impl BoxDynamics for AcrobotBox {
    fn state_names(&self) -> &'static [&'static str] {
        &["theta1", "theta2", "dtheta1", "dtheta2"]
    }
    fn observe(&self, s: &[Iv]) -> IvBox {
        let f = |v: Iv| v.to_f32();
        vec![f(s[0].cos()), f(s[0].sin()), f(s[1].cos()), f(s[1].sin()), f(s[2]), f(s[3])]
    }
    fn step(&self, s: &[Iv], action: &ActionSet) -> IvBox {
        let ActionSet::Discrete(a) = action else { unreachable!("a discrete env") };
        let torque = AVAIL_TORQUE[*a];
        let y0 = [s[0], s[1], s[2], s[3]];
        let k1 = dsdt(y0, torque);
        let k2 = dsdt(axpy(y0, DT / 2.0, k1), torque);
        let k3 = dsdt(axpy(y0, DT / 2.0, k2), torque);
        let k4 = dsdt(axpy(y0, DT, k3), torque);
        let ns: [Iv; 4] = std::array::from_fn(|i| {
            y0[i].add(k1[i].add(k2[i].scale(2.0)).add(k3[i].scale(2.0)).add(k4[i]).scale(DT / 6.0))
        });
        vec![wrap(ns[0]), wrap(ns[1]), ns[2].clamp(-MAX_VEL_1, MAX_VEL_1), ns[3].clamp(-MAX_VEL_2, MAX_VEL_2)]
    }
    fn termination(&self, s: &[Iv]) -> Termination {
        let h = tip_height(s);
        if h.lo > 1.0 {
            Termination::Always
        } else if h.hi <= 1.0 {
            Termination::Never
        } else {
            Termination::Maybe
        }
    }
    fn continuing(&self, s: &[Iv]) -> Option<IvBox> {
        (tip_height(s).lo <= 1.0).then(|| s.to_vec())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::{make, Action};

    /// The box step holds the env's own step from states sampled in the box, for every torque,
    /// near hanging and where the first angle wraps past pi.
    #[test]
    fn the_box_step_holds_the_env_step() {
        for (lo, w) in
            [([-0.3, 0.2, -0.5, 1.0], [0.05, 0.05, 0.1, 0.1]), ([3.0, -0.1, 1.5, 0.0], [0.1, 0.05, 0.2, 0.1])]
        {
            holds(lo, w);
        }
    }

    fn holds(lo: [f64; 4], w: [f64; 4]) {
        let b: IvBox = (0..4).map(|i| Iv::new(lo[i], lo[i] + w[i])).collect();
        let mut env = make("Acrobot-v1").unwrap();
        for a in 0..3 {
            let out = AcrobotBox.step(&b, &ActionSet::Discrete(a));
            for k in 0..81 {
                let s: Vec<f64> =
                    (0..4).map(|i| lo[i] + w[i] * ((k / 3usize.pow(i as u32)) % 3) as f64 / 2.0).collect();
                env.set_state(&s).unwrap();
                env.step(Action::Discrete(a as i64)).unwrap();
                let next = env.state();
                assert!(
                    out.iter().zip(&next).all(|(v, x)| v.lo <= *x && *x <= v.hi),
                    "{s:?} -> {next:?} outside {out:?}"
                );
            }
        }
    }
}
