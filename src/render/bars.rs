//! Grouped bar charts as PNG (plotters, the embedded font): one panel per group (an env), one
//! bar per series (a method) with a whisker of ± its std — the paper's Figure 8.

use super::plots::{register_font, FONT};
use super::png_file::write_rgb;
use plotters::prelude::*;
use std::path::Path;

/// One panel: its title and `(label, mean, std)` per bar.
pub struct Panel {
    pub title: String,
    pub bars: Vec<(String, f64, f64)>,
}

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// The first word of a label, for the x axis.
fn short(label: &str) -> String {
    label.split_whitespace().next().unwrap_or(label).to_string()
}

/// Draw `panels` in a grid of up to three columns into a PNG at `path`.
pub fn grouped_bars(path: &Path, title: &str, panels: &[Panel]) -> std::io::Result<()> {
    register_font();
    let cols = panels.len().clamp(1, 3);
    let rows = panels.len().div_ceil(cols).max(1);
    let (width, height) = (420 * cols as u32, 60 + 320 * rows as u32);
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(std::io::Error::other)?;
        let root = root.titled(title, (FONT, 22)).map_err(std::io::Error::other)?;
        for (panel, area) in panels.iter().zip(root.split_evenly((rows, cols))) {
            let lo = panel.bars.iter().map(|(_, m, s)| m - s).fold(0.0f64, f64::min);
            let hi = panel.bars.iter().map(|(_, m, s)| m + s).fold(0.0f64, f64::max);
            let pad = ((hi - lo) * 0.08).max(1e-6);
            let labels: Vec<String> = panel.bars.iter().map(|(l, _, _)| short(l)).collect();
            let n = panel.bars.len();
            let mut chart = ChartBuilder::on(&area)
                .caption(&panel.title, (FONT, 16))
                .margin(10)
                .x_label_area_size(28)
                .y_label_area_size(56)
                .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), (lo - pad)..(hi + pad))
                .map_err(std::io::Error::other)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(n)
                .x_label_formatter(&|x| {
                    let i = x.round();
                    if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                        labels[i as usize].clone()
                    } else {
                        String::new()
                    }
                })
                .label_style((FONT, 13))
                .draw()
                .map_err(std::io::Error::other)?;
            for (i, (_, mean, std)) in panel.bars.iter().enumerate() {
                let x = i as f64;
                let color = COLORS[i % COLORS.len()];
                chart
                    .draw_series(std::iter::once(Rectangle::new([(x - 0.35, 0.0), (x + 0.35, *mean)], color.filled())))
                    .map_err(std::io::Error::other)?;
                let whisker = vec![(x, mean - std), (x, mean + std)];
                let caps = [(mean - std), (mean + std)].map(|y| vec![(x - 0.12, y), (x + 0.12, y)]);
                chart
                    .draw_series(
                        [whisker, caps[0].clone(), caps[1].clone()].map(|p| PathElement::new(p, BLACK.stroke_width(2))),
                    )
                    .map_err(std::io::Error::other)?;
            }
        }
        root.present().map_err(std::io::Error::other)?;
    }
    write_rgb(path, width, height, &buf)
}
