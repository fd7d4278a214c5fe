//! What a policy may do over a box of observations, decided by the exact verifier: the discrete
//! actions that can be the argmax somewhere in the box, or the range of the continuous action.
//!
//! The verifier reasons about the network as a real function of its f32 weights; the policy
//! runner evaluates it in f32. [`PolicySets`] covers the difference with a rigorous bound on the
//! f32 evaluation error over the box (the dot-product bound gamma_{n+2} (|b| + sum |w||x|) of every
//! layer, propagated through |W|), so no action the runner can take is left out.

use crate::envs::box_dynamics::ActionSet;
use crate::envs::Space;
use crate::interval::Iv;
use crate::nn::{NetF64, ReluNet};
use crate::verify::bounds::objective_upper;
use crate::verify::exact::{decide_nonnegative, Decision};
use crate::verify::property::objective;
use crate::verify::vnnlib::Constraint;
use crate::verify::{ExactOptions, InputBox};

/// A policy network with what is needed to decide its action sets over boxes.
pub struct PolicySets {
    f: NetF64,
    space: Space,
    opts: ExactOptions,
    /// Discrete: `pair[a][b]` the one-output network `f_a - f_b`.
    pair: Vec<Vec<NetF64>>,
    /// Continuous: `(f_j, -f_j)` as one-output networks.
    output: Vec<(NetF64, NetF64)>,
}

/// Outward margin for the rounding of f64 bound arithmetic (as the exact method uses).
fn margin(v: f64) -> f64 {
    1e-12 * (1.0 + v.abs())
}

impl PolicySets {
    /// The sets of `net` acting in `space`, decided with `opts` where bounds alone do not.
    pub fn new(net: ReluNet, space: Space, opts: ExactOptions) -> Self {
        let f = NetF64::from_net(&net);
        let n = net.out_dim();
        let unit = |j: usize, v: f64| {
            let mut coef = vec![0.0; n];
            coef[j] = v;
            coef
        };
        // objective() builds min_k -(a_k . y + c_k): one constraint a = e_b - e_a gives f_a - f_b
        let diff = |a: usize, b: usize| {
            let mut coef = unit(b, 1.0);
            coef[a] = -1.0;
            objective(&f, &[Constraint { coef, constant: 0.0 }])
        };
        let (pair, output) = match &space {
            Space::Discrete(_) => ((0..n).map(|a| (0..n).map(|b| diff(a, b)).collect()).collect(), Vec::new()),
            Space::Box(_) => (
                Vec::new(),
                (0..n)
                    .map(|j| {
                        let up = objective(&f, &[Constraint { coef: unit(j, -1.0), constant: 0.0 }]);
                        let down = objective(&f, &[Constraint { coef: unit(j, 1.0), constant: 0.0 }]);
                        (up, down)
                    })
                    .collect(),
            ),
        };
        PolicySets { f, space, opts, pair, output }
    }

    /// The actions the runner may take at some observation of `obs`: every possible discrete
    /// action, or one box of continuous actions clipped to the action space. Interval and
    /// linear bounds decide; with `exact`, discrete actions they leave open are decided by
    /// the exact method's branch and bound (a witness or a proof). Continuous ranges are the
    /// bounds' (the tube bisects their boxes instead).
    pub fn actions(&self, obs: &[Iv], exact: bool) -> Vec<ActionSet> {
        let bx: InputBox = obs.iter().map(|v| (v.lo, v.hi)).collect();
        let (ibp, err) = bounds_and_f32_error(&self.f, &bx);
        match &self.space {
            Space::Discrete(n) => {
                // interval bounds settle most boxes (those away from a decision boundary): a is
                // out when some b's lowest f32 output beats a's highest
                let low = |b: usize| ibp[b].0 - err[b];
                let high = |a: usize| ibp[a].1 + err[a];
                let best_low = (0..*n).map(low).fold(f64::NEG_INFINITY, f64::max);
                let mut candidates: Vec<usize> = (0..*n).filter(|a| high(*a) >= best_low).collect();
                if candidates.len() > 1 {
                    // linear bounds of f_a - f_b: a is out when some b beats it everywhere
                    let beaten = |a: usize| {
                        (0..*n).any(|b| {
                            b != a && {
                                let (ub, _, _) = objective_upper(&self.pair[a][b], &bx);
                                ub + margin(ub) + err[a] + err[b] < 0.0
                            }
                        })
                    };
                    candidates.retain(|a| !beaten(*a));
                }
                if exact && candidates.len() > 1 {
                    candidates.retain(|a| self.may_be_argmax(*a, &bx, &err));
                }
                candidates.into_iter().map(ActionSet::Discrete).collect()
            }
            Space::Box(b) => {
                let ranges = (0..self.output.len()).map(|j| {
                    let (up, down) = (&self.output[j].0, &self.output[j].1);
                    let (u, d) = (objective_upper(up, &bx).0, objective_upper(down, &bx).0);
                    let (lo, hi) = (ibp[j].0.max(-d - margin(d)), ibp[j].1.min(u + margin(u)));
                    let (a, c) = (b.low[j] as f64, b.high[j] as f64);
                    Iv::new((lo - err[j]).clamp(a, c), (hi + err[j]).clamp(a, c))
                });
                vec![ActionSet::Continuous(ranges.collect())]
            }
        }
    }

