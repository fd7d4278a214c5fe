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
    let err = |line: usize, msg: String| NnError::Parse { path: path.to_string(), line, msg };
    let mut lines = text.lines().enumerate().filter(|(_, l)| {
        let t = l.trim();
        !t.is_empty() && !t.starts_with("//")
    });
    let mut next_numbers = |what: &str| -> Result<(usize, Vec<f64>), NnError> {
        let (n, l) = lines.next().ok_or_else(|| err(0, format!("file ends before {what}")))?;
        let vals = l
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(|s| s.parse::<f64>().map_err(|_| err(n + 1, format!("'{s}' is not a number ({what})"))))
            .collect::<Result<Vec<_>, _>>()?;
        Ok((n + 1, vals))
    };
    let (ln, header) = next_numbers("the header")?;
    if header.len() < 3 {
        return Err(err(ln, "header needs numLayers, inputSize, outputSize, maxLayerSize".into()));
    }
    let as_size = |v: f64, ln: usize| -> Result<usize, NnError> {
        if v >= 1.0 && v.fract() == 0.0 {
            Ok(v as usize)
        } else {
            Err(err(ln, format!("{v} is not a positive integer size")))
        }
    };
    let num_layers = as_size(header[0], ln)?;
    let (ln, sizes) = next_numbers("the layer sizes")?;
    if sizes.len() < num_layers + 1 {
        return Err(err(ln, format!("{} layer sizes for {num_layers} layers (need {})", sizes.len(), num_layers + 1)));
    }
    let sizes = sizes[..num_layers + 1].iter().map(|v| as_size(*v, ln)).collect::<Result<Vec<_>, _>>()?;
    let (n_in, n_out) = (sizes[0], sizes[num_layers]);
    if as_size(header[1], 1)? != n_in || as_size(header[2], 1)? != n_out {
        return Err(err(ln, "header input/output sizes disagree with the layer sizes".into()));
    }
    let _unused_flag = next_numbers("the symmetric flag")?;
    let mut take = |what: &str, len: usize| -> Result<Vec<f64>, NnError> {
        let (ln, v) = next_numbers(what)?;
        if v.len() < len {
            return Err(err(ln, format!("{what}: {} values, expected {len}", v.len())));
        }
        Ok(v[..len].to_vec())
    };
    let mins = take("input minimums", n_in)?;
    let maxs = take("input maximums", n_in)?;
    let means = take("means", n_in + 1)?;
    let ranges = take("ranges", n_in + 1)?;
    if let Some(r) = ranges.iter().find(|r| **r == 0.0 || !r.is_finite()) {
        return Err(err(0, format!("normalization range {r} must be finite and non-zero")));
    }
    let mut layers = Vec::with_capacity(num_layers);
    for l in 0..num_layers {
        let (fan_in, fan_out) = (sizes[l], sizes[l + 1]);
        let mut w: Vec<Vec<f64>> =
            (0..fan_out).map(|_| take(&format!("layer {} weights", l + 1), fan_in)).collect::<Result<_, _>>()?;
        let mut b: Vec<f64> = (0..fan_out)
            .map(|_| take(&format!("layer {} biases", l + 1), 1).map(|v| v[0]))
            .collect::<Result<_, _>>()?;
        if l == 0 {
            for (row, bo) in w.iter_mut().zip(b.iter_mut()) {
                for i in 0..n_in {
                    row[i] /= ranges[i];
                    *bo -= row[i] * means[i];
                }
            }
        }
        if l == num_layers - 1 {
            let (m, r) = (means[n_in], ranges[n_in]);
            for (row, bo) in w.iter_mut().zip(b.iter_mut()) {
                row.iter_mut().for_each(|v| *v *= r);
                *bo = *bo * r + m;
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
