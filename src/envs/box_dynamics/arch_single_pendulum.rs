//! ARCH-COMP's single inverted pendulum over boxes: a validated enclosure of the ODE's flow over
//! one control period under every torque of an interval (the env's `flow` is its RK4).
//!
//! Each of `SUBSTEPS` substeps of length h takes the classic two pieces of interval Taylor
//! integration:
//! - an a-priori enclosure B of the solution over [0, h]: B with X + [0, h]·f(B) ⊆ B (Picard's
//!   operator maps B into itself, so every solution from X stays in B over the substep);
//! - a second-order Taylor step with its Lagrange remainder taken over B:
//!   x(h) ∈ X + h·f(X) + h²/2·ẍ(B).
//!
//! The hull of the a-priori boxes holds the whole continuous trajectory over the period
//! (`between`: ARCH-COMP's property is stated for every time in [0.5 s, 1 s], not only at the
//! control steps). The enclosure holds the exact flow; the env's RK4 differs from it by its local error (about
//! h⁵ times the fifth derivative per substep, below 1e-13 per period on the benchmark's states),
//! which `RK4_MARGIN` covers with four orders to spare, so the env's own next state lies inside
//! too. Every interval operation rounds outward.

use super::{ActionSet, BoxDynamics, Termination};
use crate::envs::arch_single_pendulum::{FRICTION, GRAVITY, LENGTH, MASS, MAX_TORQUE, PERIOD};
use crate::interval::{Iv, IvBox, ENTIRE};

/// Substeps of the enclosure per control period.
const SUBSTEPS: usize = 10;
/// Picard iterations before a substep gives up (its result is then the whole plane: sound).
const MAX_PICARD: usize = 30;
/// Outward margin per period for the env's RK4 against the exact flow.
const RK4_MARGIN: f64 = 1e-9;

/// The single pendulum over boxes of (θ, θ'); it observes the state as f32.
pub struct ArchSinglePendulumBox;

/// θ'' from θ, θ' and the torque: g / L · sin θ + (T − c θ') / (m L²).
fn accel(th: Iv, thdot: Iv, torque: Iv) -> Iv {
    let m_l2 = MASS * LENGTH * LENGTH;
    th.sin().scale(GRAVITY / LENGTH).add(torque.sub(thdot.scale(FRICTION)).scale(1.0 / m_l2))
}

/// The third derivative of θ: d/dt θ'' = g / L · cos θ · θ' − c / (m L²) · θ''.
fn jerk(th: Iv, thdot: Iv, thddot: Iv) -> Iv {
    let m_l2 = MASS * LENGTH * LENGTH;
    th.cos().scale(GRAVITY / LENGTH).mul(thdot).sub(thddot.scale(FRICTION / m_l2))
}

/// A box holding every solution from `x` over [0, h] under `torque`, if Picard's iteration finds one.
fn a_priori(x: [Iv; 2], torque: Iv, h: f64) -> Option<[Iv; 2]> {
    let span = Iv::new(0.0, h);
    let picard = |b: [Iv; 2]| [x[0].add(span.mul(b[1])), x[1].add(span.mul(accel(b[0], b[1], torque)))];
    let inflate = |v: Iv| {
        let pad = 0.1 * v.width() + 1e-12 * (1.0 + v.lo.abs().max(v.hi.abs()));
        Iv::new(v.lo - pad, v.hi + pad)
    };
    let mut b = picard(x).map(inflate);
    for _ in 0..MAX_PICARD {
        let next = picard(b);
        if next[0].within(b[0]) && next[1].within(b[1]) {
            return Some(next);
        }
        b = [inflate(next[0].hull(b[0])), inflate(next[1].hull(b[1]))];
    }
    None
}

/// One substep: the Taylor step of order 2 with its remainder over the a-priori box, and that box.
fn substep(x: [Iv; 2], torque: Iv, h: f64) -> Option<([Iv; 2], [Iv; 2])> {
    let b = a_priori(x, torque, h)?;
    let b_acc = accel(b[0], b[1], torque);
    let half_h2 = Iv::point(h * h / 2.0);
    let th = x[0].add(x[1].scale(h)).add(half_h2.mul(b_acc));
    let thdot = x[1].add(accel(x[0], x[1], torque).scale(h)).add(half_h2.mul(jerk(b[0], b[1], b_acc)));
    Some(([th, thdot], b))
}

