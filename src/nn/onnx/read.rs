//! Reading a feed-forward ReLU network from ONNX as real tools write it: PyTorch's
//! `torch.onnx.export`, Stable-Baselines3 policies, tf2onnx, and our own exporter.
//!
//! The graph is evaluated symbolically, node by node: every value is either a constant tensor
//! or an affine function `W a + b` of the current *base* (the graph input, then the output of
//! the last ReLU layer). Linear ops (`Gemm`, `MatMul`, `Add`/`Sub`/`Mul`/`Div`/`Neg` by
//! constants or between affine values of one base, `Flatten`, `Reshape`, `Squeeze`,
//! `Unsqueeze`, `Identity`, `Cast` to float) compose into the pending affine map; `Relu` closes
//! it into a layer. Shape arithmetic on constants (`Constant`, `Shape`, `Gather`, `Concat`,
//! `Cast`, `Transpose`) is computed, so `x.view(x.size(0), -1)` reads too. Everything folds in
//! f64: input normalization (`(x - mean) / std`) lands in the first layer without a rounding to
//! f32 (`OnnxNet::exact`, what verification bounds); `OnnxNet::net` is the same network rounded
//! to f32 for inference and export.
//!
//! The batch dimension may be 1, 0, -1 or symbolic: it is read as 1, and a network whose
//! values mix batch rows (anything but one sample in, one out) is refused. Any other op is one
//! error naming the node and the op.

use super::proto::*;
use crate::nn::{Dense, LayerF64, NetF64, NnError, ReluNet};
use prost::Message;
use std::collections::HashMap;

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

#[derive(Clone, Debug)]
struct Tensor {
    shape: Vec<usize>,
    data: Vec<f64>,
}

/// `w a + b` over the base of layer count `base` (`w` is `n × d`, row-major).
#[derive(Clone, Debug)]
struct Affine {
    shape: Vec<usize>,
    w: Vec<f64>,
    b: Vec<f64>,
    d: usize,
    base: usize,
}

#[derive(Clone, Debug)]
enum Value {
    Const(Tensor),
    Var(Affine),
}

/// Most values a tensor (or a pending affine map) may hold, and most values a network's input
/// or a layer may have: bounds that keep a malformed file from asking for absurd allocations.
pub const MAX_VALUES: usize = 1 << 24;
pub const MAX_WIDTH: usize = 4096;

fn numel(shape: &[usize]) -> usize {
    shape.iter().product()
}

/// The element count of `shape`, refused beyond `MAX_VALUES`.
fn checked_numel(shape: &[usize]) -> Result<usize, String> {
    shape
        .iter()
        .try_fold(1usize, |a, d| a.checked_mul(*d))
        .filter(|n| *n <= MAX_VALUES)
        .ok_or_else(|| format!("shape {shape:?} holds more than {MAX_VALUES} values"))
}

impl Affine {
    fn identity(d: usize, shape: Vec<usize>, base: usize) -> Self {
        let mut w = vec![0.0; d * d];
        (0..d).for_each(|i| w[i * d + i] = 1.0);
        Affine { shape, w, b: vec![0.0; d], d, base }
    }
    fn n(&self) -> usize {
        self.b.len()
    }
    fn is_identity(&self) -> bool {
        let (n, d) = (self.n(), self.d);
        n == d
            && self.b.iter().all(|v| *v == 0.0)
            && (0..n * d).all(|k| self.w[k] == if k / d == k % d { 1.0 } else { 0.0 })
    }
    /// `m (rows × n) · self + c`, with the new shape.
    fn map(&self, m: &[f64], rows: usize, c: &[f64], shape: Vec<usize>) -> Affine {
        let (n, d) = (self.n(), self.d);
        let mut w = vec![0.0; rows * d];
        let mut b = c.to_vec();
        for r in 0..rows {
            for k in 0..n {
                let x = m[r * n + k];
                if x == 0.0 {
                    continue;
                }
                b[r] += x * self.b[k];
                let (dst, src) = (&mut w[r * d..(r + 1) * d], &self.w[k * d..(k + 1) * d]);
                dst.iter_mut().zip(src).for_each(|(o, s)| *o += x * s);
            }
        }
        Affine { shape, w, b, d, base: self.base }
    }
    /// Row `i` becomes `f(row_i, c_i)` (an elementwise op with a per-element constant).
    fn rows_with(&self, c: &[f64], f: impl Fn(f64, f64) -> f64, fb: impl Fn(f64, f64) -> f64) -> Affine {
        let d = self.d;
        let mut out = self.clone();
        for (i, ci) in c.iter().enumerate() {
            out.w[i * d..(i + 1) * d].iter_mut().for_each(|v| *v = f(*v, *ci));
            out.b[i] = fb(out.b[i], *ci);
        }
        out
    }
}

