//! Reading a feed-forward ReLU network from ONNX as real tools write it: PyTorch's
//! `torch.onnx.export`, Stable-Baselines3 policies, tf2onnx, and our own exporter.
//!
//! The graph is evaluated symbolically, node by node: every value is either a constant tensor
//! or an affine function `W a + b` of the current *base* (the graph input, then the output of
//! the last ReLU layer). Linear ops (`Gemm`, `MatMul`, `Add`/`Sub`/`Mul`/`Div`/`Neg` by
//! constants or between affine values of one base, `BatchNormalization` at inference,
//! `Dropout`, `Flatten`, `Reshape`, `Squeeze`, `Unsqueeze`, `Identity`, `Cast` to float)
//! compose into the pending affine map; `Relu` closes
//! it into a layer. Shape arithmetic on constants (`Constant`, `Shape`, `Gather`, `Concat`,
//! `Cast`, `Transpose`) is computed, so `x.view(x.size(0), -1)` reads too. Everything folds in
//! f64: input normalization (`(x - mean) / std`) lands in the first layer without a rounding to
//! f32 (`OnnxNet::exact`, what verification bounds); `OnnxNet::net` is the same network rounded
//! to f32 for inference and export.
//!
//! The batch dimension may be 1, 0, -1 or symbolic: it is read as 1, and a network whose
//! values mix batch rows (anything but one sample in, one out) is refused. Any other op is one
//! error naming the node and the op.
//!
//! The folder walks the graph here (`mod.rs`); the values it folds live in `values.rs`, the
//! linear ops and Relu in `linear_ops.rs`, the reshaping and shape ops in `shape_ops.rs`.

mod linear_ops;
mod shape_ops;
mod values;

use super::proto::*;
use crate::nn::{Dense, LayerF64, NetF64, NnError, ReluNet};
use prost::Message;
use std::collections::HashMap;
use values::*;

/// A network read from ONNX: folded exactly in f64, and rounded to the f32 IR.
#[derive(Clone, Debug)]
pub struct OnnxNet {
    pub exact: NetF64,
    pub net: ReluNet,
    pub input_name: String,
    pub output_name: String,
}

/// Read an ONNX model into the f32 IR (see `import`).
pub fn read(bytes: &[u8], path: &str) -> Result<ReluNet, NnError> {
    import(bytes, path).map(|n| n.net)
}

/// Read an ONNX model: its first graph output as a function of its one non-initializer input.
pub fn import(bytes: &[u8], path: &str) -> Result<OnnxNet, NnError> {
    let bad = |msg: String| NnError::Format { path: path.to_string(), msg };
    let m = ModelProto::decode(bytes).map_err(|e| bad(format!("not an ONNX model: {e}")))?;
    let g = m.graph.ok_or_else(|| bad("the model has no graph".into()))?;
    Folder::new(&g).and_then(|f| f.run(&g)).map_err(bad)
}

/// The graph's state while its nodes are folded.
struct Folder {
    values: HashMap<String, Value>,
    layers: Vec<LayerF64>,
    input_name: String,
}

impl Folder {
    fn new(g: &GraphProto) -> Result<Self, String> {
        let mut values = HashMap::new();
        for t in &g.initializer {
            values.insert(t.name.clone(), Value::Const(tensor(t)?));
        }
        let inputs: Vec<&ValueInfoProto> = g.input.iter().filter(|i| !values.contains_key(&i.name)).collect();
        let input = match inputs.as_slice() {
            [one] => *one,
            [] => return Err("the graph has no input".into()),
            many => {
                let names: Vec<&str> = many.iter().map(|i| i.name.as_str()).collect();
                return Err(format!(
                    "the graph has {} inputs ({}); a feed-forward network has one",
                    many.len(),
                    names.join(", ")
                ));
            }
        };
        let tt = input.r#type.as_ref().and_then(|t| t.tensor_type.as_ref());
        let tt = tt.ok_or_else(|| format!("input '{}' is not a tensor", input.name))?;
        if tt.elem_type != FLOAT {
            return Err(format!("input '{}' has element type {} (float32 is read)", input.name, tt.elem_type));
        }
        let dims = tt.shape.as_ref().map(|s| s.dim.as_slice()).unwrap_or(&[]);
        if dims.is_empty() {
            return Err(format!("input '{}' declares no shape", input.name));
        }
        let mut shape = Vec::new();
        for (k, d) in dims.iter().enumerate() {
            match &d.value {
                Some(DimValue::DimValue(v)) if *v > 0 => shape.push(*v as usize),
                // a batch dimension: 0, -1, symbolic or absent
                _ if k == 0 => shape.push(1),
                _ => {
                    return Err(format!(
                        "input '{}' has an unknown dimension {k} (only the batch dimension may be)",
                        input.name
                    ))
                }
            }
        }
        let d = checked_numel(&shape)?;
        if d > MAX_WIDTH {
            return Err(format!("input '{}' has {d} values; at most {MAX_WIDTH} are read", input.name));
        }
        values.insert(input.name.clone(), Value::Var(Affine::identity(d, shape, 0)));
        Ok(Folder { values, layers: Vec::new(), input_name: input.name.clone() })
    }

