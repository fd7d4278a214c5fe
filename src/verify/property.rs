//! Deciding a VNN-LIB property on a network: is there an input in some disjunct's box whose
//! outputs satisfy all of that disjunct's constraints?
//!
//! Each disjunct becomes one objective, `g(x) = min_k -(a_k · y(x) + c_k)`, which is >= 0
//! exactly where every constraint holds. The minimum is written as ReLU layers appended to the
//! network (`min(p, q) = ½(relu(p+q) − relu(−p−q)) − ½(relu(p−q) + relu(q−p))`), so the exact
//! engine's bounds and branch and bound decide `max g >= 0` unchanged. In order:
//! 1. falsification: uniform samples and projected gradient ascent on `g` (cheap; `sat`
//!    instances end here);
//! 2. per-constraint proofs: a disjunct with one constraint that no input satisfies is out
//!    (single-output problems, tighter than the joint one);
//! 3. the joint decision by branch and bound, disjuncts in parallel.
//!
//! A witness counts only once it holds in float32: the input rounded to f32 inside the box,
//! the network evaluated in f32 (as onnxruntime does), every constraint checked on those
//! outputs — and in f64 on the network's exact weights too.

use super::exact::{decide_nonnegative, Decision, ExactOptions};
use super::input_split::{decide_conjunction, Search};
use super::vnnlib::{Constraint, Disjunct, Property};
use super::InputBox;
use crate::nn::{LayerF64, NetF64, ReluNet};
use crate::seeds;
use rand::RngExt;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// The answer, as VNN-COMP writes it.
#[derive(Clone, Debug, PartialEq)]
pub enum Answer {
    /// A counterexample: the input (f32 values) and the network's f32 outputs there.
    Sat {
        x: Vec<f32>,
        y: Vec<f32>,
    },
    /// Proved: no input of any disjunct satisfies its constraints.
    Unsat,
    Timeout,
    /// The budget ran out before the deadline, or a witness could not be confirmed in f32.
    Unknown,
}

impl Answer {
    /// The first line of a VNN-COMP result file.
    pub fn word(&self) -> &'static str {
        match self {
            Answer::Sat { .. } => "sat",
            Answer::Unsat => "unsat",
            Answer::Timeout => "timeout",
            Answer::Unknown => "unknown",
        }
    }

    /// The result file: the answer, and after `sat` the counterexample `((X_0 v) ... (Y_m w))`.
    pub fn result_text(&self) -> String {
        let mut s = format!("{}\n", self.word());
        if let Answer::Sat { x, y } = self {
            let items: Vec<String> = x
                .iter()
                .enumerate()
                .map(|(i, v)| format!("(X_{i} {})", *v as f64))
                .chain(y.iter().enumerate().map(|(j, v)| format!("(Y_{j} {})", *v as f64)))
                .collect();
            s.push('(');
            s.push_str(&items.join("\n "));
            s.push_str(")\n");
        }
        s
    }
}

/// How the decision went.
#[derive(Clone, Debug)]
pub struct Decided {
    pub answer: Answer,
    /// Which step answered: `falsification`, `constraint bounds`, `branch and bound`, or why not.
    pub how: &'static str,
    /// Boxes the input splitting bounded, over the disjuncts it decided.
    pub boxes: usize,
}

/// The network to decide on: its exact f64 layers (bounds) and its f32 IR (witness checks).
pub struct Network<'a> {
    pub exact: &'a NetF64,
    pub f32: &'a ReluNet,
}

/// Disjuncts of at most this many inputs are decided by input splitting (`input_split.rs`)
/// first, for at most `INPUT_SPLIT_MAX_BOXES` boxes: ACAS Xu's hardest instance needs 413,375
/// (`benches/results/split_rules.md`); a small network whose threshold sits just below its
/// minimum can need millions (case 210 of `tests/fixtures/verify_milp.json`: 17,682,418), where
/// the exact engine (ReLU branch and bound on linear programs) closes it.
const INPUT_SPLIT_MAX_DIMS: usize = 8;
const INPUT_SPLIT_MAX_BOXES: usize = 2_000_000;

/// Samples, gradient restarts and their steps of the falsification step, per disjunct, on a
/// network of at most `FALSIFY_WEIGHTS` weights (ACAS Xu's 13,000 get all of them); a larger
/// network gets proportionally fewer, down to the `MIN_` values (the 256x256 networks of the
/// generated set spent most of their time here otherwise).
const SAMPLES: usize = 4096;
const RESTARTS: usize = 64;
const FALSIFY_WEIGHTS: usize = 15_000;
const MIN_SAMPLES: usize = 256;
const MIN_RESTARTS: usize = 8;
const ASCENT_STEPS: usize = 100;
const MIN_ASCENT_STEPS: usize = 40;

