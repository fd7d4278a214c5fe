//! What both rasterizers share: the RGBA image they return, why they cannot draw, and the
//! `Rasterizer` trait the episode recorder and the Python envs draw through.

use crate::scene::Scene;

/// An 8-bit sRGB RGBA image, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct RgbaImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
}

impl RgbaImage {
    /// The pixel at column `x`, row `y` (from the top).
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = 4 * (y as usize * self.width as usize + x as usize);
        [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2], self.pixels[i + 3]]
    }
}

/// Why rendering is not possible here.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(
        "no graphics adapter ({0}); rendering needs a GPU or Mesa's software renderer: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri"
    )]
    NoAdapter(String),
    #[error("graphics device: {0}")]
    Device(String),
    #[error("image size {0}x{1}: width and height must be between 16 and 4096")]
    Size(u32, u32),
}

/// The image sizes either rasterizer draws.
pub fn check_size(width: u32, height: u32) -> Result<(), RenderError> {
    if (16..=4096).contains(&width) && (16..=4096).contains(&height) {
        Ok(())
    } else {
        Err(RenderError::Size(width, height))
    }
}

/// Something that paints a `Scene` into an image of a fixed size.
pub trait Rasterizer {
    /// Image width and height.
    fn size(&self) -> (u32, u32);
    /// Paint `scene` and return the frame.
    fn render(&mut self, scene: &Scene) -> Result<RgbaImage, RenderError>;
    /// What draws, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) (Gl)" or "CPU (tiny-skia)".
    fn name(&self) -> String;
}

/// Which rasterizer draws.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Choice {
    /// wgpu where it finds an adapter, else the CPU.
    #[default]
    Auto,
    /// wgpu only: no adapter is an error.
    Gpu,
    /// tiny-skia on the CPU.
    Cpu,
}

/// The rasterizer `choice` names, of `width` x `height` images. Under `Auto` the CPU one
/// says in its name why wgpu did not draw.
pub fn open(choice: Choice, width: u32, height: u32) -> Result<Box<dyn Rasterizer>, RenderError> {
    if choice == Choice::Cpu {
        return Ok(Box::new(super::cpu::CpuRenderer::new(width, height)?));
    }
    match super::gpu::Renderer::new(width, height) {
        Ok(r) => Ok(Box::new(r)),
        Err(RenderError::NoAdapter(why)) if choice == Choice::Auto => {
            let mut cpu = super::cpu::CpuRenderer::new(width, height)?;
            cpu.note = Some(format!("wgpu found no adapter: {why}"));
            Ok(Box::new(cpu))
        }
        Err(e) => Err(e),
    }
}