/// The numpy broadcast of two shapes.
fn broadcast(a: &[usize], b: &[usize]) -> Result<Vec<usize>, String> {
    let r = a.len().max(b.len());
    let dim = |s: &[usize], k: usize| if k + s.len() >= r { s[k + s.len() - r] } else { 1 };
    (0..r)
        .map(|k| match (dim(a, k), dim(b, k)) {
            (x, y) if x == y => Ok(x),
            (1, y) => Ok(y),
            (x, 1) => Ok(x),
            (x, y) => Err(format!("shapes {a:?} and {b:?} do not broadcast ({x} against {y})")),
        })
        .collect()
}

/// `t`'s values broadcast to `shape` (flat, row-major).
fn broadcast_to(t: &Tensor, shape: &[usize]) -> Vec<f64> {
    let r = shape.len();
    let off = r - t.shape.len();
    let n = numel(shape);
    let mut out = Vec::with_capacity(n);
    let mut idx = vec![0usize; r];
    for _ in 0..n {
        let mut flat = 0;
        for (k, s) in t.shape.iter().enumerate() {
            flat = flat * s + if *s == 1 { 0 } else { idx[k + off] };
        }
        out.push(t.data[flat]);
        for k in (0..r).rev() {
            idx[k] += 1;
            if idx[k] < shape[k] {
                break;
            }
            idx[k] = 0;
        }
    }
    out
}

