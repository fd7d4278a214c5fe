//! ReLU branch and bound with linear programs: the maximum of a one-output network over one box.
//!
//! Each node fixes some unstable ReLUs active (`z ≥ 0, a = z`) or inactive (`z ≤ 0, a = 0`) and
//! relaxes the rest to their triangle (`a ≥ 0, a ≥ z, a ≤ u (z − l) / (u − l)`, with `[l, u]`
//! the box's pre-activation bounds). The node's LP over the input and every hidden activation
//! bounds the maximum where its phases hold; the LP's input point, run through the real
//! network, is a witness. Nodes are taken best bound first; a node whose bound is within
//! tolerance of the best witness is closed, and a node whose LP solution honours every ReLU
//! (`a = max(z, 0)`) is exact. Otherwise the ReLU whose relaxation the solution leans on most is
//! split. Unlike enumerating every activation region of the box, regions that cannot beat
//! the best witness are never visited, so boxes with many unstable ReLUs close too.
//!
//! Only the root's LP is solved from scratch: a child is its parent's solved LP with the split
//! ReLU's phase added as constraints (`a = z, z ≥ 0` or `a = 0, z ≤ 0`; the triangle then holds
//! with no effect), re-solved by microlp's dual simplex from the parent's basis in a few pivots.

use super::bounds::{NetF64, PreBounds};
use super::{Bounded, InputBox};
use microlp::{ComparisonOp, LinearExpr, OptimizationDirection, Problem, Variable};
use std::collections::BinaryHeap;

/// A ReLU's phase in a node.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Relaxed,
    Active,
    Inactive,
}

/// Outward margin for an LP optimum (the simplex works to ~1e-9).
fn lp_margin(v: f64) -> f64 {
    1e-8 * (1.0 + v.abs())
}

/// What the search found over the box.
#[derive(Clone, Debug)]
pub struct BabResult {
    /// A sound upper bound on the maximum over the box.
    pub upper: f64,
    /// The best value found and a point attaining it.
    pub best: f64,
    pub arg: Vec<f64>,
    /// Whether `upper` is within tolerance of the best value known (this search's or `floor`).
    pub closed: bool,
    /// Linear programs solved.
    pub lps: usize,
}

/// An LP solution: its optimum, the input point, and every layer's pre-activation and
/// activation values (for choosing the ReLU to split).
struct Solved {
    value: f64,
    x: Vec<f64>,
    z: Vec<Vec<f64>>,
    a: Vec<Vec<f64>>,
}

/// The LP's variables: the input's and every hidden layer's activations.
struct LpVars {
    inputs: Vec<Variable>,
    layers: Vec<Vec<Variable>>,
}

/// The root LP of the box (every unstable ReLU relaxed), solved. `Ok(None)`: infeasible.
fn solve_root(net: &NetF64, pre: &PreBounds, bx: &InputBox) -> Result<Option<(microlp::Solution, LpVars)>, ()> {
    let last = net.layers.len() - 1;
    let mut lp = Problem::new(OptimizationDirection::Maximize);
    // the objective W · a + b of the last layer sits on the variables of the layer before it
    let objective = |k_next: usize, o: usize| if k_next == last { net.layers[last].w[o] } else { 0.0 };
    let mut prev: Vec<Variable> =
        bx.iter().enumerate().map(|(i, (lo, hi))| lp.add_var(objective(0, i), (*lo, *hi))).collect();
    let inputs = prev.clone();
    let mut layers: Vec<Vec<Variable>> = Vec::new();
    for k in 0..last {
        let c: Vec<f64> = (0..net.layers[k].n_out).map(|o| objective(k + 1, o)).collect();
        let vars = add_layer(&mut lp, net, k, pre, &prev, &c);
        layers.push(vars.clone());
        prev = vars;
    }
    match lp.solve() {
        Ok(sol) => Ok(Some((sol, LpVars { inputs, layers }))),
        Err(microlp::Error::Infeasible) => Ok(None),
        Err(_) => Err(()),
    }
}

/// What a solved LP says: its optimum, its input point (run through the real network, a
/// witness), and every layer's pre-activation and activation values.
fn read_solution(net: &NetF64, bx: &InputBox, vars: &LpVars, sol: &microlp::Solution) -> Solved {
    let last = net.layers.len() - 1;
    let x: Vec<f64> = vars.inputs.iter().zip(bx).map(|(v, (lo, hi))| sol[*v].clamp(*lo, *hi)).collect();
    let a: Vec<Vec<f64>> = vars.layers.iter().map(|vs| vs.iter().map(|v| sol[*v]).collect()).collect();
    let z = pre_activations(net, &x, &a);
    Solved { value: sol.objective() + net.layers[last].b[0], x, z, a }
}

