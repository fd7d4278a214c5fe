//! A small dense network trained without a framework: a forward pass over a batch that keeps
//! every layer's output, and the backward pass to the parameters' gradients. f32 throughout,
//! the matrix products by `matrixmultiply`'s sgemm (AVX2 / AVX-512 kernels chosen at run time;
//! sums in a fixed order, so results do not depend on the thread count).

use crate::nn::{Dense, ReluNet};

/// The activation after every layer but the last.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hidden {
    Relu,
    Tanh,
}

/// One layer `y = x · w + b` with weights input-major, `w[i * n_out + o]` (as burn and the IR
/// keep them).
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    pub n_in: usize,
    pub n_out: usize,
    pub w: Vec<f32>,
    pub b: Vec<f32>,
}

/// A multilayer perceptron: the hidden activation after every layer but the last.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    pub layers: Vec<Layer>,
    pub hidden: Hidden,
}

/// Gradients of an `Mlp`'s parameters, in the same shapes.
#[derive(Clone, Debug)]
pub struct Grads {
    pub w: Vec<Vec<f32>>,
    pub b: Vec<Vec<f32>>,
}

/// The buffers of a forward and a backward pass (grown to the largest batch seen, then reused).
#[derive(Clone, Debug, Default)]
pub struct Tape {
    rows: usize,
    /// Each layer's output, `[rows × n_out]`: after the activation, the last one linear.
    outs: Vec<Vec<f32>>,
    /// The gradient with respect to the current layer's output, and to its input.
    d_out: Vec<f32>,
    d_in: Vec<f32>,
}

/// `C = A · B` (or `C += A · B`) for row-major `C` `[m × n]`; `A` and `B` given by their strides.
#[allow(clippy::too_many_arguments)]
fn gemm(m: usize, k: usize, n: usize, a: (&[f32], isize, isize), b: (&[f32], isize, isize), c: &mut [f32], add: bool) {
    debug_assert!(c.len() >= m * n);
    // SAFETY: every index the strides reach lies inside the slices (the callers pass the shapes
    // of the buffers they own), and `c` does not alias `a` or `b`.
    unsafe {
        matrixmultiply::sgemm(
            m,
            k,
            n,
            1.0,
            a.0.as_ptr(),
            a.1,
            a.2,
            b.0.as_ptr(),
            b.1,
            b.2,
            if add { 1.0 } else { 0.0 },
            c.as_mut_ptr(),
            n as isize,
            1,
        );
    }
}

impl Mlp {
    /// The network of the IR `net` (its hidden layers' ReLU flags are replaced by `hidden`).
    pub fn from_ir(net: &ReluNet, hidden: Hidden) -> Self {
        let layers = net
            .layers()
            .iter()
            .map(|d| Layer {
                n_in: d.in_dim(),
                n_out: d.out_dim(),
                w: d.input_major().to_vec(),
                b: d.biases().to_vec(),
            })
            .collect();
        Mlp { layers, hidden }
    }

    /// The network in the IR: ReLU hidden layers as ReLU; tanh hidden layers are written linear
    /// (the IR has no tanh; `CriticNet` applies it), as burn's `Mlp::to_ir` does.
    pub fn to_ir(&self) -> ReluNet {
        let n = self.layers.len();
        let layers = self
            .layers
            .iter()
            .enumerate()
            .map(|(k, l)| {
                let relu = k + 1 < n && self.hidden == Hidden::Relu;
                Dense::from_input_major(l.n_in, l.n_out, l.w.clone(), l.b.clone(), relu).expect("finite layer")
            })
            .collect();
        ReluNet::new(layers).expect("consecutive layers fit")
    }

    /// Number of inputs and outputs.
    pub fn in_dim(&self) -> usize {
        self.layers[0].n_in
    }
    pub fn out_dim(&self) -> usize {
        self.layers.last().expect("layers").n_out
    }

    /// Zero gradients of this network's shape.
    pub fn zero_grads(&self) -> Grads {
        Grads {
            w: self.layers.iter().map(|l| vec![0.0; l.w.len()]).collect(),
            b: self.layers.iter().map(|l| vec![0.0; l.b.len()]).collect(),
        }
    }

