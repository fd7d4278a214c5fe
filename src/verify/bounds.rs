//! Sound bounds on a ReLU network over a box: interval arithmetic, then linear relaxation
//! propagated backwards to the input (CROWN / DeepPoly style), all in f64 on the network's
//! f32 weights.

use super::InputBox;
use crate::nn::{dot, dot_centre_radius};
pub use crate::nn::{LayerF64, NetF64};

/// Pre-activation bounds `[lo, hi]` of every layer.
#[derive(Clone, Debug)]
pub struct PreBounds {
    pub lo: Vec<Vec<f64>>,
    pub hi: Vec<Vec<f64>>,
}

/// Slope and intercept of the linear bound of `relu(z)` for `z` in `[l, u]`:
/// `upper` = the chord (above), otherwise the CROWN lower line (below).
#[inline]
fn relax(l: f64, u: f64, upper: bool) -> (f64, f64) {
    if u <= 0.0 {
        (0.0, 0.0)
    } else if l >= 0.0 {
        (1.0, 0.0)
    } else if upper {
        let s = u / (u - l);
        (s, -s * l)
    } else if u >= -l {
        (1.0, 0.0)
    } else {
        (0.0, 0.0)
    }
}

/// Upper bounds of the rows of `lam` (`m × n_out` of layer `k`) applied to layer `k`'s
/// pre-activations, over `bx`, using the bounds of layers `< k`. Returns the bounds, the
/// input coefficients of each row (`m × n_in`) for split heuristics and maximizing corners.
pub fn backward_upper(
    net: &NetF64,
    k: usize,
    lam: &[f64],
    m: usize,
    pre: &PreBounds,
    bx: &InputBox,
) -> (Vec<f64>, Vec<f64>) {
    let lk = &net.layers[k];
    let cst: Vec<f64> = (0..m).map(|r| (0..lk.n_out).map(|o| lam[r * lk.n_out + o] * lk.b[o]).sum()).collect();
    // coefficients over the input of layer k (= output a_{k-1})
    let coef = matmul(lam, m, lk.n_out, &lk.w, lk.n_in);
    backward_from(net, k, coef, cst, m, pre, bx)
}

/// Upper and lower bounds of the units `units` of layer `k` by one backward pass over the
/// rows `e_o` and `-e_o` (no identity product formed).
fn backward_unit_bounds(
    net: &NetF64,
    k: usize,
    units: &[usize],
    pre: &PreBounds,
    bx: &InputBox,
) -> (Vec<f64>, Vec<f64>) {
    let lk = &net.layers[k];
    let n = lk.n_in;
    let u = units.len();
    let mut coef = Vec::with_capacity(2 * u * n);
    let mut cst = Vec::with_capacity(2 * u);
    for sign in [1.0, -1.0] {
        for o in units {
            coef.extend(lk.w[o * n..(o + 1) * n].iter().map(|w| sign * w));
            cst.push(sign * lk.b[*o]);
        }
    }
    let (b, _) = backward_from(net, k, coef, cst, 2 * u, pre, bx);
    (b[..u].to_vec(), b[u..].iter().map(|v| -v).collect())
}

