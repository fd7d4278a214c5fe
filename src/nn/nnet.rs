//! The NNet text format of Reluplex/Marabou: hidden layers ReLU, output linear, input
//! normalization `(clip(x, min, max) - mean) / range` and output `y * range + mean`.
//!
//! Reading folds the normalization into the first and last layers (computed in f64), so the
//! returned `ReluNet` is a function of the raw input; the input min/max are returned as
//! the network's domain (NNet clips inputs to it; the IR does not).

use super::{Dense, NnError, ReluNet};
use crate::atomic_file::write_atomic;
use std::path::Path;

/// A network read from an NNet file, with its declared input domain.
#[derive(Clone, Debug, PartialEq)]
pub struct NnetNetwork {
    pub net: ReluNet,
    pub input_min: Vec<f32>,
    pub input_max: Vec<f32>,
}

/// Parse NNet text; `path` only names the source in errors.
pub fn parse(text: &str, path: &str) -> Result<NnetNetwork, NnError> {
    let mut r = NnetLines::new(text, path);
    let (num_layers, sizes) = r.sizes()?;
    let n_in = sizes[0];
    let _unused_flag = r.numbers("the symmetric flag")?;
    let mins = r.take("input minimums", n_in)?;
    let maxs = r.take("input maximums", n_in)?;
    let means = r.take("means", n_in + 1)?;
    let ranges = r.take("ranges", n_in + 1)?;
    if let Some(v) = ranges.iter().find(|v| **v == 0.0 || !v.is_finite()) {
        return Err(r.err(0, format!("normalization range {v} must be finite and non-zero")));
    }
    let mut layers = Vec::new();
    for l in 0..num_layers {
        let (fan_in, fan_out) = (sizes[l], sizes[l + 1]);
        let mut w: Vec<Vec<f64>> =
            (0..fan_out).map(|_| r.take(&format!("layer {} weights", l + 1), fan_in)).collect::<Result<_, _>>()?;
        let mut b: Vec<f64> = (0..fan_out)
            .map(|_| r.take(&format!("layer {} biases", l + 1), 1).map(|v| v[0]))
            .collect::<Result<_, _>>()?;
        // the file's input and output normalization, folded into the first and last layers
        if l == 0 {
            for (row, bo) in w.iter_mut().zip(b.iter_mut()) {
                for i in 0..n_in {
                    row[i] /= ranges[i];
                    *bo -= row[i] * means[i];
                }
            }
        }
        if l == num_layers - 1 {
            let (m, rng) = (means[n_in], ranges[n_in]);
            for (row, bo) in w.iter_mut().zip(b.iter_mut()) {
                row.iter_mut().for_each(|v| *v *= rng);
                *bo = *bo * rng + m;
            }
        }
        let to32 = |v: &[f64]| v.iter().map(|x| *x as f32).collect::<Vec<f32>>();
        let rows = w.iter().map(|r| to32(r)).collect();
        layers.push(Dense::new(rows, to32(&b), l + 1 < num_layers)?);
    }
    Ok(NnetNetwork {
        net: ReluNet::new(layers)?,
        input_min: mins.iter().map(|v| *v as f32).collect(),
        input_max: maxs.iter().map(|v| *v as f32).collect(),
    })
}

/// The lines of an NNet file that hold numbers (comments and blank lines skipped).
struct NnetLines<'a> {
    lines: Box<dyn Iterator<Item = (usize, &'a str)> + 'a>,
    path: &'a str,
}

impl<'a> NnetLines<'a> {
    fn new(text: &'a str, path: &'a str) -> Self {
        let lines = text.lines().enumerate().filter(|(_, l)| {
            let t = l.trim();
            !t.is_empty() && !t.starts_with("//")
        });
        NnetLines { lines: Box::new(lines), path }
    }

    fn err(&self, line: usize, msg: String) -> NnError {
        NnError::Parse { path: self.path.to_string(), line, msg }
    }

    /// The numbers of the next line, with its line number.
    fn numbers(&mut self, what: &str) -> Result<(usize, Vec<f64>), NnError> {
        let (n, l) = self.lines.next().ok_or_else(|| self.err(0, format!("file ends before {what}")))?;
        let vals = l
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| s.parse::<f64>().map_err(|_| self.err(n + 1, format!("'{s}' is not a number ({what})"))))
            .collect::<Result<Vec<_>, _>>()?;
        Ok((n + 1, vals))
    }

    /// The first `len` numbers of the next line.
    fn take(&mut self, what: &str, len: usize) -> Result<Vec<f64>, NnError> {
        let (ln, v) = self.numbers(what)?;
        if v.len() < len {
            return Err(self.err(ln, format!("{what}: {} values, expected {len}", v.len())));
        }
        Ok(v[..len].to_vec())
    }

    fn size(&self, v: f64, ln: usize) -> Result<usize, NnError> {
        if v >= 1.0 && v.fract() == 0.0 && v <= MAX_SIZE as f64 {
            Ok(v as usize)
        } else {
            Err(self.err(ln, format!("{v} is not a positive integer size (at most {MAX_SIZE})")))
        }
    }

    /// The header and the layer sizes: the number of layers and `[input, hidden..., output]`.
    fn sizes(&mut self) -> Result<(usize, Vec<usize>), NnError> {
        let (ln, header) = self.numbers("the header")?;
        if header.len() < 3 {
            return Err(self.err(ln, "header needs numLayers, inputSize, outputSize, maxLayerSize".into()));
        }
        let num_layers = self.size(header[0], ln)?;
        let (ln, sizes) = self.numbers("the layer sizes")?;
        if sizes.len() < num_layers + 1 {
            let msg = format!("{} layer sizes for {num_layers} layers (need {})", sizes.len(), num_layers + 1);
            return Err(self.err(ln, msg));
        }
        let sizes = sizes[..num_layers + 1].iter().map(|v| self.size(*v, ln)).collect::<Result<Vec<_>, _>>()?;
        if self.size(header[1], 1)? != sizes[0] || self.size(header[2], 1)? != sizes[num_layers] {
            return Err(self.err(ln, "header input/output sizes disagree with the layer sizes".into()));
        }
        Ok((num_layers, sizes))
    }
}

