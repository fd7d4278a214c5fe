//! Pictures: env scenes rasterized headless (egui over wgpu; llvmpipe without a GPU) into PNG
//! frames and GIFs, and plots as PNG (plotters' bitmap backend, no GPU).

pub mod bars;
pub mod episode;
pub mod gpu;
pub mod heatmap;
pub mod plots;
pub mod png_file;
pub mod reach_plot;
