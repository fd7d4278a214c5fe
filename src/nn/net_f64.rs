//! A network in f64: the exact values of a `ReluNet`'s f32 weights, or the layers the ONNX reader
//! folds in f64 (normalization and scaling folded without rounding to f32). What verification
//! bounds and what it evaluates witnesses on.

use super::ReluNet;

/// `Σ a_i b_i` over the shorter length, in four interleaved partial sums: the loop vectorizes and
/// its additions do not wait on each other (a plain `sum` adds one term at a time). The result
/// differs from the sequential sum by rounding only.
#[inline]
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let mut tail = 0.0;
    for (x, y) in ca.remainder().iter().zip(cb.remainder()) {
        tail += x * y;
    }
    let mut s = [0.0f64; 4];
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            s[k] += x[k] * y[k];
        }
    }
    (s[0] + s[2]) + (s[1] + s[3]) + tail
}

/// `(Σ w_i c_i, Σ |w_i| r_i)`: a row's value at a box's centre `c` and its spread over the box's
/// radii `r` (interval arithmetic without branches), in the partial sums of [`dot`].
#[inline]
pub fn dot_centre_radius(w: &[f64], c: &[f64], r: &[f64]) -> (f64, f64) {
    let n = w.len().min(c.len()).min(r.len());
    let (w, c, r) = (&w[..n], &c[..n], &r[..n]);
    let (cw, cc, cr) = (w.chunks_exact(4), c.chunks_exact(4), r.chunks_exact(4));
    let (mut tc, mut tr) = (0.0, 0.0);
    for ((x, y), z) in cw.remainder().iter().zip(cc.remainder()).zip(cr.remainder()) {
        tc += x * y;
        tr += x.abs() * z;
    }
    let (mut sc, mut sr) = ([0.0f64; 4], [0.0f64; 4]);
    for ((x, y), z) in cw.zip(cc).zip(cr) {
        for k in 0..4 {
            sc[k] += x[k] * y[k];
            sr[k] += x[k].abs() * z[k];
        }
    }
    ((sc[0] + sc[2]) + (sc[1] + sc[3]) + tc, (sr[0] + sr[2]) + (sr[1] + sr[3]) + tr)
}

/// A dense layer in f64, row-major `w[o * n_in + i]`.
#[derive(Clone, Debug)]
pub struct LayerF64 {
    pub n_in: usize,
    pub n_out: usize,
    pub w: Vec<f64>,
    pub b: Vec<f64>,
    pub relu: bool,
}

/// A network in f64 whose last layer is linear (a final ReLU is followed by an identity).
#[derive(Clone, Debug)]
pub struct NetF64 {
    pub layers: Vec<LayerF64>,
}

impl NetF64 {
    /// The network's layers in f64 (the exact values of its f32 weights).
    pub fn from_net(net: &ReluNet) -> Self {
        let layers = net
            .layers()
            .iter()
            .map(|d| LayerF64 {
                n_in: d.in_dim(),
                n_out: d.out_dim(),
                w: (0..d.out_dim())
                    .flat_map(|o| (0..d.in_dim()).map(move |i| (o, i)))
                    .map(|(o, i)| d.weight(o, i) as f64)
                    .collect(),
                b: d.biases().iter().map(|v| *v as f64).collect(),
                relu: d.relu,
            })
            .collect();
        NetF64 { layers }
    }

    /// The network followed by the linear objective `c · y` (one output), folded into the last
    /// layer when that layer is linear (one layer fewer to bound).
    pub fn with_objective(net: &ReluNet, c: &[f64]) -> Self {
        let mut f = NetF64::from_net(net);
        match f.layers.last_mut() {
            Some(l) if !l.relu => {
                let n = l.n_in;
                let w: Vec<f64> = (0..n).map(|i| (0..l.n_out).map(|o| c[o] * l.w[o * n + i]).sum()).collect();
                let b = (0..l.n_out).map(|o| c[o] * l.b[o]).sum();
                *l = LayerF64 { n_in: n, n_out: 1, w, b: vec![b], relu: false };
            }
            _ => f.layers.push(LayerF64 { n_in: net.out_dim(), n_out: 1, w: c.to_vec(), b: vec![0.0], relu: false }),
        }
        f
    }

    /// All outputs at `x`.
    pub fn eval_all(&self, x: &[f64]) -> Vec<f64> {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        self.eval_into(x, &mut a, &mut b);
        a
    }

    /// The value of a one-output network and its gradient at `x` (a subgradient at kinks).
    pub fn value_and_grad(&self, x: &[f64]) -> (f64, Vec<f64>) {
        let g = self;
        let mut acts: Vec<Vec<f64>> = vec![x.to_vec()];
        for l in &g.layers {
            let a = acts.last().expect("input");
            let z: Vec<f64> =
                l.w.chunks_exact(l.n_in)
                    .zip(&l.b)
                    .map(|(row, b)| {
                        let v = b + dot(row, a);
                        if l.relu {
                            v.max(0.0)
                        } else {
                            v
                        }
                    })
                    .collect();
            acts.push(z);
        }
        let value = acts.last().expect("output")[0];
        let mut delta = vec![1.0];
        for (k, l) in g.layers.iter().enumerate().rev() {
            let out = &acts[k + 1];
            let mut next = vec![0.0; l.n_in];
            for ((row, d), a) in l.w.chunks_exact(l.n_in).zip(&delta).zip(out) {
                // a ReLU passes the gradient where it is active (its output > 0)
                if *d == 0.0 || (l.relu && *a <= 0.0) {
                    continue;
                }
                next.iter_mut().zip(row).for_each(|(n, w)| *n += d * w);
            }
            delta = next;
        }
        (value, delta)
    }

    /// All outputs at `x`, left in `a` (`b` is scratch): no allocation once both are as wide
    /// as the widest layer.
    pub fn eval_into(&self, x: &[f64], a: &mut Vec<f64>, b: &mut Vec<f64>) {
        a.clear();
        a.extend_from_slice(x);
        for l in &self.layers {
            b.clear();
            b.extend(l.w.chunks_exact(l.n_in).zip(&l.b).map(|(row, bias)| {
                let v = bias + dot(row, a);
                if l.relu {
                    v.max(0.0)
                } else {
                    v
                }
            }));
            std::mem::swap(a, b);
        }
    }

    /// The first output at `x`, through the caller's scratch buffers (see `eval_into`).
    pub fn eval_first(&self, x: &[f64], a: &mut Vec<f64>, b: &mut Vec<f64>) -> f64 {
        self.eval_into(x, a, b);
        a[0]
    }

    /// The first output at `x` (the objective's value for `with_objective`).
    pub fn eval(&self, x: &[f64]) -> f64 {
        self.eval_all(x)[0]
    }
}
