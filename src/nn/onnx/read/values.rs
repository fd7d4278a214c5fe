//! The values a graph is folded into — constant tensors and affine maps of the current base —,
//! their shapes and broadcasting, initializer tensors, and node attributes.

use super::super::proto::*;

#[derive(Clone, Debug)]
pub(super) struct Tensor {
    pub(super) shape: Vec<usize>,
    pub(super) data: Vec<f64>,
}

/// `w a + b` over the base of layer count `base` (`w` is `n × d`, row-major).
#[derive(Clone, Debug)]
pub(super) struct Affine {
    pub(super) shape: Vec<usize>,
    pub(super) w: Vec<f64>,
    pub(super) b: Vec<f64>,
    pub(super) d: usize,
    pub(super) base: usize,
}

#[derive(Clone, Debug)]
pub(super) enum Value {
    Const(Tensor),
    Var(Affine),
}

/// Most values a tensor (or a pending affine map) may hold, and most values a network's input
/// or a layer may have: bounds that keep a malformed file from asking for absurd allocations.
pub(super) const MAX_VALUES: usize = 1 << 24;
pub(super) const MAX_WIDTH: usize = 4096;

pub(super) fn numel(shape: &[usize]) -> usize {
    shape.iter().product()
}

/// The element count of `shape`, refused beyond `MAX_VALUES`.
pub(super) fn checked_numel(shape: &[usize]) -> Result<usize, String> {
    shape
        .iter()
        .try_fold(1usize, |a, d| a.checked_mul(*d))
        .filter(|n| *n <= MAX_VALUES)
        .ok_or_else(|| format!("shape {shape:?} holds more than {MAX_VALUES} values"))
}

impl Affine {
    pub(super) fn identity(d: usize, shape: Vec<usize>, base: usize) -> Self {
        let mut w = vec![0.0; d * d];
        (0..d).for_each(|i| w[i * d + i] = 1.0);
        Affine { shape, w, b: vec![0.0; d], d, base }
    }
    pub(super) fn n(&self) -> usize {
        self.b.len()
    }
    pub(super) fn is_identity(&self) -> bool {
        let (n, d) = (self.n(), self.d);
        n == d
            && self.b.iter().all(|v| *v == 0.0)
            && (0..n * d).all(|k| self.w[k] == if k / d == k % d { 1.0 } else { 0.0 })
    }
    /// `m (rows × n) · self + c`, with the new shape.
    pub(super) fn map(&self, m: &[f64], rows: usize, c: &[f64], shape: Vec<usize>) -> Affine {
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
    pub(super) fn rows_with(&self, c: &[f64], f: impl Fn(f64, f64) -> f64, fb: impl Fn(f64, f64) -> f64) -> Affine {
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
pub(super) fn broadcast(a: &[usize], b: &[usize]) -> Result<Vec<usize>, String> {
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
pub(super) fn broadcast_to(t: &Tensor, shape: &[usize]) -> Vec<f64> {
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

pub(super) fn tensor(t: &TensorProto) -> Result<Tensor, String> {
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
        // a flag (Dropout's training_mode): one byte each in raw data, else in int32_data
        BOOL if !t.raw_data.is_empty() => raw(1)?.iter().map(|c| if c[0] != 0 { 1.0 } else { 0.0 }).collect(),
        BOOL => t.int32_data.iter().map(|v| if *v != 0 { 1.0 } else { 0.0 }).collect(),
        other => {
            return Err(format!(
                "tensor '{name}' has data type {other} (float, double, int32, int64 and bool are read)"
            ))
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

pub(super) fn attr<'a>(n: &'a NodeProto, name: &str) -> Option<&'a AttributeProto> {
    n.attribute.iter().find(|a| a.name == name)
}
pub(super) fn attr_i(n: &NodeProto, name: &str, default: i64) -> i64 {
    attr(n, name).map_or(default, |a| a.i)
}
pub(super) fn attr_f(n: &NodeProto, name: &str, default: f64) -> f64 {
    attr(n, name).map_or(default, |a| a.f as f64)
}
pub(super) fn attr_ints(n: &NodeProto, name: &str) -> Vec<i64> {
    attr(n, name).map(|a| a.ints.clone()).unwrap_or_default()
}

/// A `Constant` node's tensor.
pub(super) fn constant(n: &NodeProto) -> Result<Tensor, String> {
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
