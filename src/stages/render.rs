//! The render stage: episodes drawn as Gymnasium draws them, headless, into numbered PNG frames
//! and an animated GIF, with an overlay of step, return and action.

use super::StageError;
use crate::policy::Actor;
use crate::progress::Progress;
use crate::render::episode::{render_episode, EpisodeRender, Recorder};
use std::path::{Path, PathBuf};

/// What to render, and where.
pub struct RenderOptions<'a> {
    /// Env id with options.
    pub env: &'a str,
    pub actor: Actor<'a>,
    /// Episodes one after the other; episode `e` resets with `seed + e`.
    pub episodes: usize,
    pub seed: u64,
    /// At most this many frames in all (frames are numbered across episodes).
    pub max_frames: usize,
    /// Where `frame_0000.png`, ... go.
    pub frames_dir: &'a Path,
    /// Where the GIF goes (played at the env's frame rate), if one is wanted.
    pub gif: Option<&'a Path>,
    /// Width and height in pixels.
    pub size: (u32, u32),
    /// wgpu, the CPU, or wgpu where it can (`Choice::Auto`).
    pub rasterizer: crate::render::frame::Choice,
}

/// What was rendered.
pub struct Rendered {
    /// What drew: the adapter wgpu drew with (e.g. llvmpipe), or the CPU rasterizer.
    pub adapter: String,
    pub frames: Vec<PathBuf>,
    pub gif: Option<PathBuf>,
    /// One entry per episode rendered.
    pub episodes: Vec<EpisodeRender>,
    /// Seconds spent drawing and reading back (not encoding).
    pub render_s: f64,
}

/// Render with the rasterizer `opts` name (`render::frame::open`). An env without native
/// drawing, or `Choice::Gpu` without an adapter, is `StageError::CannotRender` (before anything
/// is written).
pub fn run(opts: &RenderOptions, progress: &dyn Progress) -> Result<Rendered, StageError> {
    if opts.episodes == 0 || opts.max_frames == 0 {
        return Err(StageError::Invalid("--episodes and --frames must be at least 1".into()));
    }
    let mut env = crate::envs::make(opts.env)?;
    if !env.has_scene() {
        return Err(StageError::CannotRender(format!(
            "{} is bridged from Gymnasium and has no native drawing",
            env.spec().id
        )));
    }
    let (width, height) = opts.size;
    let mut renderer = crate::render::frame::open(opts.rasterizer, width, height)
        .map_err(|e| StageError::CannotRender(e.to_string()))?;
    let mut rec = Recorder::new(opts.frames_dir, width, height, env.render_fps(), opts.gif)?;
    let per_episode = env.spec().max_episode_steps.map_or(opts.max_frames, |m| m as usize + 1);
    progress.begin("render", Some(opts.max_frames.min(opts.episodes * per_episode) as u64), "frames");
    let mut episodes = Vec::new();
    for ep in 0..opts.episodes {
        if rec.files.len() >= opts.max_frames {
            break;
        }
        let seed = opts.seed + ep as u64;
        let r = render_episode(renderer.as_mut(), env.as_mut(), opts.actor, seed, opts.max_frames, &mut rec, |n| {
            progress.set(n as u64)
        })?;
        episodes.push(r);
    }
    progress.end();
    let frames = rec.files.clone();
    let gif = rec.finish()?;
    let render_s = episodes.iter().map(|e| e.render_s).sum();
    Ok(Rendered { adapter: renderer.name(), frames, gif, episodes, render_s })
}
