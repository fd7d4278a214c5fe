//! The headless renderer: an egui painter drawing a `Scene` into an offscreen wgpu texture,
//! read back as RGBA. The device, the egui context and the target are made once and reused for
//! every frame. Without a GPU, wgpu finds Mesa's llvmpipe through EGL (GL backend).

use super::frame::{check_size, Rasterizer, RenderError, RgbaImage};
use crate::scene::{Rgba, Scene, Shape};
use egui::{epaint, Color32, Pos2};

/// Owns the wgpu device, the egui context and renderer, and the offscreen target.
pub struct Renderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    ctx: egui::Context,
    egui: egui_wgpu::Renderer,
    width: u32,
    height: u32,
    target: wgpu::Texture,
    target_view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row: u32,
    /// What wgpu found, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) (Gl)".
    pub adapter: String,
}

const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

fn color(c: Rgba) -> Color32 {
    Color32::from_rgba_unmultiplied(c.0, c.1, c.2, c.3)
}

impl Renderer {
    /// A renderer of `width` x `height` images on the first adapter wgpu finds (GL or Vulkan,
    /// or the backends named by `WGPU_BACKEND`).
    pub fn new(width: u32, height: u32) -> Result<Self, RenderError> {
        check_size(width, height)?;
        // WGPU_BACKEND (e.g. `gl`, `vulkan`) narrows the choice, as in every wgpu program
        let backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::GL | wgpu::Backends::VULKAN);
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends,
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions::default()))
            .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("magnets render"),
            required_limits: wgpu::Limits::downlevel_webgl2_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        let target = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("frame"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let target_view = target.create_view(&wgpu::TextureViewDescriptor::default());
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded_row = (4 * width).div_ceil(align) * align;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: (padded_row * height) as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let egui = egui_wgpu::Renderer::new(&device, FORMAT, egui_wgpu::RendererOptions::default());
        Ok(Renderer {
            device,
            queue,
            ctx: egui::Context::default(),
            egui,
            width,
            height,
            target,
            target_view,
            readback,
            padded_row,
            adapter: format!("{} ({:?})", info.name, info.backend),
        })
    }

    /// The scene's shapes as egui paints them, in pixels.
    fn paint(&self, scene: &Scene) -> egui::FullOutput {
        let (w, h) = (self.width, self.height);
        let raw = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(Pos2::ZERO, egui::vec2(w as f32, h as f32))),
            ..Default::default()
        };
        let px = |p: [f32; 2]| {
            let q = scene.to_pixels(p, w, h);
            Pos2::new(q[0], q[1])
        };
        let scale = scene.scale(w, h);
        self.ctx.run_pass(raw, |ctx| {
            let painter = ctx.layer_painter(egui::LayerId::background());
            for s in &scene.shapes {
                match s {
                    Shape::Polygon { points, fill } => {
                        painter.add(epaint::Shape::convex_polygon(
                            points.iter().map(|p| px(*p)).collect(),
                            color(*fill),
                            epaint::Stroke::NONE,
                        ));
                    }
                    Shape::Line { points, width, color: c } => {
                        painter.add(epaint::Shape::line(
                            points.iter().map(|p| px(*p)).collect(),
                            epaint::Stroke::new(width * scale, color(*c)),
                        ));
                    }
                    Shape::Circle { center, radius, fill } => {
                        painter.circle_filled(px(*center), radius * scale, color(*fill));
                    }
                    Shape::Text { pos, text, size, color: c } => {
                        let p = px(*pos) + egui::vec2(6.0, 4.0);
                        painter.text(p, egui::Align2::LEFT_TOP, text, egui::FontId::monospace(*size), color(*c));
                    }
                }
            }
        })
    }

    /// Clear the target to `bg` and draw the tessellated primitives.
    fn draw_pass(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        bg: Rgba,
        prims: &[egui::ClippedPrimitive],
        screen: &egui_wgpu::ScreenDescriptor,
    ) {
        let srgb_to_linear = |c: u8| {
            let c = c as f64 / 255.0;
            if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        let clear = wgpu::Color {
            r: srgb_to_linear(bg.0),
            g: srgb_to_linear(bg.1),
            b: srgb_to_linear(bg.2),
            a: bg.3 as f64 / 255.0,
        };
        let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &self.target_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(clear), store: wgpu::StoreOp::Store },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let mut pass = pass.forget_lifetime();
        self.egui.render(&mut pass, prims, screen);
    }

    /// Copy the target into the readback buffer (rows padded to wgpu's alignment).
    fn copy_to_readback(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.target,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d { width: self.width, height: self.height, depth_or_array_layers: 1 },
        );
    }

    /// Wait for the frame and read it out of the readback buffer.
    fn read_back(&self) -> Result<RgbaImage, RenderError> {
        let (w, h) = (self.width, self.height);
        let slice = self.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::Wait { submission_index: None, timeout: None })
            .map_err(|e| RenderError::Device(e.to_string()))?;
        rx.recv().map_err(|e| RenderError::Device(e.to_string()))?.map_err(|e| RenderError::Device(e.to_string()))?;
        let mut pixels = Vec::with_capacity((4 * w * h) as usize);
        {
            let data = slice.get_mapped_range().map_err(|e| RenderError::Device(e.to_string()))?;
            for row in data.chunks(self.padded_row as usize).take(h as usize) {
                pixels.extend_from_slice(&row[..4 * w as usize]);
            }
        }
        self.readback.unmap();
        Ok(RgbaImage { width: w, height: h, pixels })
    }
}

impl Rasterizer for Renderer {
    fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    fn render(&mut self, scene: &Scene) -> Result<RgbaImage, RenderError> {
        let output = self.paint(scene);
        let prims = self.ctx.tessellate(output.shapes, output.pixels_per_point);
        for (id, deltas) in &output.textures_delta.set {
            for delta in deltas {
                self.egui.update_texture(&self.device, &self.queue, *id, delta);
            }
        }
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [self.width, self.height],
            pixels_per_point: output.pixels_per_point,
        };
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        let extra = self.egui.update_buffers(&self.device, &self.queue, &mut encoder, &prims, &screen);
        self.draw_pass(&mut encoder, scene.background, &prims, &screen);
        self.copy_to_readback(&mut encoder);
        self.queue.submit(extra.into_iter().chain(std::iter::once(encoder.finish())));
        for id in &output.textures_delta.free {
            self.egui.free_texture(id);
        }
        self.read_back()
    }

    fn name(&self) -> String {
        self.adapter.clone()
    }
}