fn tensor(t: &TensorProto) -> Result<Tensor, String> {
    let name = &t.name;
    if t.data_location == 1 {
        return Err(format!(
            "tensor '{name}' keeps its data in an external file (not read; save the model with its data inside)"
        ));
    }
    let shape: Vec<usize> = t
        .dims
        .iter()
        .map(|d| usize::try_from(*d).map_err(|_| format!("tensor '{name}' has a negative dimension {d}")))
        .collect::<Result<_, _>>()?;
    let n = checked_numel(&shape)?;
    let raw = |size: usize| -> Result<Vec<&[u8]>, String> {
        if t.raw_data.len() != n * size {
            return Err(format!("tensor '{name}' has {} bytes of data for {n} values", t.raw_data.len()));
        }
        Ok(t.raw_data.chunks_exact(size).collect())
    };
    let data: Vec<f64> = match t.data_type {
        FLOAT if !t.raw_data.is_empty() => {
            raw(4)?.iter().map(|c| f32::from_le_bytes((*c).try_into().unwrap()) as f64).collect()
        }
        FLOAT => t.float_data.iter().map(|v| *v as f64).collect(),
        DOUBLE if !t.raw_data.is_empty() => {
            raw(8)?.iter().map(|c| f64::from_le_bytes((*c).try_into().unwrap())).collect()
        }
        DOUBLE => t.double_data.clone(),
        INT64 if !t.raw_data.is_empty() => {
            raw(8)?.iter().map(|c| i64::from_le_bytes((*c).try_into().unwrap()) as f64).collect()
        }
        INT64 => t.int64_data.iter().map(|v| *v as f64).collect(),
        INT32 if !t.raw_data.is_empty() => {
            raw(4)?.iter().map(|c| i32::from_le_bytes((*c).try_into().unwrap()) as f64).collect()
        }
        INT32 => t.int32_data.iter().map(|v| *v as f64).collect(),
        other => {
            return Err(format!("tensor '{name}' has data type {other} (float, double, int32 and int64 are read)"))
        }
    };
    if data.len() != n {
        return Err(format!("tensor '{name}' has {} values for shape {shape:?}", data.len()));
    }
    if let Some(v) = data.iter().find(|v| !v.is_finite()) {
        return Err(format!("tensor '{name}' holds {v}"));
    }
    Ok(Tensor { shape, data })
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
                "op {other} is not read (a feed-forward ReLU network is Gemm, MatMul, Add, Sub, Mul, Div, Relu, Flatten, Reshape, Squeeze, Unsqueeze, Identity and Constant nodes)"
            )),
        }
    }

    /// The ops that only reshape a value (its element order unchanged).
    fn reshape_op(&self, n: &NodeProto, op: &str) -> Result<Value, String> {
        match op {
            "Flatten" => {
                let v = self.get(n, 0)?.clone();
                let s = shape_of(&v);
                let r = s.len() as i64;
                let mut axis = attr_i(n, "axis", 1);
                if axis < 0 {
                    axis += r;
                }
                if !(0..=r).contains(&axis) {
                    return Err(format!("axis {axis} is out of range for rank {r}"));
                }
                let a = axis as usize;
                Ok(reshaped(v, vec![numel(&s[..a]), numel(&s[a..])]))
            }
            "Reshape" => {
                let v = self.get(n, 0)?.clone();
                let target = self.konst(n, 1)?.data.clone();
                let s = shape_of(&v);
                let new = reshape_target(&s, &target, attr_i(n, "allowzero", 0) != 0)?;
                Ok(reshaped(v, new))
            }
            "Squeeze" => {
                let v = self.get(n, 0)?.clone();
                let s = shape_of(&v);
                let axes = self.axes(n, s.len())?;
                let mut new = Vec::new();
                for (k, d) in s.iter().enumerate() {
                    let listed = axes.as_ref().is_some_and(|a| a.contains(&k));
                    if listed && *d != 1 {
                        return Err(format!("dimension {k} has size {d}, not 1"));
                    }
                    if !(listed || axes.is_none() && *d == 1) {
                        new.push(*d);
                    }
                }
                Ok(reshaped(v, new))
            }
            "Unsqueeze" => {
                let v = self.get(n, 0)?.clone();
                let s = shape_of(&v);
                let raw = match self.opt_const(n, 1)? {
                    Some(t) => t.data.iter().map(|x| *x as i64).collect(),
                    None => attr_ints(n, "axes"),
                };
                let r = (s.len() + raw.len()) as i64;
                let mut axes: Vec<usize> = raw
                    .iter()
                    .map(|a| if *a < 0 { a + r } else { *a })
                    .map(|a| {
                        usize::try_from(a).ok().filter(|a| (*a as i64) < r).ok_or(format!("axis {a} is out of range"))
                    })
                    .collect::<Result<_, _>>()?;
                axes.sort_unstable();
                let mut new = s.clone();
                for a in axes {
                    new.insert(a, 1);
                }
                Ok(reshaped(v, new))
            }
            "Transpose" => {
                let v = self.get(n, 0)?.clone();
                let s = shape_of(&v);
                let perm: Vec<usize> = match attr_ints(n, "perm") {
                    p if p.is_empty() => (0..s.len()).rev().collect(),
                    p => p.iter().map(|x| *x as usize).collect(),
                };
                let mut sorted = perm.clone();
                sorted.sort_unstable();
                if sorted != (0..s.len()).collect::<Vec<_>>() {
                    return Err(format!("perm {perm:?} is not a permutation of rank {}", s.len()));
                }
                let new: Vec<usize> = perm.iter().map(|p| s[*p]).collect();
                match v {
                    Value::Const(t) => Ok(Value::Const(transpose(&t, &perm))),
                    Value::Var(a) => {
                        // a transpose that only moves size-1 dimensions keeps the element order
                        let order: Vec<usize> = perm.iter().copied().filter(|p| s[*p] != 1).collect();
                        if order.windows(2).any(|w| w[0] > w[1]) {
                            return Err("a Transpose that reorders the network's values is not read".into());
                        }
                        Ok(Value::Var(Affine { shape: new, ..a }))
                    }
                }
            }
            _ => unreachable!("dispatched by node"),
        }
    }

    /// Shape arithmetic on constants (what `x.view(x.size(0), -1)` exports).
    fn shape_arith(&self, n: &NodeProto, op: &str) -> Result<Value, String> {
        match op {
            "Shape" => {
                let s = shape_of(self.get(n, 0)?);
                let r = s.len() as i64;
                let clampi = |x: i64| (if x < 0 { x + r } else { x }).clamp(0, r) as usize;
                let (a, b) = (clampi(attr_i(n, "start", 0)), clampi(attr_i(n, "end", r)));
                let data: Vec<f64> = s[a..b.max(a)].iter().map(|d| *d as f64).collect();
                Ok(Value::Const(Tensor { shape: vec![data.len()], data }))
            }
            "Gather" => {
                let (data, idx) = (self.konst(n, 0)?, self.konst(n, 1)?);
                if data.shape.len() != 1 || attr_i(n, "axis", 0) != 0 {
                    return Err("only Gather of a 1-D constant along axis 0 is read".into());
                }
                let len = data.data.len() as i64;
                let out: Vec<f64> = idx
                    .data
                    .iter()
                    .map(|i| {
                        let i = *i as i64;
                        let j = if i < 0 { i + len } else { i };
                        (0..len).contains(&j).then(|| data.data[j as usize]).ok_or(format!("index {i} is out of range"))
                    })
                    .collect::<Result<_, _>>()?;
                Ok(Value::Const(Tensor { shape: idx.shape.clone(), data: out }))
            }
            "Concat" => {
                let mut data = Vec::new();
                for k in 0..n.input.len() {
                    let t = self
                        .konst(n, k)
                        .map_err(|_| "only Concat of constants (shape arithmetic) is read".to_string())?;
                    if t.shape.len() > 1 {
                        return Err("only Concat of 1-D constants is read".into());
                    }
                    data.extend_from_slice(&t.data);
                }
                Ok(Value::Const(Tensor { shape: vec![data.len()], data }))
            }
            "Cast" => {
                let to = attr_i(n, "to", FLOAT as i64) as i32;
                match self.get(n, 0)?.clone() {
                    Value::Const(mut t) => {
                        match to {
                            INT32 | INT64 => t.data.iter_mut().for_each(|v| *v = v.trunc()),
                            FLOAT => t.data.iter_mut().for_each(|v| *v = *v as f32 as f64),
                            DOUBLE => {}
                            other => return Err(format!("Cast to data type {other} is not read")),
                        }
                        Ok(Value::Const(t))
                    }
                    Value::Var(v) if to == FLOAT => Ok(Value::Var(v)),
                    Value::Var(_) => Err(format!("the network's values must stay float32 (Cast to {to})")),
                }
            }
            _ => unreachable!("dispatched by node"),
        }
    }
    /// Squeeze's axes (an input from opset 13, an attribute before), normalized; `None`: all.
    fn axes(&self, n: &NodeProto, rank: usize) -> Result<Option<Vec<usize>>, String> {
        let raw: Vec<i64> = match self.opt_const(n, 1)? {
            Some(t) => t.data.iter().map(|x| *x as i64).collect(),
            None => attr_ints(n, "axes"),
        };
        if raw.is_empty() {
            return Ok(None);
        }
        let r = rank as i64;
        raw.iter()
            .map(|a| {
                let b = if *a < 0 { a + r } else { *a };
                (0..r).contains(&b).then_some(b as usize).ok_or(format!("axis {a} is out of range for rank {rank}"))
            })
            .collect::<Result<_, _>>()
            .map(Some)
    }

    fn relu(&mut self, v: Affine) -> Result<Affine, String> {
        if v.base != self.layers.len() {
            return Err("it reads a value from before another ReLU layer: the network is not a chain".into());
        }
        if v.is_identity() && self.layers.last().is_some_and(|l| l.relu) {
            return Ok(v); // relu(relu(x)) = relu(x)
        }
        let n = v.n();
        if n > MAX_WIDTH {
            return Err(format!("a layer of {n} units; at most {MAX_WIDTH} are read"));
        }
        self.layers.push(LayerF64 { n_in: v.d, n_out: n, w: v.w, b: v.b, relu: true });
        Ok(Affine::identity(n, v.shape, self.layers.len()))
    }

    fn gemm(&self, n: &NodeProto) -> Result<Value, String> {
        let Value::Var(a) = self.get(n, 0)?.clone() else {
            return Err("input A must depend on the network's input (B and C constants)".into());
        };
        let b = self.konst(n, 1).map_err(|_| "input B must be a constant (the weights)".to_string())?;
        let c = self.opt_const(n, 2).map_err(|_| "input C must be a constant (the bias)".to_string())?;
        let (alpha, beta) = (attr_f(n, "alpha", 1.0), attr_f(n, "beta", 1.0));
        let (ta, tb) = (attr_i(n, "transA", 0) != 0, attr_i(n, "transB", 0) != 0);
        if a.shape.len() != 2 || b.shape.len() != 2 {
            return Err(format!("A {:?} and B {:?} must be 2-D", a.shape, b.shape));
        }
        let (rows, k) = if ta { (a.shape[1], a.shape[0]) } else { (a.shape[0], a.shape[1]) };
        if rows != 1 {
            return Err(format!("A has {rows} rows; one sample (batch 1) is read"));
        }
        let (bk, m) = if tb { (b.shape[1], b.shape[0]) } else { (b.shape[0], b.shape[1]) };
        if bk != k {
            return Err(format!("A has {k} columns but B has {bk} rows"));
        }
        if m > MAX_WIDTH {
            return Err(format!("{m} outputs; at most {MAX_WIDTH} are read"));
        }
        // y_j = alpha Σ_i a_i B'[i, j] + beta C_j, B' = B or Bᵀ
        let mut w = vec![0.0; m * k];
        for j in 0..m {
            for i in 0..k {
                let bij = if tb { b.data[j * k + i] } else { b.data[i * m + j] };
                w[j * k + i] = alpha * bij;
            }
        }
        let bias = match c {
            Some(c) => {
                let s = broadcast(&[1, m], &c.shape)?;
                if s != [1, m] {
                    return Err(format!("C {:?} does not broadcast to [1, {m}]", c.shape));
                }
                broadcast_to(c, &[1, m]).iter().map(|v| beta * v).collect()
            }
            None => vec![0.0; m],
        };
        Ok(Value::Var(a.map(&w, m, &bias, vec![1, m])))
    }

    fn matmul(&self, n: &NodeProto) -> Result<Value, String> {
        match (self.get(n, 0)?, self.get(n, 1)?) {
            (Value::Var(a), Value::Const(b)) => {
                let k = *a.shape.last().ok_or("A is a scalar")?;
                if b.shape.len() != 2 || b.shape[0] != k {
                    return Err(format!("B {:?} must be 2-D with {k} rows (A is {:?})", b.shape, a.shape));
                }
                if a.n() != k {
                    return Err(format!("A {:?} holds more than one row; one sample (batch 1) is read", a.shape));
                }
                let m = b.shape[1];
                if m > MAX_WIDTH {
                    return Err(format!("{m} outputs; at most {MAX_WIDTH} are read"));
                }
                let w: Vec<f64> =
                    (0..m).flat_map(|j| (0..k).map(move |i| (i, j))).map(|(i, j)| b.data[i * m + j]).collect();
                let mut shape = a.shape.clone();
                *shape.last_mut().expect("rank >= 1") = m;
                Ok(Value::Var(a.map(&w, m, &vec![0.0; m], shape)))
            }
            (Value::Const(w), Value::Var(x)) => {
                let k = x.n();
                let ok_shape = x.shape.len() == 1 || (x.shape.len() >= 2 && x.shape[x.shape.len() - 1] == 1);
                if w.shape.len() != 2 || w.shape[1] != k || !ok_shape {
                    return Err(format!(
                        "A {:?} must be 2-D with {k} columns against B {:?} (a column)",
                        w.shape, x.shape
                    ));
                }
                let m = w.shape[0];
                if m > MAX_WIDTH {
                    return Err(format!("{m} outputs; at most {MAX_WIDTH} are read"));
                }
                // [k] -> [m]; [..., k, 1] -> [..., m, 1] (numpy's matmul keeps the batch dims)
                let mut shape = x.shape.clone();
                let r = shape.len();
                shape[if r == 1 { 0 } else { r - 2 }] = m;
                Ok(Value::Var(x.map(&w.data, m, &vec![0.0; m], shape)))
            }
            (Value::Var(_), Value::Var(_)) => {
                Err("a product of two values that depend on the input is not linear".into())
            }
            (Value::Const(_), Value::Const(_)) => Err("MatMul of two constants is not read".into()),
        }
    }

    fn arith(&self, n: &NodeProto, op: &str) -> Result<Value, String> {
        let (x, y) = (self.get(n, 0)?.clone(), self.get(n, 1)?.clone());
        let apply = |a: f64, b: f64| match op {
            "Add" => a + b,
            "Sub" => a - b,
            "Mul" => a * b,
            _ => a / b,
        };
        match (x, y) {
            (Value::Const(a), Value::Const(b)) => {
                let s = broadcast(&a.shape, &b.shape)?;
                checked_numel(&s)?;
                let (va, vb) = (broadcast_to(&a, &s), broadcast_to(&b, &s));
                Ok(Value::Const(Tensor { data: va.iter().zip(&vb).map(|(p, q)| apply(*p, *q)).collect(), shape: s }))
            }
            (Value::Var(v), Value::Const(c)) => {
                let cv = var_const(&v, &c)?;
                if op == "Div" && cv.contains(&0.0) {
                    return Err("division by a zero constant".into());
                }
                Ok(Value::Var(match op {
                    "Add" | "Sub" => v.rows_with(&cv, |w, _| w, apply),
                    _ => v.rows_with(&cv, apply, apply),
                }))
            }
            (Value::Const(c), Value::Var(v)) => {
                let cv = var_const(&v, &c)?;
                Ok(Value::Var(match op {
                    "Add" => v.rows_with(&cv, |w, _| w, |b, c| c + b),
                    "Sub" => v.rows_with(&cv, |w, _| -w, |b, c| c - b),
                    "Mul" => v.rows_with(&cv, |w, c| c * w, |b, c| c * b),
                    _ => return Err("a constant divided by a value that depends on the input is not linear".into()),
                }))
            }
            (Value::Var(a), Value::Var(b)) => {
                if !matches!(op, "Add" | "Sub") {
                    return Err(format!("{op} of two values that depend on the input is not linear"));
                }
                if a.base != b.base || a.shape != b.shape {
                    return Err(
                        "the two operands come from different layers or shapes: the network is not a chain".into()
                    );
                }
                let mut out = a.clone();
                out.w.iter_mut().zip(&b.w).for_each(|(p, q)| *p = apply(*p, *q));
                out.b.iter_mut().zip(&b.b).for_each(|(p, q)| *p = apply(*p, *q));
                Ok(Value::Var(out))
            }
        }
    }
}

