//! Heatmaps of a verified grid, like the paper's Figures 3–7: one panel per cell of the outer
//! dimensions (3, 4, ...: columns from dims 3, 5, ..., rows from dims 4, 6, ...), each panel a
//! heatmap over dims 1 and 2. Discrete actions: the colour is the cube's action set (the exact
//! argmax set when the report has one, else the paper's overlap rule).
//! Continuous: the lower and the upper bound of the first action mean, side by side.

use super::png_file::write_rgb;
use crate::envs::Space;
use crate::verify::grid::{CubeResult, GridReport};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

const CELL: u32 = 20;
const GAP: u32 = 14;
const TITLE_H: u32 = 40;
/// One line per outer dimension above each panel.
const PANEL_LINE_H: u32 = 11;
const LEGEND_W: u32 = 190;

/// Colours of single actions; sets of several actions get the mean of theirs, darkened.
const ACTION_COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
];

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

fn set_color(actions: &[usize]) -> RGBColor {
    match actions {
        [] => RGBColor(200, 200, 200),
        [a] => ACTION_COLORS[a % ACTION_COLORS.len()],
        many => {
            let n = many.len() as u32;
            let sum = many
                .iter()
                .map(|a| ACTION_COLORS[a % ACTION_COLORS.len()])
                .fold((0u32, 0u32, 0u32), |s, c| (s.0 + c.0 as u32, s.1 + c.1 as u32, s.2 + c.2 as u32));
            RGBColor((sum.0 / n * 3 / 5) as u8, (sum.1 / n * 3 / 5) as u8, (sum.2 / n * 3 / 5) as u8)
        }
    }
}

/// A blue-to-yellow ramp for `t` in [0, 1].
fn ramp(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let stops =
        [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let x = t * (stops.len() - 1) as f64;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f64;
    let (a, b) = (stops[i], stops[i + 1]);
    RGBColor((a.0 + f * (b.0 - a.0)) as u8, (a.1 + f * (b.1 - a.1)) as u8, (a.2 + f * (b.2 - a.2)) as u8)
}

/// The set a cell shows: the exact argmax set when the report has one, else the overlap rule's.
fn shown_set(c: &CubeResult) -> &[usize] {
    if c.argmax_actions.is_empty() {
        &c.actions
    } else {
        &c.argmax_actions
    }
}

/// Mixed-radix position of `dims` (first fastest) of cell `k` per axis.
fn radix(ks: &[usize], sizes: &[usize], dims: &[usize]) -> usize {
    dims.iter().rev().fold(0, |acc, &d| acc * sizes[d] + ks[d])
}

/// Where everything goes: panels of `inner_x` x `inner_y` cells in `cols` x `rows`, once for a
/// discrete report and twice side by side (lower and upper bounds) for a continuous one.
struct Layout {
    /// The dimensions in drawing order: `order[0]` across each panel, `order[1]` up it, then
    /// the panels' columns and rows; the most decisive dimensions first.
    order: Vec<usize>,
    /// Cells per axis, in drawing order.
    sizes: Vec<usize>,
    inner_y: usize,
    col_dims: Vec<usize>,
    row_dims: Vec<usize>,
    cols: usize,
    rows: usize,
    panel_title_h: u32,
    panel_w: u32,
    panel_h: u32,
    halves: u32,
    half_w: u32,
    width: u32,
    height: u32,
}

impl Layout {
    fn new(report: &GridReport, continuous: bool, label_chars: usize) -> Self {
        let order = decisive_order(report, continuous);
        let sizes: Vec<usize> = order.iter().map(|d| report.grid.axes[*d].cells()).collect();
        let nd = sizes.len();
        let inner_y = if nd > 1 { sizes[1] } else { 1 };
        let col_dims: Vec<usize> = (2..nd).step_by(2).collect();
        let row_dims: Vec<usize> = (3..nd).step_by(2).collect();
        let cols: usize = col_dims.iter().map(|d| sizes[*d]).product();
        let rows: usize = row_dims.iter().map(|d| sizes[*d]).product();
        let panel_title_h = PANEL_LINE_H * (nd.saturating_sub(2)) as u32 + 3;
        // wide enough for the panel titles (one line per outer dimension) however few the cells
        let panel_w = (sizes[0] as u32 * CELL).max(if nd > 2 { 6 * label_chars as u32 + 8 } else { 0 });
        let panel_h = inner_y as u32 * CELL + panel_title_h;
        let halves = if continuous { 2 } else { 1 };
        let half_w = cols as u32 * (panel_w + GAP) + GAP;
        let width = (halves * half_w + LEGEND_W).max(760);
        let legend_h = if continuous { 40 + 11 * 14 + 20 } else { 8 * 22 };
        let height = TITLE_H + (rows as u32 * (panel_h + GAP) + GAP).max(legend_h) + 40;
        Layout {
            order,
            sizes,
            inner_y,
            col_dims,
            row_dims,
            cols,
            rows,
            panel_title_h,
            panel_w,
            panel_h,
            halves,
            half_w,
            width,
            height,
        }
    }

    /// Top-left pixel of panel (`col`, `row`) of `half`.
    fn panel(&self, half: u32, col: usize, row: usize) -> (u32, u32) {
        let px = half * self.half_w + GAP + col as u32 * (self.panel_w + GAP);
        let py = TITLE_H + GAP + (self.rows - 1 - row) as u32 * (self.panel_h + GAP);
        (px, py)
    }

    /// The cell of every axis of cube `index`, in drawing order.
    fn cell_of(&self, report: &GridReport, index: usize) -> Vec<usize> {
        let ks = grid_cell(report, index);
        self.order.iter().map(|d| ks[*d]).collect()
    }
}

/// The cell of every axis of cube `index` (axis 0 fastest, the grid's own order).
fn grid_cell(report: &GridReport, mut index: usize) -> Vec<usize> {
    report
        .grid
        .axes
        .iter()
        .map(|a| {
            let n = a.cells();
            let k = index % n;
            index /= n;
            k
        })
        .collect()
}

/// The dimensions ordered by how much the policy's answer changes along them: for each
/// dimension, the neighbouring cube pairs along it whose shown action sets differ (discrete),
/// or the summed change of the first output's range midpoint (continuous). Ties keep the
/// grid's order.
fn decisive_order(report: &GridReport, continuous: bool) -> Vec<usize> {
    let axes = &report.grid.axes;
    let by_index: std::collections::HashMap<usize, &CubeResult> = report.cubes.iter().map(|c| (c.index, c)).collect();
    let mut score = vec![0.0f64; axes.len()];
    let mut stride = 1usize;
    for (d, a) in axes.iter().enumerate() {
        for c in &report.cubes {
            let k = grid_cell(report, c.index)[d];
            if k + 1 >= a.cells() {
                continue;
            }
            if let Some(n) = by_index.get(&(c.index + stride)) {
                score[d] += if continuous {
                    let mid = |c: &CubeResult| c.ranges.first().map_or(0.0, |r| 0.5 * (r.min + r.max));
                    (mid(c) - mid(n)).abs()
                } else {
                    (shown_set(c) != shown_set(n)) as u8 as f64
                };
            }
        }
        stride *= a.cells();
    }
    let mut order: Vec<usize> = (0..axes.len()).collect();
    order.sort_by(|a, b| score[*b].total_cmp(&score[*a]).then(a.cmp(b)));
    order
}

/// What a heatmap is drawn from.
struct Heatmap<'a> {
    report: &'a GridReport,
    names: &'a [String],
    continuous: bool,
    layout: Layout,
    /// The first output's range over all cubes (continuous colours).
    lo_all: f64,
    span: f64,
}