/// `scale · W_o · prev` of unit `o` of layer `k` (its pre-activation without the bias) over the
/// previous layer's variables, plus `extra`'s term.
fn row_expr(
    net: &NetF64,
    k: usize,
    o: usize,
    prev: &[Variable],
    scale: f64,
    extra: Option<(Variable, f64)>,
) -> LinearExpr {
    let l = &net.layers[k];
    let mut e = LinearExpr::empty();
    for (v, w) in prev.iter().zip(&l.w[o * l.n_in..(o + 1) * l.n_in]) {
        if *w != 0.0 {
            e.add(*v, scale * w);
        }
    }
    if let Some((v, c)) = extra {
        e.add(v, c);
    }
    e
}

/// The variables and constraints of hidden layer `k` over the previous layer's variables:
/// each unit's activation, exact where the box's bounds decide its phase, its triangle
/// relaxation where they do not (a split fixes it later); `c` is each activation's objective
/// coefficient.
fn add_layer(lp: &mut Problem, net: &NetF64, k: usize, pre: &PreBounds, prev: &[Variable], c: &[f64]) -> Vec<Variable> {
    let l = &net.layers[k];
    let expr = |o: usize, scale: f64, extra: Option<(Variable, f64)>| row_expr(net, k, o, prev, scale, extra);
    let mut vars = Vec::with_capacity(l.n_out);
    for o in 0..l.n_out {
        let (lo, hi) = (pre.lo[k][o], pre.hi[k][o]);
        let phase = if !l.relu || lo >= 0.0 {
            Phase::Active
        } else if hi <= 0.0 {
            Phase::Inactive
        } else {
            Phase::Relaxed
        };
        let v = match (l.relu, phase) {
            // a linear layer: a = z within the box's bounds
            (false, _) => lp.add_var(c[o], (lo, hi)),
            (true, Phase::Active) => lp.add_var(c[o], (0.0, hi.max(0.0))),
            (true, Phase::Inactive) => lp.add_var(c[o], (0.0, 0.0)),
            (true, Phase::Relaxed) => lp.add_var(c[o], (0.0, hi)),
        };
        let b = l.b[o];
        match phase {
            // a - W·prev = b (the bounds already give z >= 0 for a ReLU)
            Phase::Active => lp.add_constraint(expr(o, -1.0, Some((v, 1.0))), ComparisonOp::Eq, b),
            // a = 0 by its bounds, z <= 0 by the box's
            Phase::Inactive => {}
            Phase::Relaxed => {
                // a >= z, and a <= s (z - lo) with s = hi / (hi - lo)
                lp.add_constraint(expr(o, -1.0, Some((v, 1.0))), ComparisonOp::Ge, b);
                let s = hi / (hi - lo);
                lp.add_constraint(expr(o, -s, Some((v, 1.0))), ComparisonOp::Le, s * (b - lo));
            }
        }
        vars.push(v);
    }
    vars
}

/// Every hidden layer's pre-activation at the LP's own activation values (`z = W a_prev + b`).
fn pre_activations(net: &NetF64, x: &[f64], a: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let last = net.layers.len() - 1;
    (0..last)
        .map(|k| {
            let l = &net.layers[k];
            let input: &[f64] = if k == 0 { x } else { &a[k - 1] };
            (0..l.n_out).map(|o| l.b[o] + (0..l.n_in).map(|i| l.w[o * l.n_in + i] * input[i]).sum::<f64>()).collect()
        })
        .collect()
}

/// A node of the search: its solved LP, its phases, and the ReLU to split next.
struct Node {
    sol: microlp::Solution,
    phases: Vec<Vec<Phase>>,
    split: (usize, usize),
}

/// A ReLU branch and bound in progress over one box.
struct Bab<'a> {
    net: &'a NetF64,
    pre: &'a PreBounds,
    bx: &'a InputBox,
    vars: LpVars,
    floor: f64,
    tol: &'a dyn Fn(f64) -> f64,
    best: f64,
    arg: Vec<f64>,
    /// The largest bound of a node closed without being exact.
    closed_bound: f64,
    heap: BinaryHeap<Bounded<Node>>,
    lps: usize,
}

