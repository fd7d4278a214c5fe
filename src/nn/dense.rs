//! One fully connected layer `y = W x + b`, optionally followed by ReLU.

use super::NnError;
use serde::{Deserialize, Serialize};

/// A dense layer. Weights are kept input-major (`wt[i * out + o]`) so inference runs as
/// axpy over outputs, which vectorizes; the JSON form is row-per-output, as PyTorch's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "DenseJson", into = "DenseJson")]
pub struct Dense {
    in_dim: usize,
    out_dim: usize,
    wt: Vec<f32>,
    b: Vec<f32>,
    /// Whether ReLU follows the affine map.
    pub relu: bool,
}

/// The serialized form: `w[o][i]`, `b[o]`, `relu`.
#[derive(Serialize, Deserialize)]
struct DenseJson {
    w: Vec<Vec<f32>>,
    b: Vec<f32>,
    relu: bool,
}

impl Dense {
    /// A layer from row-per-output weights `w[o][i]` and biases `b[o]`.
    pub fn new(w: Vec<Vec<f32>>, b: Vec<f32>, relu: bool) -> Result<Self, NnError> {
        let out_dim = w.len();
        if out_dim == 0 {
            return Err(NnError::Shape("a layer needs at least one output".into()));
        }
        let in_dim = w[0].len();
        if in_dim == 0 {
            return Err(NnError::Shape("a layer needs at least one input".into()));
        }
        if let Some((o, row)) = w.iter().enumerate().find(|(_, r)| r.len() != in_dim) {
            return Err(NnError::Shape(format!("weight row {o} has {} values, row 0 has {in_dim}", row.len())));
        }
        if b.len() != out_dim {
            return Err(NnError::Shape(format!("{} biases for {out_dim} outputs", b.len())));
        }
        if w.iter().flatten().chain(&b).any(|v| !v.is_finite()) {
            return Err(NnError::Shape("weights and biases must be finite".into()));
        }
        let mut wt = vec![0.0; in_dim * out_dim];
        for (o, row) in w.iter().enumerate() {
            for (i, v) in row.iter().enumerate() {
                wt[i * out_dim + o] = *v;
            }
        }
        Ok(Dense { in_dim, out_dim, wt, b, relu })
    }

    /// A layer from input-major weights `wt[i * out_dim + o]` (as `input_major` gives them).
    pub fn from_input_major(
        in_dim: usize,
        out_dim: usize,
        wt: Vec<f32>,
        b: Vec<f32>,
        relu: bool,
    ) -> Result<Self, NnError> {
        if in_dim == 0 || out_dim == 0 || wt.len() != in_dim * out_dim || b.len() != out_dim {
            return Err(NnError::Shape(format!(
                "{} weights and {} biases for a {in_dim} -> {out_dim} layer",
                wt.len(),
                b.len()
            )));
        }
        if wt.iter().chain(&b).any(|v| !v.is_finite()) {
            return Err(NnError::Shape("weights and biases must be finite".into()));
        }
        Ok(Dense { in_dim, out_dim, wt, b, relu })
    }

    /// The weights input-major: `[i * out_dim + o]` is the weight from input `i` to output `o`.
    pub fn input_major(&self) -> &[f32] {
        &self.wt
    }

    /// Number of inputs.
    pub fn in_dim(&self) -> usize {
        self.in_dim
    }
    /// Number of outputs.
    pub fn out_dim(&self) -> usize {
        self.out_dim
    }
    /// Weight from input `i` to output `o`.
    pub fn weight(&self, o: usize, i: usize) -> f32 {
        self.wt[i * self.out_dim + o]
    }
    /// Bias of output `o`.
    pub fn bias(&self, o: usize) -> f32 {
        self.b[o]
    }
    /// Biases.
    pub fn biases(&self) -> &[f32] {
        &self.b
    }
    /// Weights as rows per output, `w[o][i]`.
    pub fn rows(&self) -> Vec<Vec<f32>> {
        (0..self.out_dim).map(|o| (0..self.in_dim).map(|i| self.weight(o, i)).collect()).collect()
    }
    /// Number of parameters (weights and biases).
    pub fn num_params(&self) -> usize {
        self.wt.len() + self.b.len()
    }

    /// `y = relu?(W x + b)` into `y`; no allocation. Each output sums `b[o] + w[o][0] x[0] + …`
    /// in input order, so results match a plain per-output dot product bit for bit.
    #[inline]
    pub fn forward(&self, x: &[f32], y: &mut [f32]) {
        debug_assert_eq!(x.len(), self.in_dim);
        let y = &mut y[..self.out_dim];
        y.copy_from_slice(&self.b);
        for (xi, col) in x.iter().zip(self.wt.chunks_exact(self.out_dim)) {
            for (yo, w) in y.iter_mut().zip(col) {
                *yo += w * xi;
            }
        }
        if self.relu {
            for v in y.iter_mut() {
                *v = v.max(0.0);
            }
        }
    }
}

impl TryFrom<DenseJson> for Dense {
    type Error = NnError;
    fn try_from(j: DenseJson) -> Result<Self, NnError> {
        Dense::new(j.w, j.b, j.relu)
    }
}

impl From<Dense> for DenseJson {
    fn from(d: Dense) -> Self {
        DenseJson { w: d.rows(), b: d.b, relu: d.relu }
    }
}
