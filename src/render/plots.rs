//! Line plots as PNG with plotters' bitmap backend and an embedded font (no system fonts,
//! no GPU): the reward curve of training and the distillation fit.

use super::png_file::write_rgb;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

pub(crate) const FONT: &str = "magnets-sans";
static REGISTER: Once = Once::new();

pub(crate) fn register_font() {
    REGISTER.call_once(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT)
            .unwrap_or_else(|_| panic!("embedded font is valid"));
    });
}

/// One named curve of (x, y) points; NaN points are skipped.
pub struct Series<'a> {
    pub name: &'a str,
    pub points: Vec<(f64, f64)>,
}

const COLORS: [RGBColor; 4] =
    [RGBColor(31, 119, 180), RGBColor(255, 127, 14), RGBColor(44, 160, 44), RGBColor(214, 39, 40)];

/// Draw `series` as lines into a `width × height` PNG at `path`.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series<'_>],
    (width, height): (u32, u32),
) -> std::io::Result<()> {
    register_font();
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(std::io::Error::other)?;
        draw_lines(&root, title, x_label, y_label, series)?;
        root.present().map_err(std::io::Error::other)?;
    }
    write_rgb(path, width, height, &buf)
}

/// Draw `series` as lines with axes, a caption and a legend into `area`.
fn draw_lines<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series<'_>],
) -> std::io::Result<()> {
    let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let pts: Vec<(f64, f64)> = series.iter().flat_map(|s| s.points.iter().filter(finite).copied()).collect();
    let (x0, x1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (y0, y1) = pts.iter().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let span = |lo: f64, hi: f64| {
        if pts.is_empty() {
            (0.0, 1.0)
        } else if hi > lo {
            (lo, hi)
        } else {
            (lo - 1.0, lo + 1.0)
        }
    };
    let ((x0, x1), (y0, y1)) = (span(x0, x1), span(y0, y1));
    let pad = (y1 - y0) * 0.05;
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| std::io::Error::other(e.to_string());
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
        .map_err(err)?;
    chart.configure_mesh().x_desc(x_label).y_desc(y_label).label_style((FONT, 14)).draw().map_err(err)?;
    for (k, s) in series.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        chart
            .draw_series(LineSeries::new(s.points.iter().filter(finite).copied(), color.stroke_width(2)))
            .map_err(err)?
            .label(s.name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerRight)
        .draw()
        .map_err(err)?;
    Ok(())
}

/// The reward curve of training runs over a second panel of their mean episode cost, with the
/// cost limit drawn across it when there is one (PPO-Lagrangian).
pub fn reward_cost_curve(
    path: &Path,
    env: &str,
    runs: &[(&str, Vec<(f64, f64)>)],
    costs: &[(&str, Vec<(f64, f64)>)],
    cost_limit: Option<f64>,
) -> std::io::Result<()> {
    register_font();
    let (width, height) = (800u32, 800u32);
    let rewards: Vec<Series<'_>> = runs.iter().map(|(name, pts)| Series { name, points: pts.clone() }).collect();
    let mut cost_series: Vec<Series<'_>> =
        costs.iter().map(|(name, pts)| Series { name, points: pts.clone() }).collect();
    if let Some(limit) = cost_limit {
        let xs = costs.iter().flat_map(|(_, p)| p.iter().map(|q| q.0)).filter(|x| x.is_finite());
        let (lo, hi) = xs.fold((f64::MAX, f64::MIN), |(a, b), x| (a.min(x), b.max(x)));
        if lo <= hi {
            cost_series.push(Series { name: "cost limit", points: vec![(lo, limit), (hi, limit)] });
        }
    }
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(std::io::Error::other)?;
        let panels = root.split_evenly((2, 1));
        draw_lines(
            &panels[0],
            &format!("{env}: training return"),
            "env steps",
            "mean return (last 100 episodes)",
            &rewards,
        )?;
        draw_lines(
            &panels[1],
            &format!("{env}: episode cost"),
            "env steps",
            "mean cost (last 100 episodes)",
            &cost_series,
        )?;
        root.present().map_err(std::io::Error::other)?;
    }
    write_rgb(path, width, height, &buf)
}

/// The reward curve of one or more training runs: (env steps, mean return of the last 100
/// episodes) per run.
pub fn reward_curve(path: &Path, env: &str, runs: &[(&str, Vec<(f64, f64)>)]) -> std::io::Result<()> {
    let series: Vec<Series<'_>> = runs.iter().map(|(name, pts)| Series { name, points: pts.clone() }).collect();
    line_plot(
        path,
        &format!("{env}: training return"),
        "env steps",
        "mean return (last 100 episodes)",
        &series,
        (800, 500),
    )
}

/// A bar chart of the distillation fit: train and validation MSE per MAGNet.
pub fn distill_fit(path: &Path, env: &str, fits: &[crate::distill::NeuronFit]) -> std::io::Result<()> {
    register_font();
    let (width, height) = (640u32, 400u32);
    let max = fits.iter().map(|f| f.train_mse.max(f.val_mse)).fold(0.0f64, f64::max).max(1e-12) * 1.15;
    let mut buf = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("{env}: distillation fit per MAGNet"), (FONT, 18))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..fits.len() as f64, 0.0..max)
            .map_err(std::io::Error::other)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_label_formatter(&|_| String::new())
            .x_desc("one pair of bars per MAGNet (the Layer-M neuron it imitates above)")
            .y_desc("MSE")
            .label_style((FONT, 12))
            .draw()
            .map_err(std::io::Error::other)?;
        let bar = |i: usize, off: f64, v: f64, c: RGBColor| {
            Rectangle::new([(i as f64 + off, 0.0), (i as f64 + off + 0.35, v)], c.filled())
        };
        chart
            .draw_series(fits.iter().enumerate().map(|(i, f)| bar(i, 0.12, f.train_mse, RGBColor(31, 119, 180))))
            .map_err(std::io::Error::other)?
            .label("train MSE")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], RGBColor(31, 119, 180).filled()));
        chart
            .draw_series(fits.iter().enumerate().map(|(i, f)| bar(i, 0.52, f.val_mse, RGBColor(255, 127, 14))))
            .map_err(std::io::Error::other)?
            .label("validation MSE")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], RGBColor(255, 127, 14).filled()));
        chart
            .draw_series(fits.iter().enumerate().map(|(i, f)| {
                Text::new(
                    format!("neuron {} (R² {:.3})", f.neuron, f.val_r2),
                    (i as f64 + 0.12, f.train_mse.max(f.val_mse) + max * 0.06),
                    (FONT, 12),
                )
            }))
            .map_err(std::io::Error::other)?;
        chart
            .configure_series_labels()
            .label_font((FONT, 12))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(std::io::Error::other)?;
        root.present().map_err(std::io::Error::other)?;
    }
    write_rgb(path, width, height, &buf)
}