/// Decide `prop` on `net` by `deadline`.
pub fn decide(net: &Network, prop: &Property, opts: &ExactOptions, deadline: Option<Instant>, seed: u64) -> Decided {
    let boxes = 0;
    if prop.disjuncts.is_empty() {
        return Decided { answer: Answer::Unsat, how: "no disjunct can hold", boxes };
    }
    // each disjunct's objective is built where it is used (a property may have thousands of
    // disjuncts, and each objective holds a copy of the network)
    // 1. falsification
    for (k, d) in prop.disjuncts.iter().enumerate() {
        let g = objective(net.exact, &d.constraints);
        if let Some(w) = falsify(net, d, &g, seed.wrapping_add(k as u64)) {
            return Decided { answer: w, how: "falsification", boxes };
        }
        if deadline.is_some_and(|t| Instant::now() >= t) {
            return Decided { answer: Answer::Timeout, how: "deadline during falsification", boxes };
        }
    }
    // 2. and 3., disjuncts in parallel; the first confirmed witness stops the others
    let found = AtomicBool::new(false);
    let stop = || found.load(Ordering::Relaxed);
    let decided: Vec<(Outcome, usize)> = prop
        .disjuncts
        .par_iter()
        .map(|d| if stop() { (Outcome::Cancelled, 0) } else { decide_disjunct(net, d, opts, deadline, &found) })
        .collect();
    let boxes = decided.iter().map(|d| d.1).sum();
    let outcomes: Vec<Outcome> = decided.into_iter().map(|d| d.0).collect();
    if let Some(Outcome::Witness(a)) = outcomes.iter().find(|o| matches!(o, Outcome::Witness(_))) {
        return Decided { answer: a.clone(), how: "branch and bound", boxes };
    }
    if outcomes.iter().all(|o| matches!(o, Outcome::Proved(_))) {
        let how = if outcomes.iter().all(|o| matches!(o, Outcome::Proved(true))) {
            "constraint bounds"
        } else {
            "branch and bound"
        };
        return Decided { answer: Answer::Unsat, how, boxes };
    }
    if outcomes.iter().any(|o| matches!(o, Outcome::TimedOut)) {
        return Decided { answer: Answer::Timeout, how: "deadline during branch and bound", boxes };
    }
    Decided { answer: Answer::Unknown, how: "box budget spent, or a witness not confirmed in float32", boxes }
}

enum Outcome {
    Witness(Answer),
    /// Proved unsatisfiable (`true`: by one constraint alone).
    Proved(bool),
    TimedOut,
    Open,
    Cancelled,
}

fn decide_disjunct(
    net: &Network,
    d: &Disjunct,
    opts: &ExactOptions,
    deadline: Option<Instant>,
    found: &AtomicBool,
) -> (Outcome, usize) {
    // the objective: the witnesses' check (both engines) and the exact engine's search
    let g = objective(net.exact, &d.constraints);
    let mut split_boxes = 0;
    if d.bx.len() <= INPUT_SPLIT_MAX_DIMS {
        let budget = opts.max_boxes.min(INPUT_SPLIT_MAX_BOXES);
        let (search, effort) =
            decide_conjunction(net.exact, &d.constraints, &d.bx, opts.split_rule, budget, deadline, found, |x| {
                confirm(net, d, &g, x)
            });
        split_boxes = effort.bounded;
        let outcome = match search {
            Search::Witness(a) => {
                found.store(true, Ordering::Relaxed);
                Some(Outcome::Witness(a))
            }
            Search::Proved => Some(Outcome::Proved(false)),
            Search::Open { timed_out: true } => Some(Outcome::TimedOut),
            // input splitting alone stalls near a tight threshold: the engine with ReLU branch
            // and bound on linear programs takes over
            Search::Open { timed_out: false } if opts.max_boxes > budget => None,
            Search::Open { timed_out: false } => Some(Outcome::Open),
            Search::Cancelled => Some(Outcome::Cancelled),
        };
        if let Some(outcome) = outcome {
            return (outcome, split_boxes);
        }
    }
    if d.constraints.len() > 1 {
        for c in &d.constraints {
            let single = objective(net.exact, std::slice::from_ref(c));
            if let Decision::Below { .. } = decide_nonnegative(single, &d.bx, opts, deadline) {
                return (Outcome::Proved(true), split_boxes);
            }
            if found.load(Ordering::Relaxed) {
                return (Outcome::Cancelled, split_boxes);
            }
        }
    }
    let outcome = match decide_nonnegative(g.clone(), &d.bx, opts, deadline) {
        Decision::Below { .. } => Outcome::Proved(d.constraints.len() <= 1),
        Decision::Reached { x, .. } => match confirm(net, d, &g, &x) {
            Some(a) => {
                found.store(true, Ordering::Relaxed);
                Outcome::Witness(a)
            }
            None => Outcome::Open,
        },
        Decision::Open { timed_out: true, .. } => Outcome::TimedOut,
        Decision::Open { .. } => Outcome::Open,
    };
    (outcome, split_boxes)
}