/// Largest layer size (and layer count) an NNet file may declare: a bound that keeps a
/// malformed header from asking for absurd allocations.
const MAX_SIZE: usize = 1 << 20;

/// Read an NNet file.
pub fn read(path: &Path) -> Result<NnetNetwork, NnError> {
    let p = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|cause| NnError::Io { path: p.clone(), cause })?;
    parse(&text, &p)
}

/// Express `net` with NNet's fixed activation pattern (ReLU on hidden layers, linear output):
/// a final ReLU gets an identity layer after it, and a linear hidden layer `z` is carried
/// exactly as `relu(z)` and `relu(-z)`, recombined by the next layer.
pub fn to_nnet_layers(net: &ReluNet) -> Vec<Dense> {
    let src = net.layers();
    let mut out: Vec<Dense> = Vec::new();
    // `split` = the previous emitted layer carries [relu(z); relu(-z)] for a linear z.
    let mut split = false;
    for (k, layer) in src.iter().enumerate() {
        let mut rows = layer.rows();
        if split {
            rows = rows.into_iter().map(|r| r.iter().copied().chain(r.iter().map(|v| -v)).collect()).collect();
        }
        let bias = layer.biases().to_vec();
        let last = k + 1 == src.len();
        split = false;
        if last || layer.relu {
            out.push(Dense::new(rows, bias, !last || layer.relu).expect("valid shapes"));
        } else {
            let neg_rows: Vec<Vec<f32>> = rows.iter().map(|r| r.iter().map(|v| -v).collect()).collect();
            let neg_bias: Vec<f32> = bias.iter().map(|v| -v).collect();
            let all_rows = rows.into_iter().chain(neg_rows).collect();
            let all_bias = bias.into_iter().chain(neg_bias).collect();
            out.push(Dense::new(all_rows, all_bias, true).expect("valid shapes"));
            split = true;
        }
    }
    if out.last().expect("non-empty").relu {
        let n = out.last().expect("non-empty").out_dim();
        let eye = (0..n).map(|o| (0..n).map(|i| if i == o { 1.0 } else { 0.0 }).collect()).collect();
        out.push(Dense::new(eye, vec![0.0; n], false).expect("identity"));
    }
    out
}

/// NNet text for `net` over the input domain [`input_min`, `input_max`], no normalization.
pub fn to_string(net: &ReluNet, input_min: &[f32], input_max: &[f32]) -> String {
    use std::fmt::Write;
    let layers = to_nnet_layers(net);
    let n_in = net.in_dim();
    let mut sizes = vec![n_in];
    sizes.extend(layers.iter().map(Dense::out_dim));
    let join = |v: &mut dyn Iterator<Item = String>| v.collect::<Vec<_>>().join(",") + ",";
    let mut s = String::new();
    let _ = writeln!(s, "// Neural network written by magnets (NNet format; hidden ReLU, linear output)");
    let _ = writeln!(s, "{},{},{},{},", layers.len(), n_in, net.out_dim(), sizes.iter().max().expect("non-empty"));
    let _ = writeln!(s, "{}", join(&mut sizes.iter().map(|v| v.to_string())));
    let _ = writeln!(s, "0,");
    let _ = writeln!(s, "{}", join(&mut input_min.iter().map(|v| v.to_string())));
    let _ = writeln!(s, "{}", join(&mut input_max.iter().map(|v| v.to_string())));
    let _ = writeln!(s, "{}", join(&mut (0..=n_in).map(|_| "0".to_string())));
    let _ = writeln!(s, "{}", join(&mut (0..=n_in).map(|_| "1".to_string())));
    for layer in &layers {
        for row in layer.rows() {
            let _ = writeln!(s, "{}", join(&mut row.iter().map(|v| v.to_string())));
        }
        for b in layer.biases() {
            let _ = writeln!(s, "{b},");
        }
    }
    s
}

/// Write `net` as an NNet file, atomically.
pub fn write(net: &ReluNet, input_min: &[f32], input_max: &[f32], path: &Path) -> Result<(), NnError> {
    if input_min.len() != net.in_dim() || input_max.len() != net.in_dim() {
        return Err(NnError::Shape(format!(
            "input domain has {} / {} bounds for {} inputs",
            input_min.len(),
            input_max.len(),
            net.in_dim()
        )));
    }
    write_atomic(path, to_string(net, input_min, input_max).as_bytes())
        .map_err(|cause| NnError::Io { path: path.display().to_string(), cause })
}
