//! `magnets render <ENV>`: episodes drawn headless into PNG frames and a GIF (the render stage).

use super::progress::Bars;
use anyhow::Result;
use magnets::policy::{Actor, PolicyFile};
use magnets::render::frame::Choice;
use magnets::stages::render::{self, RenderOptions};
use std::path::PathBuf;

/// Render episodes headless to PNG frames (DIR/frame_0000.png, ...) and DIR/episode.gif.
#[derive(clap::Args)]
pub struct Args {
    /// Env id or alias.
    env: String,
    /// Who acts: a policy JSON file, `random`, or `heuristic` (a simple hand-written controller).
    #[arg(long, default_value = "heuristic")]
    policy: String,
    /// Episodes, one after the other (frames are numbered across them).
    #[arg(long, default_value_t = 1)]
    episodes: usize,
    /// At most this many frames in all.
    #[arg(long, default_value_t = 1000)]
    frames: usize,
    /// Output directory.
    #[arg(long, default_value = "frames")]
    out: PathBuf,
    /// Also write DIR/episode.gif (at the env's Gymnasium frame rate).
    #[arg(long)]
    gif: bool,
    /// Episode e starts from reset(seed + e).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Frame width and height in pixels.
    #[arg(long, default_value_t = 600)]
    width: u32,
    #[arg(long, default_value_t = 400)]
    height: u32,
    /// Who draws: `gpu` (egui over wgpu; Mesa's llvmpipe without a GPU), `cpu` (tiny-skia), or
    /// `auto`: wgpu where it finds an adapter, else the CPU.
    #[arg(long, value_enum, default_value = "auto")]
    rasterizer: Rasterizer,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Rasterizer {
    Auto,
    Gpu,
    Cpu,
}

impl From<Rasterizer> for Choice {
    fn from(r: Rasterizer) -> Choice {
        match r {
            Rasterizer::Auto => Choice::Auto,
            Rasterizer::Gpu => Choice::Gpu,
            Rasterizer::Cpu => Choice::Cpu,
        }
    }
}

/// Render, then say where the frames are.
pub fn run(args: Args) -> Result<()> {
    let file;
    let actor = match args.policy.as_str() {
        "heuristic" => Actor::Heuristic,
        "random" => Actor::Random,
        path => {
            file = PolicyFile::load_for(path.as_ref(), &args.env)?.0;
            Actor::Policy(&file)
        }
    };
    let gif = args.out.join("episode.gif");
    let opts = RenderOptions {
        env: &args.env,
        actor,
        episodes: args.episodes,
        seed: args.seed,
        max_frames: args.frames,
        frames_dir: &args.out,
        gif: args.gif.then_some(gif.as_path()),
        size: (args.width, args.height),
        rasterizer: args.rasterizer.into(),
    };
    let r = render::run(&opts, &Bars::new())?;
    let id = magnets::envs::make(&args.env)?.spec().id.clone();
    let n = r.frames.len();
    println!(
        "{id} on {}: {n} frames of {}x{}, {:.1} ms per frame to render and read back",
        r.adapter,
        args.width,
        args.height,
        1e3 * r.render_s / n as f64
    );
    for (ep, e) in r.episodes.iter().enumerate() {
        println!("episode {ep}: {} steps, return {:.2}, {} frames", e.steps, e.episode_return, e.frames);
    }
    println!("frames: {}/frame_0000.png .. frame_{:04}.png", args.out.display(), n - 1);
    if let Some(g) = r.gif {
        println!("gif: {}", g.display());
    }
    Ok(())
}