    /// Whether some observation of `bx` may make `a` the f32 argmax: not ruled out by a proof
    /// that some `b` beats it by more than the two outputs' f32 errors everywhere.
    fn may_be_argmax(&self, a: usize, bx: &InputBox, err: &[f64]) -> bool {
        let n = self.f.layers.last().expect("a layer").n_out;
        let beats = |b: usize| {
            let mut coef = vec![0.0; n];
            coef[b] = 1.0;
            coef[a] = -1.0;
            // f_b - f_a - (e_a + e_b) <= 0 is necessary for the f32 outputs to have a >= b
            Constraint { coef, constant: -(err[a] + err[b]) }
        };
        let others: Vec<usize> = (0..n).filter(|b| *b != a).collect();
        for &b in &others {
            let d = decide_nonnegative(objective(&self.f, &[beats(b)]), bx, &self.opts, None);
            if matches!(d, Decision::Below { .. }) {
                return false;
            }
        }
        if others.len() < 2 {
            return true;
        }
        let all: Vec<Constraint> = others.iter().map(|b| beats(*b)).collect();
        !matches!(decide_nonnegative(objective(&self.f, &all), bx, &self.opts, None), Decision::Below { .. })
    }
}

/// A bound on |f32 evaluation - real value| of every output of `f` over `bx` (f32 inputs).
pub fn f32_error(f: &NetF64, bx: &InputBox) -> Vec<f64> {
    bounds_and_f32_error(f, bx).1
}

/// Interval bounds of every output of `f` over `bx` (real values), and the bound on their f32
/// evaluation error.
pub fn bounds_and_f32_error(f: &NetF64, bx: &InputBox) -> (Vec<(f64, f64)>, Vec<f64>) {
    let u = f64::from(f32::EPSILON) / 2.0;
    // magnitudes of the layer's inputs (real values) and the error carried in them
    let mut lo: Vec<f64> = bx.iter().map(|b| b.0).collect();
    let mut hi: Vec<f64> = bx.iter().map(|b| b.1).collect();
    let mut err = vec![0.0; lo.len()];
    for layer in &f.layers {
        let n = layer.n_in;
        let gamma = (n + 2) as f64 * u / (1.0 - (n + 2) as f64 * u);
        let (mut nlo, mut nhi, mut nerr) = (vec![0.0; layer.n_out], vec![0.0; layer.n_out], vec![0.0; layer.n_out]);
        for o in 0..layer.n_out {
            let row = &layer.w[o * n..(o + 1) * n];
            let (mut a, mut b) = (layer.b[o], layer.b[o]);
            let (mut mag, mut carried) = (layer.b[o].abs(), 0.0);
            for i in 0..n {
                let w = row[i];
                let (p, q) = (w * lo[i], w * hi[i]);
                a += p.min(q);
                b += p.max(q);
                mag += w.abs() * (lo[i].abs().max(hi[i].abs()) + err[i]);
                carried += w.abs() * err[i];
            }
            let e = (carried + gamma * mag) * (1.0 + 4.0 * u);
            // relu is 1-Lipschitz: the error passes through unchanged at most
            if layer.relu {
                a = a.max(0.0);
                b = b.max(0.0);
            }
            (nlo[o], nhi[o], nerr[o]) = (a, b, e);
        }
        (lo, hi, err) = (nlo, nhi, nerr);
    }
    // the f64 bound arithmetic itself is rounded: a relative hair more (and so are the bounds)
    let hair = |v: f64| 1e-12 * (1.0 + v.abs());
    let bounds = lo.iter().zip(&hi).map(|(a, b)| (a - hair(*a), b + hair(*b))).collect();
    (bounds, err.iter().map(|e| e * (1.0 + 1e-9) + 1e-300).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::Dense;

    #[test]
    fn f32_error_bound_holds_on_sampled_points() {
        use rand::RngExt;
        let mut rng = crate::seeds::stream(3, 0);
        let mut next = || rng.random::<f64>();
        let layer = |i: usize, o: usize, relu: bool, next: &mut dyn FnMut() -> f64| {
            let w = (0..o).map(|_| (0..i).map(|_| (next() * 2.0 - 1.0) as f32 * 3.0).collect()).collect();
            Dense::new(w, (0..o).map(|_| (next() * 2.0 - 1.0) as f32).collect(), relu).unwrap()
        };
        let net = ReluNet::new(vec![
            layer(4, 32, true, &mut next),
            layer(32, 32, true, &mut next),
            layer(32, 3, false, &mut next),
        ])
        .unwrap();
        let f = NetF64::from_net(&net);
        let bx: InputBox = vec![(-1.0, 1.0), (-2.0, 0.5), (0.1, 0.2), (-5.0, 5.0)];
        let err = f32_error(&f, &bx);
        let mut worst = 0.0f64;
        for _ in 0..5000 {
            let x: Vec<f32> = bx.iter().map(|(a, b)| (a + (b - a) * next()) as f32).collect();
            let y32 = net.eval(&x);
            let y64 = f.eval_all(&x.iter().map(|v| *v as f64).collect::<Vec<_>>());
            for j in 0..3 {
                let d = (y32[j] as f64 - y64[j]).abs();
                assert!(d <= err[j], "output {j}: f32 error {d} above the bound {}", err[j]);
                worst = worst.max(d / err[j]);
            }
        }
        // not vacuous: the bound is within a few hundred times the errors seen
        assert!(worst > 1e-3, "bound far above every error seen (ratio {worst})");
    }
}
