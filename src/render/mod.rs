//! Pictures: env scenes rasterized headless (egui over wgpu, llvmpipe without a GPU; or
//! tiny-skia on the CPU) into PNG frames and GIFs, and plots as PNG (plotters' bitmap backend).

pub mod bars;
pub mod cpu;
pub mod episode;
pub mod frame;
pub mod gpu;
pub mod heatmap;
pub mod plots;
pub mod png_file;
pub mod reach_plot;