fn err(e: impl std::fmt::Display) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

fn font(size: f64) -> TextStyle<'static> {
    (super::plots::FONT, size).into_font().color(&BLACK)
}

impl Heatmap<'_> {
    fn name(&self, d: usize) -> String {
        self.names.get(d).cloned().unwrap_or_else(|| format!("x{d}"))
    }

    fn draw_title(&self, root: &Area) -> std::io::Result<()> {
        let exact_sets = self.report.cubes.iter().all(|c| !c.argmax_actions.is_empty());
        let what = match (self.continuous, exact_sets) {
            (true, _) => "bounds of action mean 0",
            (false, true) => "actions that are the argmax somewhere in each hypercube",
            (false, false) => "action set per hypercube (overlap rule)",
        };
        let r = self.report;
        let title =
            format!("{} {} policy: {what} ({} hypercubes, {})", r.env, r.policy_kind.name(), r.cubes.len(), r.method);
        root.draw_text(&title, &font(15.0), (GAP as i32, 8)).map_err(err)?;
        let o = &self.layout.order;
        let mut inner = format!("in each panel: x = {}", self.name(o[0]));
        if self.layout.sizes.len() > 1 {
            inner += &format!(", y = {} (up)", self.name(o[1]));
        }
        root.draw_text(&inner, &font(12.0), (GAP as i32, 24)).map_err(err)
    }

    fn draw_cells(&self, root: &Area) -> std::io::Result<()> {
        let l = &self.layout;
        for c in &self.report.cubes {
            let ks = l.cell_of(self.report, c.index);
            let (col, row) = (radix(&ks, &l.sizes, &l.col_dims), radix(&ks, &l.sizes, &l.row_dims));
            let ky = if l.sizes.len() > 1 { ks[1] } else { 0 };
            for half in 0..l.halves {
                let (x0, y0) = l.panel(half, col, row);
                let px = (x0 + ks[0] as u32 * CELL) as i32;
                let py = (y0 + l.panel_title_h + (l.inner_y - 1 - ky) as u32 * CELL) as i32;
                let color = if self.continuous {
                    let r = &c.ranges[0];
                    ramp(((if half == 0 { r.min } else { r.max }) - self.lo_all) / self.span)
                } else {
                    set_color(shown_set(c))
                };
                root.draw(&Rectangle::new([(px, py), (px + CELL as i32 - 1, py + CELL as i32 - 1)], color.filled()))
                    .map_err(err)?;
            }
        }
        Ok(())
    }

    /// Above each panel, the outer dimensions' intervals.
    fn draw_panel_titles(&self, root: &Area) -> std::io::Result<()> {
        let l = &self.layout;
        let axes = &self.report.grid.axes;
        for row in 0..l.rows {
            for col in 0..l.cols {
                let mut parts = Vec::new();
                for (dims, mut rest) in [(&l.col_dims, col), (&l.row_dims, row)] {
                    for &d in dims {
                        let (lo, hi) = axes[l.order[d]].cell(rest % l.sizes[d]);
                        rest /= l.sizes[d];
                        parts.push(cell_label(&self.name(l.order[d]), lo, hi));
                    }
                }
                for half in 0..l.halves {
                    let (px, py) = l.panel(half, col, row);
                    for (k, part) in parts.iter().enumerate() {
                        root.draw_text(part, &font(10.0), (px as i32, (py + k as u32 * PANEL_LINE_H) as i32))
                            .map_err(err)?;
                    }
                }
            }
        }
        Ok(())
    }

    fn draw_legend(&self, root: &Area) -> std::io::Result<()> {
        let lx = (self.layout.halves * self.layout.half_w + 4) as i32;
        let mut ly = (TITLE_H + GAP) as i32;
        if self.continuous {
            for (k, label) in ["lower bound (left)", "upper bound (right)"].iter().enumerate() {
                root.draw_text(label, &font(12.0), (lx, ly + 16 * k as i32)).map_err(err)?;
            }
            ly += 40;
            for s in 0..=10 {
                let t = s as f64 / 10.0;
                let y = ly + (10 - s) * 14;
                root.draw(&Rectangle::new([(lx, y), (lx + 20, y + 13)], ramp(t).filled())).map_err(err)?;
                root.draw_text(&format!("{:.3}", self.lo_all + t * self.span), &font(11.0), (lx + 26, y))
                    .map_err(err)?;
            }
            return Ok(());
        }
        let cubes = &self.report.cubes;
        let mut sets: Vec<Vec<usize>> = cubes.iter().map(|c| shown_set(c).to_vec()).collect();
        sets.sort();
        sets.dedup();
        for s in sets {
            let n = cubes.iter().filter(|c| shown_set(c) == s.as_slice()).count();
            root.draw(&Rectangle::new([(lx, ly), (lx + 16, ly + 16)], set_color(&s).filled())).map_err(err)?;
            root.draw_text(&format!("{s:?}: {n} cubes"), &font(12.0), (lx + 22, ly + 2)).map_err(err)?;
            ly += 22;
        }
        Ok(())
    }

    fn draw_footer(&self, root: &Area) -> std::io::Result<()> {
        let list = |dims: &[usize]| {
            if dims.is_empty() {
                "-".to_string()
            } else {
                dims.iter().map(|d| self.name(self.layout.order[*d])).collect::<Vec<_>>().join(", ")
            }
        };
        let l = &self.layout;
        let foot = format!("panels: columns by {}, rows by {} (up)", list(&l.col_dims), list(&l.row_dims));
        root.draw_text(&foot, &font(12.0), (GAP as i32, l.height as i32 - 24)).map_err(err)
    }
}