/// `g(x) = min_k -(a_k · y + c_k)` as a network: the constraints folded into the last layer,
/// then a tree of ReLU layers taking pairwise minima.
pub fn objective(net: &NetF64, cons: &[Constraint]) -> NetF64 {
    let mut layers = net.layers.clone();
    let last = layers.last().expect("a layer");
    // v_k = -(a_k · y + c_k) as a linear layer over the last layer's input (or appended after
    // a final ReLU)
    let (n_in, w, b) = if last.relu {
        let n = last.n_out;
        let w: Vec<f64> = cons.iter().flat_map(|c| c.coef.iter().map(|v| -v)).collect();
        let b: Vec<f64> = cons.iter().map(|c| -c.constant).collect();
        (n, w, b)
    } else {
        let last = layers.pop().expect("a layer");
        let (n, m) = (last.n_in, last.n_out);
        let mut w = vec![0.0; cons.len() * n];
        let mut b = vec![0.0; cons.len()];
        for (k, c) in cons.iter().enumerate() {
            b[k] = -c.constant;
            for j in 0..m {
                let a = -c.coef[j];
                if a == 0.0 {
                    continue;
                }
                b[k] += a * last.b[j];
                for i in 0..n {
                    w[k * n + i] += a * last.w[j * n + i];
                }
            }
        }
        (n, w, b)
    };
    let mut cur = LayerF64 { n_in, n_out: cons.len(), w, b, relu: false };
    if cons.is_empty() {
        // no output constraint: g = 1 everywhere (any input of the box satisfies the disjunct)
        cur = LayerF64 { n_in, n_out: 1, w: vec![0.0; n_in], b: vec![1.0], relu: false };
    }
    while cur.n_out > 1 {
        let (relu, next) = min_pairs(&cur);
        layers.push(relu);
        cur = next;
    }
    layers.push(cur);
    NetF64 { layers }
}

/// One level of the minimum tree: the ReLU layer of pair sums and differences of `cur`'s rows,
/// and the linear layer that forms each pair's minimum (an odd last row passes through).
fn min_pairs(cur: &LayerF64) -> (LayerF64, LayerF64) {
    let (n, m) = (cur.n_in, cur.n_out);
    let row = |k: usize| (&cur.w[k * n..(k + 1) * n], cur.b[k]);
    let (mut w, mut b) = (Vec::new(), Vec::new());
    let mut push = |terms: &[(usize, f64)]| {
        let mut r = vec![0.0; n];
        let mut c = 0.0;
        for (k, s) in terms {
            let (rw, rb) = row(*k);
            r.iter_mut().zip(rw).for_each(|(o, v)| *o += s * v);
            c += s * rb;
        }
        w.extend(r);
        b.push(c);
    };
    let pairs = m / 2;
    let out_n = pairs + m % 2;
    let mut units = 0;
    let mut next_w: Vec<Vec<(usize, f64)>> = Vec::new();
    for p in 0..pairs {
        let (a, c) = (2 * p, 2 * p + 1);
        for t in [[(a, 1.0), (c, 1.0)], [(a, -1.0), (c, -1.0)], [(a, 1.0), (c, -1.0)], [(a, -1.0), (c, 1.0)]] {
            push(&t);
        }
        next_w.push(vec![(units, 0.5), (units + 1, -0.5), (units + 2, -0.5), (units + 3, -0.5)]);
        units += 4;
    }
    if m % 2 == 1 {
        push(&[(m - 1, 1.0)]);
        push(&[(m - 1, -1.0)]);
        next_w.push(vec![(units, 1.0), (units + 1, -1.0)]);
        units += 2;
    }
    let relu = LayerF64 { n_in: n, n_out: units, w, b, relu: true };
    let mut nw = vec![0.0; out_n * units];
    for (o, terms) in next_w.iter().enumerate() {
        for (u, s) in terms {
            nw[o * units + u] = *s;
        }
    }
    (relu, LayerF64 { n_in: units, n_out: out_n, w: nw, b: vec![0.0; out_n], relu: false })
}