/// A constant broadcast against a variable that it must not enlarge: one value per element.
fn var_const(v: &Affine, c: &Tensor) -> Result<Vec<f64>, String> {
    let s = broadcast(&v.shape, &c.shape)?;
    if numel(&s) != v.n() {
        return Err(format!("the constant {:?} would broadcast the value {:?} to {s:?}", c.shape, v.shape));
    }
    Ok(broadcast_to(c, &s))
}

fn shape_of(v: &Value) -> Vec<usize> {
    match v {
        Value::Const(t) => t.shape.clone(),
        Value::Var(a) => a.shape.clone(),
    }
}

fn reshaped(v: Value, shape: Vec<usize>) -> Value {
    match v {
        Value::Const(t) => Value::Const(Tensor { shape, ..t }),
        Value::Var(a) => Value::Var(Affine { shape, ..a }),
    }
}

/// Reshape's target: 0 copies a dimension (unless `allowzero`), -1 is inferred.
fn reshape_target(s: &[usize], target: &[f64], allowzero: bool) -> Result<Vec<usize>, String> {
    let total = numel(s);
    let mut out = Vec::with_capacity(target.len());
    let mut infer = None;
    for (k, t) in target.iter().enumerate() {
        match *t as i64 {
            -1 if infer.is_none() => {
                infer = Some(k);
                out.push(1);
            }
            0 if !allowzero => out.push(*s.get(k).ok_or(format!("dimension {k} to copy does not exist"))?),
            d if d >= 0 => out.push(d as usize),
            d => return Err(format!("target dimension {d} is not read")),
        }
    }
    let known = checked_numel(&out)?;
    if let Some(k) = infer {
        if known == 0 || total % known != 0 {
            return Err(format!("cannot reshape {s:?} to {target:?}"));
        }
        out[k] = total / known;
    }
    if numel(&out) != total {
        return Err(format!("cannot reshape {s:?} ({total} values) to {out:?}"));
    }
    Ok(out)
}

