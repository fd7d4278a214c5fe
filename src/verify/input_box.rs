//! Boxes of the input space: per-dimension [lo, hi].

/// Per-dimension closed intervals.
pub type InputBox = Vec<(f64, f64)>;

/// Parse `"lo:hi,lo:hi,..."`; each pair needs finite lo <= hi.
pub fn parse_box(text: &str) -> Result<InputBox, String> {
    text.split(',')
        .enumerate()
        .map(|(d, part)| {
            let (lo, hi) = part.split_once(':').ok_or_else(|| format!("box dimension {d}: '{part}' is not lo:hi"))?;
            let parse =
                |s: &str| s.trim().parse::<f64>().map_err(|_| format!("box dimension {d}: '{s}' is not a number"));
            let (lo, hi) = (parse(lo)?, parse(hi)?);
            if !(lo.is_finite() && hi.is_finite()) || lo > hi {
                return Err(format!("box dimension {d}: need finite lo <= hi, got {lo}:{hi}"));
            }
            Ok((lo, hi))
        })
        .collect()
}
