//! The run report: one self-contained HTML page of a pipeline run (`report.html`), its images
//! inlined. `html.rs` builds pages (escaping, tables, inlined images, listings); `slices.rs` turns a
//! grid verification report into the compact data of the page's slice viewer (`viewer.js`), which
//! shows grids of more than four dimensions two at a time, the others chosen by the reader.

pub mod html;
pub mod slices;

pub use html::Page;
pub use slices::{grid_slices, GridSlices};