/// Carry `m` rows with coefficients `coef` over layer `k`'s input and constants `cst` back
/// through the layers below `k` to the input box.
fn backward_from(
    net: &NetF64,
    k: usize,
    mut coef: Vec<f64>,
    mut cst: Vec<f64>,
    m: usize,
    pre: &PreBounds,
    bx: &InputBox,
) -> (Vec<f64>, Vec<f64>) {
    for j in (0..k).rev() {
        let lj = &net.layers[j];
        let n = lj.n_out;
        if lj.relu && m > 8 {
            // many rows share the layer: each unit's two lines (upper: the chord; lower:
            // CROWN's) once, chosen per row by the sign of the row's coefficient
            let lines: Vec<[f64; 4]> = (0..n)
                .map(|i| {
                    let (su, tu) = relax(pre.lo[j][i], pre.hi[j][i], true);
                    let (sl, tl) = relax(pre.lo[j][i], pre.hi[j][i], false);
                    [su, tu, sl, tl]
                })
                .collect();
            for (row, c_r) in coef.chunks_exact_mut(n).zip(cst.iter_mut()) {
                let mut add = 0.0;
                for (c, l) in row.iter_mut().zip(&lines) {
                    let (s, t) = if *c >= 0.0 { (l[0], l[1]) } else { (l[2], l[3]) };
                    add += *c * t;
                    *c *= s;
                }
                *c_r += add;
            }
        } else if lj.relu {
            for r in 0..m {
                for i in 0..n {
                    let c = coef[r * n + i];
                    if c == 0.0 {
                        continue;
                    }
                    let (s, t) = relax(pre.lo[j][i], pre.hi[j][i], c >= 0.0);
                    coef[r * n + i] = c * s;
                    cst[r] += c * t;
                }
            }
        }
        for (row, c_r) in coef.chunks_exact(n).zip(cst.iter_mut()) {
            *c_r += dot(row, &lj.b);
        }
        coef = matmul(&coef, m, n, &lj.w, lj.n_in);
    }
    let n_in = bx.len();
    let ub = (0..m)
        .map(|r| {
            cst[r]
                + (0..n_in)
                    .map(|i| {
                        let c = coef[r * n_in + i];
                        if c >= 0.0 {
                            c * bx[i].1
                        } else {
                            c * bx[i].0
                        }
                    })
                    .sum::<f64>()
        })
        .collect();
    (ub, coef)
}

/// `a (m × p) · b (p × q)`, row-major.
fn matmul(a: &[f64], m: usize, p: usize, b: &[f64], q: usize) -> Vec<f64> {
    let mut out = vec![0.0; m * q];
    if m == 0 || p == 0 || q == 0 {
        return out;
    }
    if m <= 4 || q <= 8 {
        // too small for dgemm's packing to pay: rows of `b` added into rows of `out`
        for (r, row) in out.chunks_exact_mut(q).enumerate() {
            for (x, brow) in a[r * p..(r + 1) * p].iter().zip(b.chunks_exact(q)) {
                if *x != 0.0 {
                    row.iter_mut().zip(brow).for_each(|(o, v)| *o += x * v);
                }
            }
        }
        return out;
    }
    // SAFETY: the slices hold m·p, p·q and m·q values in row-major order, as the strides say
    unsafe {
        matrixmultiply::dgemm(
            m,
            p,
            q,
            1.0,
            a.as_ptr(),
            p as isize,
            1,
            b.as_ptr(),
            q as isize,
            1,
            0.0,
            out.as_mut_ptr(),
            q as isize,
            1,
        );
    }
    out
}

/// A sound upper bound of a one-output network over a box.
pub struct ObjectiveBound {
    /// The bound: the smaller of the linear bound's maximum over the box and interval arithmetic's.
    pub upper: f64,
    /// The input coefficients of the linear bound `coef · x + c >= f(x)`, which holds over the
    /// box and so over every box inside it.
    pub coef: Vec<f64>,
    /// The linear bound's maximum over the box (`>= upper`).
    pub linear_max: f64,
    /// Every layer's pre-activation bounds (the last layer's lower bound by interval arithmetic).
    pub pre: PreBounds,
}

impl ObjectiveBound {
    /// The linear bound's maximum over the box with dimension `d` narrowed to `(lo, hi)`, in
    /// O(1): a sound bound there without bounding the narrower box.
    pub fn linear_max_narrowed(&self, bx: &InputBox, d: usize, (lo, hi): (f64, f64)) -> f64 {
        let c = self.coef[d];
        let corner = |(l, h): (f64, f64)| if c >= 0.0 { c * h } else { c * l };
        self.linear_max - corner(bx[d]) + corner((lo, hi))
    }
}

