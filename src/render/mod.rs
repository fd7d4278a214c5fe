//! Pictures: plots as PNG (plotters' bitmap backend, no GPU). Scene rendering comes with the
//! rendering issue.

pub mod plots;
pub mod png_file;
