//! `ReluNet`: a feed-forward stack of dense layers, with allocation-free inference.

use super::{Dense, NnError};
use crate::atomic_file::write_atomic;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A feed-forward network: `layers[0]` reads the input, the last layer writes the output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ReluNetJson", into = "ReluNetJson")]
pub struct ReluNet {
    layers: Vec<Dense>,
    /// Widest layer output (cached: inference checks the workspace against it every call).
    width: usize,
}

#[derive(Serialize, Deserialize)]
struct ReluNetJson {
    layers: Vec<Dense>,
}

/// Scratch buffers for inference, sized for one network (or any no wider).
#[derive(Clone, Debug, Default)]
pub struct Workspace {
    a: Vec<f32>,
    b: Vec<f32>,
    /// Extra buffer for composite networks (the Layer-M activations of `Magnets`).
    pub(crate) h: Vec<f32>,
}

impl Workspace {
    /// Buffers for layers of up to `width` units.
    pub fn with_width(width: usize) -> Self {
        Workspace { a: vec![0.0; width], b: vec![0.0; width], h: Vec::new() }
    }
    pub(crate) fn ensure(&mut self, width: usize) {
        if self.a.len() < width {
            self.a.resize(width, 0.0);
            self.b.resize(width, 0.0);
        }
    }
}

impl ReluNet {
    /// A network from layers whose sizes chain (`out_dim` of one = `in_dim` of the next).
    pub fn new(layers: Vec<Dense>) -> Result<Self, NnError> {
        if layers.is_empty() {
            return Err(NnError::Shape("a network needs at least one layer".into()));
        }
        for (k, pair) in layers.windows(2).enumerate() {
            if pair[0].out_dim() != pair[1].in_dim() {
                return Err(NnError::Shape(format!(
                    "layer {k} has {} outputs but layer {} has {} inputs",
                    pair[0].out_dim(),
                    k + 1,
                    pair[1].in_dim()
                )));
            }
        }
        let width = layers.iter().map(Dense::out_dim).max().expect("non-empty");
        Ok(ReluNet { layers, width })
    }

    /// The layers, input first.
    pub fn layers(&self) -> &[Dense] {
        &self.layers
    }
    /// Input dimension.
    pub fn in_dim(&self) -> usize {
        self.layers[0].in_dim()
    }
    /// Output dimension.
    pub fn out_dim(&self) -> usize {
        self.layers.last().expect("non-empty").out_dim()
    }
    /// Widest layer output.
    pub fn max_width(&self) -> usize {
        self.width
    }
    /// Number of parameters.
    pub fn num_params(&self) -> usize {
        self.layers.iter().map(Dense::num_params).sum()
    }
    /// A workspace big enough for this network.
    pub fn workspace(&self) -> Workspace {
        Workspace::with_width(self.max_width())
    }

    /// Evaluate on `x` into `out`; allocation-free once `ws` is big enough
    /// (`self.workspace()` is). Panics if `x` or `out` have the wrong length.
    #[inline]
    pub fn forward(&self, x: &[f32], ws: &mut Workspace, out: &mut [f32]) {
        assert_eq!(x.len(), self.in_dim(), "input length");
        assert_eq!(out.len(), self.out_dim(), "output length");
        ws.ensure(self.width);
        let n = self.layers.len();
        if n == 1 {
            self.layers[0].forward(x, out);
            return;
        }
        let (mut cur, mut next) = (&mut ws.a, &mut ws.b);
        self.layers[0].forward(x, cur);
        for layer in &self.layers[1..n - 1] {
            layer.forward(&cur[..layer.in_dim()], next);
            std::mem::swap(&mut cur, &mut next);
        }
        let last = &self.layers[n - 1];
        last.forward(&cur[..last.in_dim()], out);
    }

    /// The network without its last layer, and that layer: for a modified policy, the body
    /// ending in Layer-M and the action head. `None` for a one-layer network.
    pub fn split_last(&self) -> Option<(ReluNet, Dense)> {
        let (head, body) = self.layers.split_last()?;
        if body.is_empty() {
            return None;
        }
        Some((ReluNet::new(body.to_vec()).expect("a prefix of a valid network"), head.clone()))
    }

    /// Evaluate on `x`, allocating (for tests and one-off use).
    pub fn eval(&self, x: &[f32]) -> Vec<f32> {
        let mut out = vec![0.0; self.out_dim()];
        self.forward(x, &mut self.workspace(), &mut out);
        out
    }

    /// Read a network from its JSON file.
    pub fn load_json(path: &Path) -> Result<Self, NnError> {
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|cause| NnError::Io { path: p.clone(), cause })?;
        serde_json::from_str(&text).map_err(|cause| NnError::Json { path: p, cause })
    }

    /// Write the network as JSON, atomically (temp file, then rename).
    pub fn save_json(&self, path: &Path) -> Result<(), NnError> {
        let text = serde_json::to_string(self).expect("network serializes");
        write_atomic(path, text.as_bytes()).map_err(|cause| NnError::Io { path: path.display().to_string(), cause })
    }
}

impl TryFrom<ReluNetJson> for ReluNet {
    type Error = NnError;
    fn try_from(j: ReluNetJson) -> Result<Self, NnError> {
        ReluNet::new(j.layers)
    }
}

impl From<ReluNet> for ReluNetJson {
    fn from(n: ReluNet) -> Self {
        ReluNetJson { layers: n.layers }
    }
}