impl Bab<'_> {
    /// A solved node: keep its witness, close it, or queue it with the ReLU its LP solution
    /// leans on most as its split.
    fn consider(&mut self, sol: microlp::Solution, phases: Vec<Vec<Phase>>) {
        let s = read_solution(self.net, self.bx, &self.vars, &sol);
        let v = self.net.eval(&s.x);
        if v > self.best {
            self.best = v;
            self.arg = s.x.clone();
        }
        let bound = s.value + lp_margin(s.value);
        let known = self.best.max(self.floor);
        if bound - known <= (self.tol)(known) {
            self.closed_bound = self.closed_bound.max(bound);
            return;
        }
        match self.most_relaxed(&phases, &s) {
            // every ReLU honoured: the LP optimum is the network's value at its point
            None => self.closed_bound = self.closed_bound.max(bound),
            Some(split) => self.heap.push(Bounded { bound, node: Node { sol, phases, split } }),
        }
    }

    /// Split `node`'s ReLU both ways, each child its parent's LP with the phase's constraints
    /// added and re-solved. `Err` when an LP fails for a reason other than infeasibility.
    fn expand(&mut self, node: Node) -> Result<(), ()> {
        let Node { sol, phases, split: (k, o) } = node;
        for (phase, sol) in [(Phase::Active, sol.clone()), (Phase::Inactive, sol)] {
            self.lps += 1;
            match self.fix_phase(sol, k, o, phase == Phase::Active) {
                Ok(child) => {
                    let mut p = phases.clone();
                    p[k][o] = phase;
                    self.consider(child, p);
                }
                Err(microlp::Error::Infeasible) => {}
                Err(_) => return Err(()),
            }
        }
        Ok(())
    }

    /// `sol` with unit `o` of layer `k` fixed: active (`a = z`, `z ≥ 0`) or inactive (`a = 0`,
    /// `z ≤ 0`), where `z = W_o · prev + b_o`.
    fn fix_phase(
        &self,
        sol: microlp::Solution,
        k: usize,
        o: usize,
        active: bool,
    ) -> Result<microlp::Solution, microlp::Error> {
        let prev = if k == 0 { &self.vars.inputs } else { &self.vars.layers[k - 1] };
        let a = self.vars.layers[k][o];
        let b = self.net.layers[k].b[o];
        let z = |extra| row_expr(self.net, k, o, prev, 1.0, extra);
        if active {
            sol.add_constraint(z(Some((a, -1.0))), ComparisonOp::Eq, -b)?.add_constraint(z(None), ComparisonOp::Ge, -b)
        } else {
            sol.fix_var(a, 0.0)?.add_constraint(z(None), ComparisonOp::Le, -b)
        }
    }

    /// The relaxed unstable ReLU whose triangle the solution uses most (none above 1e-9).
    fn most_relaxed(&self, phases: &[Vec<Phase>], s: &Solved) -> Option<(usize, usize)> {
        let mut pick = None;
        let mut worst = 1e-9;
        for (k, row) in phases.iter().enumerate() {
            for (o, p) in row.iter().enumerate() {
                if *p == Phase::Relaxed && self.pre.lo[k][o] < 0.0 && self.pre.hi[k][o] > 0.0 {
                    let gap = s.a[k][o] - s.z[k][o].max(0.0);
                    if gap > worst {
                        worst = gap;
                        pick = Some((k, o));
                    }
                }
            }
        }
        pick
    }
}

/// The maximum of `net`'s single output over `bx`, by ReLU branch and bound, given `pre` (the
/// box's pre-activation bounds), the best value known so far (`floor`, with its point
/// elsewhere; nodes that cannot beat it by more than `tol` are closed) and a budget of LPs.
/// `None` when an LP fails for a reason other than infeasibility.
pub fn maximize_relu_bab(
    net: &NetF64,
    pre: &PreBounds,
    bx: &InputBox,
    floor: f64,
    tol: &dyn Fn(f64) -> f64,
    max_lps: usize,
    deadline: Option<std::time::Instant>,
) -> Option<BabResult> {
    let Some((root, vars)) = solve_root(net, pre, bx).ok()? else {
        // no point of the box satisfies the relaxation: nothing to maximize
        return Some(BabResult {
            upper: f64::NEG_INFINITY,
            best: f64::NEG_INFINITY,
            arg: Vec::new(),
            closed: true,
            lps: 1,
        });
    };
    let mut b = Bab {
        net,
        pre,
        bx,
        vars,
        floor,
        tol,
        best: f64::NEG_INFINITY,
        arg: Vec::new(),
        closed_bound: f64::NEG_INFINITY,
        heap: BinaryHeap::new(),
        lps: 1,
    };
    let phases = b.vars.layers.iter().map(|l| vec![Phase::Relaxed; l.len()]).collect();
    b.consider(root, phases);
    while let Some(node) = b.heap.pop() {
        let known = b.best.max(floor);
        if node.bound - known <= tol(known) {
            b.closed_bound = b.closed_bound.max(node.bound);
            // every other open node is below this one
            break;
        }
        if b.lps >= max_lps || deadline.is_some_and(|d| std::time::Instant::now() >= d) {
            b.heap.push(node);
            break;
        }
        b.expand(node.node).ok()?;
    }
    let open = b.heap.peek().map_or(f64::NEG_INFINITY, |n| n.bound);
    let known = b.best.max(floor);
    let upper = open.max(b.closed_bound).max(b.best);
    // nodes closed without being exact are within tolerance, exact leaves are witnesses
    let closed = upper - known <= tol(known);
    Some(BabResult { upper, best: b.best, arg: b.arg, closed, lps: b.lps })
}