fn transpose(t: &Tensor, perm: &[usize]) -> Tensor {
    let r = t.shape.len();
    let new: Vec<usize> = perm.iter().map(|p| t.shape[*p]).collect();
    let mut strides = vec![1usize; r];
    for k in (0..r.saturating_sub(1)).rev() {
        strides[k] = strides[k + 1] * t.shape[k + 1];
    }
    let n = numel(&new);
    let mut data = Vec::with_capacity(n);
    let mut idx = vec![0usize; r];
    for _ in 0..n {
        data.push(t.data[(0..r).map(|k| idx[k] * strides[perm[k]]).sum::<usize>()]);
        for k in (0..r).rev() {
            idx[k] += 1;
            if idx[k] < new[k] {
                break;
            }
            idx[k] = 0;
        }
    }
    Tensor { shape: new, data }
}

fn attr<'a>(n: &'a NodeProto, name: &str) -> Option<&'a AttributeProto> {
    n.attribute.iter().find(|a| a.name == name)
}
fn attr_i(n: &NodeProto, name: &str, default: i64) -> i64 {
    attr(n, name).map_or(default, |a| a.i)
}
fn attr_f(n: &NodeProto, name: &str, default: f64) -> f64 {
    attr(n, name).map_or(default, |a| a.f as f64)
}
fn attr_ints(n: &NodeProto, name: &str) -> Vec<i64> {
    attr(n, name).map(|a| a.ints.clone()).unwrap_or_default()
}

/// A `Constant` node's tensor.
fn constant(n: &NodeProto) -> Result<Tensor, String> {
    let a = n.attribute.first().ok_or("a Constant needs a value attribute")?;
    match a.name.as_str() {
        "value" => tensor(a.t.as_ref().ok_or("value holds no tensor")?),
        "value_float" => Ok(Tensor { shape: vec![], data: vec![a.f as f64] }),
        "value_floats" => {
            Ok(Tensor { shape: vec![a.floats.len()], data: a.floats.iter().map(|v| *v as f64).collect() })
        }
        "value_int" => Ok(Tensor { shape: vec![], data: vec![a.i as f64] }),
        "value_ints" => Ok(Tensor { shape: vec![a.ints.len()], data: a.ints.iter().map(|v| *v as f64).collect() }),
        other => Err(format!("a Constant's {other} is not read")),
    }
}