    fn run(mut self, g: &GraphProto) -> Result<OnnxNet, String> {
        for node in &g.node {
            let label =
                if node.name.is_empty() { node.output.first().cloned().unwrap_or_default() } else { node.name.clone() };
            let out = self.node(node).map_err(|e| format!("node '{label}' ({}): {e}", node.op_type))?;
            let name = node.output.first().ok_or_else(|| format!("node '{label}' ({}) has no output", node.op_type))?;
            self.values.insert(name.clone(), out);
        }
        let output = g.output.first().ok_or("the graph has no output")?;
        let v = match self.values.get(&output.name) {
            Some(Value::Var(v)) => v.clone(),
            Some(Value::Const(_)) => return Err(format!("output '{}' does not depend on the input", output.name)),
            None => return Err(format!("output '{}' is computed by no node", output.name)),
        };
        if v.base != self.layers.len() {
            return Err(format!("output '{}' skips a ReLU layer: the network is not a chain", output.name));
        }
        let ends_in_relu = self.layers.last().is_some_and(|l| l.relu) && v.is_identity();
        if !ends_in_relu {
            self.layers.push(LayerF64 { n_in: v.d, n_out: v.n(), w: v.w, b: v.b, relu: false });
        }
        let dense = self
            .layers
            .iter()
            .map(|l| {
                let rows = (0..l.n_out)
                    .map(|o| l.w[o * l.n_in..(o + 1) * l.n_in].iter().map(|v| *v as f32).collect())
                    .collect();
                Dense::new(rows, l.b.iter().map(|v| *v as f32).collect(), l.relu)
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| e.to_string())?;
        let net = ReluNet::new(dense).map_err(|e| e.to_string())?;
        Ok(OnnxNet {
            exact: NetF64 { layers: self.layers },
            net,
            input_name: self.input_name,
            output_name: output.name.clone(),
        })
    }

    fn get(&self, n: &NodeProto, k: usize) -> Result<&Value, String> {
        let name = n.input.get(k).filter(|s| !s.is_empty()).ok_or_else(|| format!("input {k} is missing"))?;
        self.values.get(name).ok_or_else(|| format!("input '{name}' is computed by no earlier node"))
    }
    fn opt_const(&self, n: &NodeProto, k: usize) -> Result<Option<&Tensor>, String> {
        if n.input.get(k).is_none_or(|s| s.is_empty()) {
            return Ok(None);
        }
        match self.get(n, k)? {
            Value::Const(t) => Ok(Some(t)),
            Value::Var(_) => Err(format!("input {k} must be a constant")),
        }
    }
    fn konst(&self, n: &NodeProto, k: usize) -> Result<&Tensor, String> {
        self.opt_const(n, k)?.ok_or_else(|| format!("input {k} is missing"))
    }

    fn node(&mut self, n: &NodeProto) -> Result<Value, String> {
        if !n.domain.is_empty() && n.domain != "ai.onnx" {
            return Err(format!("op domain '{}' is not read (only the default ONNX domain)", n.domain));
        }
        let op = n.op_type.as_str();
        match op {
            "Constant" => constant(n).map(Value::Const),
            "Identity" => self.get(n, 0).cloned(),
            "Relu" => match self.get(n, 0)?.clone() {
                Value::Const(mut t) => {
                    t.data.iter_mut().for_each(|v| *v = v.max(0.0));
                    Ok(Value::Const(t))
                }
                Value::Var(v) => self.relu(v).map(Value::Var),
            },
            "Gemm" => self.gemm(n),
            "BatchNormalization" => self.batch_norm(n),
            "Dropout" => self.dropout(n),
            "MatMul" => self.matmul(n),
            "Add" | "Sub" | "Mul" | "Div" => self.arith(n, op),
            "Neg" => match self.get(n, 0)?.clone() {
                Value::Const(mut t) => {
                    t.data.iter_mut().for_each(|v| *v = -*v);
                    Ok(Value::Const(t))
                }
                Value::Var(v) => Ok(Value::Var(v.rows_with(&vec![-1.0; v.n()], |w, c| w * c, |b, c| b * c))),
            },
            "Flatten" | "Reshape" | "Squeeze" | "Unsqueeze" | "Transpose" => self.reshape_op(n, op),
            "Shape" | "Gather" | "Concat" | "Cast" => self.shape_arith(n, op),
            other => Err(format!(
                "op {other} is not read (a feed-forward ReLU network is Gemm, MatMul, Add, Sub, Mul, Div, Relu, BatchNormalization, Dropout, Flatten, Reshape, Squeeze, Unsqueeze, Identity and Constant nodes)"
            )),
        }
    }
}