/// The states of `s` after one control period under every torque of `action`, and a box
/// holding every state on the way; `None` where an a-priori enclosure was not found.
fn period(s: &[Iv], action: &ActionSet) -> Option<([Iv; 2], [Iv; 2])> {
    let ActionSet::Continuous(a) = action else { unreachable!("a continuous env") };
    // the env reads the f32 action as f64 and clips it: both exact on the interval's ends
    let torque = a[0].clamp(-MAX_TORQUE, MAX_TORQUE);
    let h = PERIOD / SUBSTEPS as f64;
    let (mut x, mut on_the_way) = ([s[0], s[1]], [s[0], s[1]]);
    for _ in 0..SUBSTEPS {
        let (next, b) = substep(x, torque, h)?;
        on_the_way = [on_the_way[0].hull(b[0]), on_the_way[1].hull(b[1])];
        x = next;
    }
    Some((x, on_the_way))
}

/// `v` widened by the env's RK4 margin.
fn with_margin(v: &[Iv; 2]) -> IvBox {
    v.iter().map(|v| Iv::new(v.lo - RK4_MARGIN, v.hi + RK4_MARGIN)).collect()
}

impl BoxDynamics for ArchSinglePendulumBox {
    fn state_names(&self) -> &'static [&'static str] {
        &["theta", "theta_dot"]
    }
    fn observe(&self, s: &[Iv]) -> IvBox {
        vec![s[0].to_f32(), s[1].to_f32()]
    }
    fn step(&self, s: &[Iv], action: &ActionSet) -> IvBox {
        period(s, action).map_or(vec![ENTIRE; 2], |(x, _)| with_margin(&x))
    }
    fn between(&self, s: &[Iv], action: &ActionSet) -> Option<IvBox> {
        Some(period(s, action).map_or(vec![ENTIRE; 2], |(_, way)| with_margin(&way)))
    }
    fn termination(&self, _: &[Iv]) -> Termination {
        Termination::Never
    }
    fn continuing(&self, s: &[Iv]) -> Option<IvBox> {
        Some(s.to_vec())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::arch_single_pendulum::flow;

    /// The enclosure of a box holds the env's RK4 flow from many of its states, under torques
    /// of the interval, and is not vacuous.
    #[test]
    fn the_enclosure_holds_the_flow_and_is_tight() {
        let (x, torque) = ([Iv::new(1.0, 1.05), Iv::new(0.1, 0.15)], Iv::new(-0.8, -0.6));
        let out = ArchSinglePendulumBox.step(&x, &ActionSet::Continuous(vec![torque]));
        for i in 0..=10 {
            for j in 0..=10 {
                for u in [-0.8, -0.7, -0.6] {
                    let s = [1.0 + 0.005 * i as f64, 0.1 + 0.005 * j as f64];
                    let next = flow(s, u);
                    assert!(out[0].lo <= next[0] && next[0] <= out[0].hi, "{s:?} {u}: {next:?} outside {out:?}");
                    assert!(out[1].lo <= next[1] && next[1] <= out[1].hi, "{s:?} {u}: {next:?} outside {out:?}");
                }
            }
        }
        // the images of the corners span nearly the whole enclosure
        let corners: Vec<[f64; 2]> =
            [(1.0, 0.1, -0.8), (1.05, 0.15, -0.6)].iter().map(|c| flow([c.0, c.1], c.2)).collect();
        assert!(out[0].width() < 1.5 * (corners[1][0] - corners[0][0]).abs(), "{out:?} vs {corners:?}");
        assert!(out[1].width() < 1.5 * (corners[1][1] - corners[0][1]).abs(), "{out:?} vs {corners:?}");
    }

    /// `between` holds the trajectory at every time of the period (Euler in 5,000 steps
    /// from the box's corners, well inside its margins), and it holds both ends.
    #[test]
    fn between_holds_the_whole_trajectory() {
        use crate::envs::arch_single_pendulum::derivative;
        let (x, torque) = ([Iv::new(1.15, 1.2), Iv::new(0.15, 0.2)], Iv::new(-0.7, -0.5));
        let action = ActionSet::Continuous(vec![torque]);
        let way = ArchSinglePendulumBox.between(&x, &action).unwrap();
        let inside = |s: [f64; 2]| way[0].lo <= s[0] && s[0] <= way[0].hi && way[1].lo <= s[1] && s[1] <= way[1].hi;
        for (th, thdot, u) in [(1.15, 0.15, -0.7), (1.2, 0.2, -0.5), (1.2, 0.15, -0.7), (1.15, 0.2, -0.5)] {
            let mut s = [th, thdot];
            let h = PERIOD / 5000.0;
            for _ in 0..5000 {
                let d = derivative(s, u);
                s = [s[0] + h * d[0], s[1] + h * d[1]];
                assert!(inside(s), "{s:?} outside {way:?}");
            }
        }
        let end = ArchSinglePendulumBox.step(&x, &action);
        assert!(x.iter().chain(&end).zip(way.iter().chain(&way)).all(|(v, w)| v.within(*w)), "{way:?}");
    }
}
