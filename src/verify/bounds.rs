//! Sound bounds on a ReLU network over a box: interval arithmetic, then linear relaxation
//! propagated backwards to the input (CROWN / DeepPoly style), all in f64 on the network's
//! f32 weights.

use super::InputBox;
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
    let mut cst: Vec<f64> = (0..m).map(|r| (0..lk.n_out).map(|o| lam[r * lk.n_out + o] * lk.b[o]).sum()).collect();
    // coefficients over the input of layer k (= output a_{k-1})
    let mut coef = matmul(lam, m, lk.n_out, &lk.w, lk.n_in);
    for j in (0..k).rev() {
        let lj = &net.layers[j];
        if lj.relu {
            for r in 0..m {
                for i in 0..lj.n_out {
                    let c = coef[r * lj.n_out + i];
                    if c == 0.0 {
                        continue;
                    }
                    let (s, t) = relax(pre.lo[j][i], pre.hi[j][i], c >= 0.0);
                    coef[r * lj.n_out + i] = c * s;
                    cst[r] += c * t;
                }
            }
        }
        for r in 0..m {
            cst[r] += (0..lj.n_out).map(|o| coef[r * lj.n_out + o] * lj.b[o]).sum::<f64>();
        }
        coef = matmul(&coef, m, lj.n_out, &lj.w, lj.n_in);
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
    for r in 0..m {
        for k in 0..p {
            let x = a[r * p + k];
            if x == 0.0 {
                continue;
            }
            for c in 0..q {
                out[r * q + c] += x * b[k * q + c];
            }
        }
    }
    out
}

/// Pre-activation bounds of every layer over `bx`: interval arithmetic intersected with
/// backward linear bounds (each layer's bounds use the relaxations of the layers before it).
pub fn pre_bounds(net: &NetF64, bx: &InputBox) -> PreBounds {
    let mut pre = PreBounds { lo: Vec::new(), hi: Vec::new() };
    // interval arithmetic, layer by layer
    let (mut alo, mut ahi): (Vec<f64>, Vec<f64>) = (bx.iter().map(|b| b.0).collect(), bx.iter().map(|b| b.1).collect());
    for (k, l) in net.layers.iter().enumerate() {
        let mut lo = vec![0.0; l.n_out];
        let mut hi = vec![0.0; l.n_out];
        for o in 0..l.n_out {
            let (mut a, mut b) = (l.b[o], l.b[o]);
            for i in 0..l.n_in {
                let w = l.w[o * l.n_in + i];
                if w >= 0.0 {
                    a += w * alo[i];
                    b += w * ahi[i];
                } else {
                    a += w * ahi[i];
                    b += w * alo[i];
                }
            }
            lo[o] = a;
            hi[o] = b;
        }
        if k > 0 {
            let n = l.n_out;
            let eye: Vec<f64> = (0..n * n).map(|x| if x / n == x % n { 1.0 } else { 0.0 }).collect();
            let neg: Vec<f64> = eye.iter().map(|v| -v).collect();
            let (u, _) = backward_upper(net, k, &eye, n, &pre, bx);
            let (nl, _) = backward_upper(net, k, &neg, n, &pre, bx);
            for o in 0..n {
                hi[o] = hi[o].min(u[o]);
                lo[o] = lo[o].max(-nl[o]);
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