/// The upper bound of a one-output network over `bx`, the bound's input coefficients, and the
/// pre-activation bounds (the last layer's lower bound by interval arithmetic only).
pub fn objective_upper(net: &NetF64, bx: &InputBox) -> (f64, Vec<f64>, PreBounds) {
    let b = objective_upper_within(net, bx, None);
    (b.upper, b.coef, b.pre)
}

/// [`objective_upper`] on a box inside one whose bounds `outer` are known (a split box's
/// parent): its bounds hold here too, so each layer's are intersected with them, and a unit
/// they already fix needs no backward pass.
pub fn objective_upper_within(net: &NetF64, bx: &InputBox, outer: Option<&PreBounds>) -> ObjectiveBound {
    let last = net.layers.len() - 1;
    let mut pre = pre_bounds_within(net, bx, outer);
    let (ub, coef) = backward_upper(net, last, &[1.0], 1, &pre, bx);
    let upper = pre.hi[last][0].min(ub[0]);
    pre.hi[last][0] = upper;
    ObjectiveBound { upper, coef, linear_max: ub[0], pre }
}

/// The pre-activation bounds of every layer over `bx`: interval arithmetic, with the unstable
/// units of ReLU layers tightened by backward passes (their relaxations use them; a linear
/// layer's interval bounds stay sound for the linear programs, and the objective is bounded by
/// `objective_upper`); `outer`: bounds known over a box that contains `bx`.
pub(crate) fn pre_bounds_within(net: &NetF64, bx: &InputBox, outer: Option<&PreBounds>) -> PreBounds {
    let mut pre = PreBounds { lo: Vec::new(), hi: Vec::new() };
    // interval arithmetic, layer by layer
    let (mut alo, mut ahi): (Vec<f64>, Vec<f64>) = (bx.iter().map(|b| b.0).collect(), bx.iter().map(|b| b.1).collect());
    for (k, l) in net.layers.iter().enumerate() {
        let mut lo = vec![0.0; l.n_out];
        let mut hi = vec![0.0; l.n_out];
        // centre and radius: branch-free, so the loop vectorizes
        let mid: Vec<f64> = alo.iter().zip(&ahi).map(|(a, b)| 0.5 * (a + b)).collect();
        let rad: Vec<f64> = alo.iter().zip(&ahi).map(|(a, b)| 0.5 * (b - a)).collect();
        for (o, row) in l.w.chunks_exact(l.n_in).enumerate() {
            let (c, r) = dot_centre_radius(row, &mid, &rad);
            lo[o] = l.b[o] + c - r;
            hi[o] = l.b[o] + c + r;
        }
        if let Some(outer) = outer.filter(|p| p.lo.len() > k) {
            for o in 0..l.n_out {
                lo[o] = lo[o].max(outer.lo[k][o]);
                hi[o] = hi[o].min(outer.hi[k][o]);
            }
        }
        if k > 0 && l.relu {
            // a ReLU whose interval bounds already fix its phase is relaxed exactly whatever
            // its bounds: only the unstable ones are tightened by the backward pass
            let units: Vec<usize> = (0..l.n_out).filter(|&o| lo[o] < 0.0 && hi[o] > 0.0).collect();
            if !units.is_empty() {
                let (u, l) = backward_unit_bounds(net, k, &units, &pre, bx);
                for (r, o) in units.iter().enumerate() {
                    hi[*o] = hi[*o].min(u[r]);
                    lo[*o] = lo[*o].max(l[r]);
                }
            }
        }
        if l.relu {
            alo = lo.iter().map(|v| v.max(0.0)).collect();
            ahi = hi.iter().map(|v| v.max(0.0)).collect();
        } else {
            alo = lo.clone();
            ahi = hi.clone();
        }
        pre.lo.push(lo);
        pre.hi.push(hi);
    }
    pre
}
