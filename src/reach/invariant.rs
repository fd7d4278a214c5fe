//! Invariants for all time: a union B of cells of a grid over a region, containing the initial
//! box, inside the safe set, that one closed-loop step maps into itself. Then no state reached
//! from the initial box ever leaves B, whatever the horizon.
//!
//! The search is the greatest fixed point on the grid: every cell's one-step image (every
//! action the policy may take there, cells bisected where it is ambiguous) is bounded over
//! boxes; a cell whose image leaves the region or the safe set, or may end the episode, is
//! dropped, and so, in turn, is every cell whose image meets a dropped one. What remains is
//! invariant (each kept cell's image lies in the union of kept cells it meets).

use super::policy_sets::PolicySets;
use super::tube::with_actions;
use super::ReachSettings;
use crate::envs::box_dynamics::{BoxDynamics, Termination};
use crate::interval::{box_within, Iv, IvBox};
use rayon::prelude::*;

/// The largest grid an invariant search takes (cells in all).
pub const MAX_CELLS: usize = 4_000_000;

/// A grid over a region and the cells of it found invariant.
#[derive(Clone, Debug)]
pub struct Invariant {
    pub region: IvBox,
    pub cells_per_dim: usize,
    /// One flag per cell (axis 0 varies fastest): kept in the invariant set.
    pub kept: Vec<bool>,
    /// Whether every cell meeting the initial box is kept: the proof for all time.
    pub holds: bool,
}

impl Invariant {
    /// Cell `i` as a box.
    pub fn cell(&self, i: usize) -> IvBox {
        cell_box(&self.region, self.cells_per_dim, i)
    }
    /// The kept cells as boxes.
    pub fn kept_boxes(&self) -> Vec<IvBox> {
        (0..self.kept.len()).filter(|i| self.kept[*i]).map(|i| self.cell(i)).collect()
    }
}

fn cell_box(region: &[Iv], n: usize, mut i: usize) -> IvBox {
    region
        .iter()
        .map(|r| {
            let k = i % n;
            i /= n;
            let w = r.width() / n as f64;
            // the last cell ends exactly at the region's end
            let hi = if k + 1 == n { r.hi } else { r.lo + (k + 1) as f64 * w };
            Iv::new(r.lo + k as f64 * w, hi)
        })
        .collect()
}

/// Indices of the cells per dimension that `b` meets (inclusive ranges), or `None` when `b`
/// leaves the region.
fn cell_ranges(region: &[Iv], n: usize, b: &[Iv]) -> Option<Vec<(usize, usize)>> {
    region
        .iter()
        .zip(b)
        .map(|(r, v)| {
            if !v.within(*r) {
                return None;
            }
            let w = r.width() / n as f64;
            // cells are closed: a value on a shared face meets both (hence the small slack)
            let lo = (((v.lo - r.lo) / w) * (1.0 + 1e-12) - 1e-9).floor().max(0.0) as usize;
            let hi = (((v.hi - r.lo) / w) * (1.0 + 1e-12) + 1e-9).floor().max(0.0) as usize;
            Some((lo.min(n - 1), hi.min(n - 1)))
        })
        .collect()
}

/// Every cell index in the product of `ranges`.
fn cells_in(ranges: &[(usize, usize)], n: usize, out: &mut Vec<u32>) {
    let mut idx: Vec<usize> = ranges.iter().map(|r| r.0).collect();
    loop {
        let mut flat = 0usize;
        for k in (0..idx.len()).rev() {
            flat = flat * n + idx[k];
        }
        out.push(flat as u32);
        let mut k = 0;
        loop {
            if k == idx.len() {
                return;
            }
            if idx[k] < ranges[k].1 {
                idx[k] += 1;
                break;
            }
            idx[k] = ranges[k].0;
            k += 1;
        }
    }
}

/// The cells `i`'s one-step image meets, or `None` when that image leaves the region or the
/// safe set or may end the episode.
fn successors(
    dynamics: &dyn BoxDynamics,
    policy: &PolicySets,
    region: &[Iv],
    n: usize,
    safe: Option<&IvBox>,
    settings: &ReachSettings,
    i: usize,
) -> Option<Vec<u32>> {
    let mut pieces = Vec::new();
    with_actions(dynamics, policy, cell_box(region, n, i), settings.refine_depth, &settings.resolution, &mut pieces);
    let mut out = Vec::new();
    for (piece, actions) in pieces {
        for a in actions {
            let img = dynamics.step(&piece, &a);
            if dynamics.termination(&img) != Termination::Never || safe.is_some_and(|s| !box_within(&img, s)) {
                return None;
            }
            cells_in(&cell_ranges(region, n, &img)?, n, &mut out);
        }
    }
    out.sort_unstable();
    out.dedup();
    Some(out)
}

/// Search `region` (cut into `n` cells per dimension) for an invariant set holding `init`.
pub fn search(
    dynamics: &dyn BoxDynamics,
    policy: &PolicySets,
    init: &[Iv],
    safe: Option<&IvBox>,
    region: IvBox,
    n: usize,
    settings: &ReachSettings,
    tick: &(dyn Fn() + Sync),
) -> Invariant {
    let total = n.pow(region.len() as u32);
    let succ: Vec<Option<Vec<u32>>> = (0..total)
        .into_par_iter()
        .map(|i| {
            let s = successors(dynamics, policy, &region, n, safe, settings, i);
            if i % 1024 == 0 {
                tick();
            }
            s
        })
        .collect();
    // predecessors in compressed rows
    let mut start = vec![0u32; total + 1];
    for s in succ.iter().flatten() {
        for &j in s {
            start[j as usize + 1] += 1;
        }
    }
    for k in 0..total {
        start[k + 1] += start[k];
    }
    let mut fill = start.clone();
    let mut pred = vec![0u32; start[total] as usize];
    for (i, s) in succ.iter().enumerate() {
        for &j in s.iter().flatten() {
            pred[fill[j as usize] as usize] = i as u32;
            fill[j as usize] += 1;
        }
    }
    let mut kept: Vec<bool> = succ.iter().map(Option::is_some).collect();
    let mut work: Vec<usize> = (0..total).filter(|i| !kept[*i]).collect();
    while let Some(j) = work.pop() {
        for &p in &pred[start[j] as usize..start[j + 1] as usize] {
            if std::mem::replace(&mut kept[p as usize], false) {
                work.push(p as usize);
            }
        }
    }
    let holds = match cell_ranges(&region, n, init) {
        Some(r) => {
            let mut cells = Vec::new();
            cells_in(&r, n, &mut cells);
            cells.iter().all(|c| kept[*c as usize])
        }
        None => false,
    };
    Invariant { region, cells_per_dim: n, kept, holds }
}
