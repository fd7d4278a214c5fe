//! ReLU splitting, to the end: the exact maximum of a one-output network over a box where only
//! a few ReLUs are unstable. Every assignment of active/inactive to the unstable ReLUs makes the
//! network affine on the polytope where that assignment holds (each unstable pre-activation's
//! sign, itself affine in the input once the earlier layers are fixed); a linear program per
//! assignment gives the maximum there, and the largest over all assignments is the maximum over
//! the box. Input splitting alone cannot close a maximum that sits on a ReLU kink (the relaxation
//! of the kink's neuron keeps a gap proportional to the box's width along the whole ridge);
//! this does, once input splitting has brought the unstable count down.

use super::bounds::{NetF64, PreBounds};
use super::InputBox;
use microlp::{ComparisonOp, LinearExpr, OptimizationDirection, Problem};

/// The largest number of unstable ReLUs enumerated (2^n linear programs).
pub const MAX_UNSTABLE: usize = 10;

/// Unstable ReLUs of `pre` (layer, unit), in layer order.
pub fn unstable(net: &NetF64, pre: &PreBounds) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for (k, l) in net.layers.iter().enumerate() {
        if l.relu {
            for i in 0..l.n_out {
                if pre.lo[k][i] < 0.0 && pre.hi[k][i] > 0.0 {
                    out.push((k, i));
                }
            }
        }
    }
    out
}

/// The maximum of `net`'s single output over `bx` and a point attaining it, by one LP per
/// activation pattern of the ReLUs `pre` leaves unstable over `bx`. Patterns are
/// enumerated layer by layer, each layer's partial pattern checked for feasibility by an LP
/// before the next layer's ReLUs are split, so only the activation regions that exist in the box
/// are visited (polynomially many in the input dimension, not 2^n). `None` when an LP fails
/// for a reason other than infeasibility.
pub fn max_by_patterns(net: &NetF64, pre: &PreBounds, bx: &InputBox) -> Option<(f64, Vec<f64>)> {
    let d = bx.len();
    let identity: Vec<f64> = (0..d * d).map(|i| if i / d == i % d { 1.0 } else { 0.0 }).collect();
    let mut best = None;
    let mut constraints = Vec::new();
    descend(net, pre, bx, 0, &identity, &vec![0.0; d], d, &mut constraints, &mut best).ok()?;
    best
}

/// A constraint `coef · x >= rhs` (`ge`) or `coef · x <= rhs`.
type Constraint = (Vec<f64>, bool, f64);

/// Maximize `obj · x` over the box and `constraints`: `Ok(None)` when infeasible.
fn solve(bx: &InputBox, obj: &[f64], constraints: &[Constraint]) -> Result<Option<(f64, Vec<f64>)>, ()> {
    let mut lp = Problem::new(OptimizationDirection::Maximize);
    let vars: Vec<_> = bx.iter().zip(obj).map(|((lo, hi), o)| lp.add_var(*o, (*lo, *hi))).collect();
    for (coef, ge, rhs) in constraints {
        let mut e = LinearExpr::empty();
        for (j, v) in coef.iter().enumerate() {
            if *v != 0.0 {
                e.add(vars[j], *v);
            }
        }
        lp.add_constraint(e, if *ge { ComparisonOp::Ge } else { ComparisonOp::Le }, *rhs);
    }
    match lp.solve() {
        // the solver may step past the box by its tolerance
        Ok(sol) => {
            Ok(Some((sol.objective(), vars.iter().zip(bx).map(|(var, (lo, hi))| sol[*var].clamp(*lo, *hi)).collect())))
        }
        Err(microlp::Error::Infeasible) => Ok(None),
        Err(_) => Err(()),
    }
}

/// Layer `k` onwards, given its input as the affine map `m x + c` (`rows × d`) and the
/// constraints of the patterns chosen so far.
#[allow(clippy::too_many_arguments)]
fn descend(
    net: &NetF64,
    pre: &PreBounds,
    bx: &InputBox,
    k: usize,
    m: &[f64],
    c: &[f64],
    rows: usize,
    constraints: &mut Vec<Constraint>,
    best: &mut Option<(f64, Vec<f64>)>,
) -> Result<(), ()> {
    let d = bx.len();
    let l = &net.layers[k];
    // z = W a + b = (W m) x + (W c + b)
    let mut zm = vec![0.0; l.n_out * d];
    let mut zc = l.b.clone();
    for o in 0..l.n_out {
        for i in 0..rows {
            let w = l.w[o * l.n_in + i];
            if w == 0.0 {
                continue;
            }
            zc[o] += w * c[i];
            for j in 0..d {
                zm[o * d + j] += w * m[i * d + j];
            }
        }
    }
    if k + 1 == net.layers.len() {
        if let Some((v, x)) = solve(bx, &zm[..d], constraints)? {
            let v = v + zc[0];
            if best.as_ref().is_none_or(|b| v > b.0) {
                *best = Some((v, x));
            }
        }
        return Ok(());
    }
    if !l.relu {
        return descend(net, pre, bx, k + 1, &zm, &zc, l.n_out, constraints, best);
    }
    let unit_unstable: Vec<usize> = (0..l.n_out).filter(|&o| pre.lo[k][o] < 0.0 && pre.hi[k][o] > 0.0).collect();
    for o in 0..l.n_out {
        if pre.hi[k][o] <= 0.0 {
            zm[o * d..(o + 1) * d].iter_mut().for_each(|v| *v = 0.0);
            zc[o] = 0.0;
        }
    }
    let next = |am: &[f64], ac: &[f64], cons: &mut Vec<Constraint>, best: &mut Option<(f64, Vec<f64>)>| {
        descend(net, pre, bx, k + 1, am, ac, l.n_out, cons, best)
    };
    split_units(bx, &unit_unstable, &mut zm, &mut zc, constraints, best, &next)
}

/// Split the unstable units `units` of one layer one at a time (active, then inactive), each
/// branch checked for feasibility by an LP, and hand every feasible full pattern to `next`.
fn split_units(
    bx: &InputBox,
    units: &[usize],
    zm: &mut Vec<f64>,
    zc: &mut Vec<f64>,
    constraints: &mut Vec<Constraint>,
    best: &mut Option<(f64, Vec<f64>)>,
    next: &dyn Fn(&[f64], &[f64], &mut Vec<Constraint>, &mut Option<(f64, Vec<f64>)>) -> Result<(), ()>,
) -> Result<(), ()> {
    let d = bx.len();
    let Some((&o, rest)) = units.split_first() else {
        return next(zm, zc, constraints, best);
    };
    let row = zm[o * d..(o + 1) * d].to_vec();
    let cst = zc[o];
    for active in [true, false] {
        // this branch's side of the pre-activation: z >= 0 or z <= 0
        constraints.push((row.clone(), active, -cst));
        if solve(bx, &vec![0.0; d], constraints)?.is_some() {
            if !active {
                zm[o * d..(o + 1) * d].iter_mut().for_each(|v| *v = 0.0);
                zc[o] = 0.0;
            }
            let r = split_units(bx, rest, zm, zc, constraints, best, next);
            zm[o * d..(o + 1) * d].copy_from_slice(&row);
            zc[o] = cst;
            r?;
        }
        constraints.pop();
    }
    Ok(())
}
