//! A grid verification report (`verify.json`) as the slice viewer reads it: per dimension the
//! cells, and per cube its cell in every dimension and what the policy may do there — the
//! set of actions (discrete) or the range of the first output (continuous). Witnesses and the
//! other outputs are left out, so the page stays small on large grids.

use serde::Serialize;

/// The viewer's data.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct GridSlices {
    /// Each dimension's name and its cells, in order.
    pub axes: Vec<SliceAxis>,
    /// `"actions"` (discrete: `labels` are action sets) or `"range"` (continuous: `values` are the
    /// midpoints of the first output's range, `labels` its printed range).
    pub kind: &'static str,
    /// Per cube: its cell index in each dimension.
    pub cells: Vec<Vec<u32>>,
    /// Per cube: what it shows, printed.
    pub labels: Vec<String>,
    /// Per cube: the number its colour is chosen by.
    pub values: Vec<f64>,
}

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SliceAxis {
    pub name: String,
    /// Each cell's low and high end (equal for a discrete axis's point cells).
    pub cells: Vec<[f64; 2]>,
}

/// The viewer's data for `report` (a `verify.json` as JSON), the dimensions named by `names`
/// (`x0`, `x1`, ... where it has too few); `None` for a report without cubes.
pub fn grid_slices(report: &serde_json::Value, names: &[String]) -> Option<GridSlices> {
    let cubes = report["cubes"].as_array().filter(|c| !c.is_empty())?;
    let bounds: Vec<Vec<(f64, f64)>> = cubes
        .iter()
        .map(|c| {
            c["bounds"]
                .as_array()
                .map(|b| b.iter().map(|lh| (lh[0].as_f64().unwrap_or(0.0), lh[1].as_f64().unwrap_or(0.0))).collect())
                .unwrap_or_default()
        })
        .collect();
    let dims = bounds[0].len();
    let mut axes = Vec::with_capacity(dims);
    let mut lows: Vec<Vec<f64>> = Vec::with_capacity(dims);
    for d in 0..dims {
        let mut cells: Vec<(f64, f64)> = bounds.iter().filter_map(|b| b.get(d).copied()).collect();
        cells.sort_by(|a, b| a.partial_cmp(b).expect("grid bounds are numbers"));
        cells.dedup();
        lows.push(cells.iter().map(|c| c.0).collect());
        let name = names.get(d).cloned().unwrap_or_else(|| format!("x{d}"));
        axes.push(SliceAxis { name, cells: cells.iter().map(|&(lo, hi)| [lo, hi]).collect() });
    }
    let cells =
        bounds.iter().map(|b| (0..dims).map(|d| lows[d].partition_point(|&lo| lo < b[d].0) as u32).collect()).collect();
    let discrete = cubes[0]["actions"].is_array();
    let (labels, values) = if discrete {
        let sets: Vec<String> = cubes
            .iter()
            .map(|c| {
                let a: Vec<String> = c["actions"].as_array().into_iter().flatten().map(|x| x.to_string()).collect();
                format!("{{{}}}", a.join(", "))
            })
            .collect();
        let mut distinct = sets.clone();
        distinct.sort();
        distinct.dedup();
        let values = sets.iter().map(|s| distinct.binary_search(s).expect("a set of its own list") as f64).collect();
        (sets, values)
    } else {
        let range = |c: &serde_json::Value| {
            let r = &c["ranges"][0];
            (r["min"].as_f64().unwrap_or(f64::NAN), r["max"].as_f64().unwrap_or(f64::NAN))
        };
        let labels = cubes.iter().map(|c| range(c)).map(|(lo, hi)| format!("[{lo:.3}, {hi:.3}]")).collect();
        let values = cubes.iter().map(|c| range(c)).map(|(lo, hi)| (lo + hi) / 2.0).collect();
        (labels, values)
    };
    Some(GridSlices { axes, kind: if discrete { "actions" } else { "range" }, cells, labels, values })
}