    /// The outputs of `rows` inputs `x` (`[rows × n_in]`), every layer's output kept in `tape`.
    pub fn forward<'t>(&self, x: &[f32], rows: usize, tape: &'t mut Tape) -> &'t [f32] {
        tape.fit(self, rows);
        let n = self.layers.len();
        for (k, l) in self.layers.iter().enumerate() {
            let (before, after) = tape.outs.split_at_mut(k);
            let input: &[f32] = if k == 0 { x } else { &before[k - 1][..rows * l.n_in] };
            let out = &mut after[0][..rows * l.n_out];
            for row in out.chunks_exact_mut(l.n_out) {
                row.copy_from_slice(&l.b);
            }
            gemm(rows, l.n_in, l.n_out, (input, l.n_in as isize, 1), (&l.w, l.n_out as isize, 1), out, true);
            if k + 1 < n {
                match self.hidden {
                    Hidden::Relu => out.iter_mut().for_each(|v| *v = v.max(0.0)),
                    Hidden::Tanh => out.iter_mut().for_each(|v| *v = v.tanh()),
                }
            }
        }
        &tape.outs[n - 1][..rows * self.out_dim()]
    }

    /// Backpropagate `tape.d_out_mut()` (the loss's gradient with respect to the outputs of the
    /// last forward pass over `x`) into `grads`, which are overwritten.
    pub fn backward(&self, x: &[f32], tape: &mut Tape, grads: &mut Grads) {
        let rows = tape.rows;
        for k in (0..self.layers.len()).rev() {
            let l = &self.layers[k];
            let input: &[f32] = if k == 0 { x } else { &tape.outs[k - 1][..rows * l.n_in] };
            let d_out = &tape.d_out[..rows * l.n_out];
            // dW = xᵀ · dZ, db = Σ_rows dZ
            gemm(
                l.n_in,
                rows,
                l.n_out,
                (input, 1, l.n_in as isize),
                (d_out, l.n_out as isize, 1),
                &mut grads.w[k],
                false,
            );
            let db = &mut grads.b[k];
            db.fill(0.0);
            for row in d_out.chunks_exact(l.n_out) {
                db.iter_mut().zip(row).for_each(|(g, d)| *g += d);
            }
            if k == 0 {
                break;
            }
            // dX = dZ · Wᵀ, then through the previous layer's activation
            let d_in = &mut tape.d_in[..rows * l.n_in];
            gemm(rows, l.n_out, l.n_in, (d_out, l.n_out as isize, 1), (&l.w, 1, l.n_out as isize), d_in, false);
            let a = &tape.outs[k - 1][..rows * l.n_in];
            match self.hidden {
                Hidden::Relu => d_in.iter_mut().zip(a).for_each(|(d, a)| *d = if *a > 0.0 { *d } else { 0.0 }),
                Hidden::Tanh => d_in.iter_mut().zip(a).for_each(|(d, a)| *d *= 1.0 - a * a),
            }
            std::mem::swap(&mut tape.d_out, &mut tape.d_in);
        }
    }

    /// Every parameter as a mutable slice, in a fixed order (layer by layer, weights then bias).
    pub fn params_mut(&mut self) -> impl Iterator<Item = &mut [f32]> {
        self.layers.iter_mut().flat_map(|l| [l.w.as_mut_slice(), l.b.as_mut_slice()])
    }
}

impl Grads {
    /// Every gradient, in the order of `Mlp::params_mut`.
    pub fn slices(&self) -> impl Iterator<Item = &[f32]> {
        self.w.iter().zip(&self.b).flat_map(|(w, b)| [w.as_slice(), b.as_slice()])
    }
    /// The sum of squares of every gradient.
    pub fn norm_sq(&self) -> f64 {
        self.slices().flat_map(|s| s.iter()).map(|g| (*g as f64) * (*g as f64)).sum()
    }
}

impl Tape {
    /// Room for `rows` rows of every layer of `net`.
    fn fit(&mut self, net: &Mlp, rows: usize) {
        self.rows = rows;
        let widest = net.layers.iter().map(|l| l.n_in.max(l.n_out)).max().unwrap_or(0);
        if self.outs.len() != net.layers.len() {
            self.outs = vec![Vec::new(); net.layers.len()];
        }
        for (o, l) in self.outs.iter_mut().zip(&net.layers) {
            if o.len() < rows * l.n_out {
                o.resize(rows * l.n_out, 0.0);
            }
        }
        for d in [&mut self.d_out, &mut self.d_in] {
            if d.len() < rows * widest {
                d.resize(rows * widest, 0.0);
            }
        }
    }

    /// Rows of the last forward pass.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// What a loss reads and writes after a forward pass of `net`: the outputs, the output of
    /// the layer before them (gSDE's latent; empty for a one-layer network), and where the
    /// loss's gradient with respect to the outputs goes before `Mlp::backward`.
    pub fn for_loss(&mut self, net: &Mlp) -> (&[f32], &[f32], &mut [f32]) {
        let (n, rows, n_out) = (net.layers.len(), self.rows, net.out_dim());
        let out = &self.outs[n - 1][..rows * n_out];
        let latent: &[f32] = if n >= 2 { &self.outs[n - 2][..rows * net.layers[n - 2].n_out] } else { &[] };
        (out, latent, &mut self.d_out[..rows * n_out])
    }
}