/// A panel title's part for one outer dimension: its interval, or its value on a discrete axis.
fn cell_label(name: &str, lo: f64, hi: f64) -> String {
    if lo == hi {
        format!("{name} = {lo}")
    } else {
        format!("{name} [{lo:.2}, {hi:.2}]")
    }
}

/// Write the heatmap of `report` to `path`; `names` label the dimensions.
pub fn verify_heatmap(path: &Path, report: &GridReport, space: &Space, names: &[String]) -> std::io::Result<()> {
    super::plots::register_font();
    let continuous = matches!(space, Space::Box(_));
    let (lo_all, hi_all) = report
        .cubes
        .iter()
        .filter_map(|c| c.ranges.first())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| (a.min(r.min), b.max(r.max)));
    let name = |d: usize| names.get(d).cloned().unwrap_or_else(|| format!("x{d}"));
    let label_chars = (0..report.grid.axes.len())
        .flat_map(|d| (0..report.grid.axes[d].cells()).map(move |k| (d, k)))
        .map(|(d, k)| {
            let (lo, hi) = report.grid.axes[d].cell(k);
            cell_label(&name(d), lo, hi).chars().count()
        })
        .max()
        .unwrap_or(0);
    let layout = Layout::new(report, continuous, label_chars);
    let (width, height) = (layout.width, layout.height);
    let map = Heatmap { report, names, continuous, layout, lo_all, span: (hi_all - lo_all).max(1e-12) };
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        map.draw_title(&root)?;
        map.draw_cells(&root)?;
        map.draw_panel_titles(&root)?;
        map.draw_legend(&root)?;
        map.draw_footer(&root)?;
        root.present().map_err(err)?;
    }
    write_rgb(path, width, height, &buf)
}
