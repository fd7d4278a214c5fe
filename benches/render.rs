//! Frames per second of the two headless rasterizers: one 600x400 CartPole frame (with the
//! overlay's text) painted by egui into the offscreen wgpu texture and read back (the device is
//! made once, outside the timing), painted by tiny-skia on the CPU, and each also encoded as
//! PNG. Without a graphics adapter the wgpu half says so and measures nothing.
//!
//! cargo bench --bench render

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use magnets::envs::{self, Env};
use magnets::render::cpu::CpuRenderer;
use magnets::render::frame::Rasterizer;
use magnets::render::gpu::Renderer;

fn frames(c: &mut Criterion) {
    let mut all: Vec<(&str, Box<dyn Rasterizer>)> = vec![("cpu", Box::new(CpuRenderer::new(600, 400).expect("cpu")))];
    match Renderer::new(600, 400) {
        Ok(r) => all.push(("wgpu", Box::new(r))),
        Err(e) => eprintln!("wgpu half of the render bench skipped: {e}"),
    }
    let mut env = envs::make("cartpole").expect("cartpole");
    env.reset(Some(0));
    let mut obs = vec![0.0; 4];
    env.set_state_into(&[0.5, 0.0, 0.2, 0.0], &mut obs).expect("state");
    let mut scene = env.scene();
    scene.overlay(&["step 0".into(), "return 0.00".into(), "action 1".into()]);
    let mut g = c.benchmark_group("render_600x400");
    g.throughput(Throughput::Elements(1));
    for (tag, r) in all.iter_mut() {
        eprintln!("{tag}: {}", r.name());
        g.bench_function(format!("{tag}/render+readback"), |b| b.iter(|| r.render(&scene).expect("frame")));
        g.bench_function(format!("{tag}/render+readback+png"), |b| {
            b.iter(|| {
                let img = r.render(&scene).expect("frame");
                magnets::render::png_file::encode_rgba(img.width, img.height, &img.pixels)
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots().sample_size(30).measurement_time(std::time::Duration::from_secs(3)).warm_up_time(std::time::Duration::from_millis(500));
    targets = frames
}
criterion_main!(benches);