/// The value of a one-output network at `x`.
fn value(g: &NetF64, x: &[f64]) -> f64 {
    g.eval_all(x)[0]
}

/// Look for a witness of disjunct `d` by sampling and projected gradient ascent on `g`.
fn falsify(net: &Network, d: &Disjunct, g: &NetF64, seed: u64) -> Option<Answer> {
    let mut rng = seeds::stream(seed, seeds::FALSIFY);
    let bx = &d.bx;
    let sample =
        |rng: &mut seeds::Rng| -> Vec<f64> { bx.iter().map(|(l, h)| l + (h - l) * rng.random::<f64>()).collect() };
    let weights: usize = net.exact.layers.iter().map(|l| l.n_in * l.n_out).sum::<usize>().max(1);
    let samples = (SAMPLES * FALSIFY_WEIGHTS / weights).clamp(MIN_SAMPLES, SAMPLES);
    let restarts = (RESTARTS * FALSIFY_WEIGHTS / weights).clamp(MIN_RESTARTS, RESTARTS);
    let ascent_steps = (ASCENT_STEPS * FALSIFY_WEIGHTS / weights).clamp(MIN_ASCENT_STEPS, ASCENT_STEPS);
    let mut pool: Vec<(f64, Vec<f64>)> = Vec::with_capacity(samples + 1);
    pool.push((0.0, bx.iter().map(|(l, h)| 0.5 * (l + h)).collect()));
    for _ in 0..samples {
        pool.push((0.0, sample(&mut rng)));
    }
    for p in pool.iter_mut() {
        p.0 = value(g, &p.1);
        if p.0 >= 0.0 {
            if let Some(a) = confirm(net, d, g, &p.1) {
                return Some(a);
            }
        }
    }
    pool.sort_by(|a, b| b.0.total_cmp(&a.0));
    for (_, start) in pool.into_iter().take(restarts) {
        let mut x = start;
        let mut step = 0.25;
        for _ in 0..ascent_steps {
            let (v, grad) = g.value_and_grad(&x);
            if v >= 0.0 {
                if let Some(a) = confirm(net, d, g, &x) {
                    return Some(a);
                }
            }
            for (i, (l, h)) in bx.iter().enumerate() {
                x[i] = (x[i] + step * (h - l) * grad[i].signum()).clamp(*l, *h);
            }
            step *= 0.85;
        }
    }
    None
}

/// `v` rounded to the f32 nearest it that lies in `[lo, hi]` (`None` if none does).
fn f32_inside(v: f64, lo: f64, hi: f64) -> Option<f32> {
    let mut r = v.clamp(lo, hi) as f32;
    if (r as f64) < lo {
        r = r.next_up();
    }
    if (r as f64) > hi {
        r = r.next_down();
    }
    ((r as f64) >= lo && (r as f64) <= hi).then_some(r)
}

/// The witness at `x` if it holds in float32 and in f64; else a few steps of gradient ascent
/// from it for one that does.
fn confirm(net: &Network, d: &Disjunct, g: &NetF64, x: &[f64]) -> Option<Answer> {
    let check = |x: &[f64]| -> Option<Answer> {
        let xf: Vec<f32> = x.iter().zip(&d.bx).map(|(v, (l, h))| f32_inside(*v, *l, *h)).collect::<Option<_>>()?;
        let y = net.f32.eval(&xf);
        let y64: Vec<f64> = y.iter().map(|v| *v as f64).collect();
        let exact = net.exact.eval_all(&xf.iter().map(|v| *v as f64).collect::<Vec<_>>());
        let holds = |y: &[f64]| d.constraints.iter().all(|c| c.value(y) <= 0.0);
        (y.iter().all(|v| v.is_finite()) && holds(&y64) && holds(&exact)).then(|| Answer::Sat { x: xf, y })
    };
    if let Some(a) = check(x) {
        return Some(a);
    }
    // a witness on the boundary: push it inwards along the gradient
    let mut x = x.to_vec();
    let mut step = 1e-6;
    for _ in 0..20 {
        let (_, grad) = g.value_and_grad(&x);
        for (i, (l, h)) in d.bx.iter().enumerate() {
            x[i] = (x[i] + step * (h - l).max(1e-30) * grad[i].signum()).clamp(*l, *h);
        }
        if let Some(a) = check(&x) {
            return Some(a);
        }
        step *= 2.0;
    }
    None
}

/// Whether every input of `x` lies in `bx` (for tests of counterexamples).
pub fn inside(x: &[f32], bx: &InputBox) -> bool {
    x.len() == bx.len() && x.iter().zip(bx).all(|(v, (l, h))| (*v as f64) >= *l && (*v as f64) <= *h)
}
