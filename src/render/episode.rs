//! One episode as pictures: each step's scene with an overlay (step, return, action),
//! rendered, written as `frame_0000.png`, ... and appended to an animated GIF.

use super::frame::{Rasterizer, RenderError, RgbaImage};
use crate::envs::{Action, Env, EnvError};
use crate::policy::Actor;
use std::path::{Path, PathBuf};

/// What can go wrong while rendering an episode.
#[derive(Debug, thiserror::Error)]
pub enum EpisodeError {
    #[error(transparent)]
    Render(#[from] RenderError),
    #[error(transparent)]
    Env(#[from] EnvError),
    #[error("{path}: {cause}")]
    Io { path: String, cause: std::io::Error },
    #[error("{path}: GIF: {cause}")]
    Gif { path: String, cause: String },
}

/// What was rendered.
#[derive(Clone, Debug, serde::Serialize)]
pub struct EpisodeRender {
    pub frames: usize,
    pub steps: usize,
    pub episode_return: f64,
    /// Seconds spent rendering and reading back (not encoding).
    pub render_s: f64,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> EpisodeError + '_ {
    move |cause| EpisodeError::Io { path: path.display().to_string(), cause }
}

fn describe_action(a: Action<'_>) -> String {
    match a {
        Action::Discrete(a) => a.to_string(),
        Action::Continuous(v) => format!("{:?}", v.iter().map(|x| (x * 1000.0).round() / 1000.0).collect::<Vec<_>>()),
    }
}

/// Writes frames as `dir/frame_0000.png`, `frame_0001.png`, ... (numbered across episodes) and,
/// if asked, appends them to an animated GIF (written beside it, renamed by `finish`).
pub struct Recorder {
    dir: PathBuf,
    /// The GIF's encoder and its final path (written to `<path>.partial` until `finish`).
    gif: Option<(gif::Encoder<std::io::BufWriter<std::fs::File>>, PathBuf)>,
    delay_cs: u16,
    pub files: Vec<PathBuf>,
}

impl Recorder {
    /// A recorder of `width` x `height` frames into `dir`, and into the GIF at `gif` (played at
    /// `fps`) if given.
    pub fn new(dir: &Path, width: u32, height: u32, fps: u32, gif: Option<&Path>) -> Result<Self, EpisodeError> {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let gif = match gif {
            Some(path) => {
                let tmp = partial(path);
                let f = std::fs::File::create(&tmp).map_err(io(&tmp))?;
                let mut e = gif::Encoder::new(std::io::BufWriter::new(f), width as u16, height as u16, &[])
                    .map_err(|e| gif_err(path, e))?;
                e.set_repeat(gif::Repeat::Infinite).map_err(|e| gif_err(path, e))?;
                Some((e, path.to_path_buf()))
            }
            None => None,
        };
        Ok(Recorder {
            dir: dir.to_path_buf(),
            gif,
            delay_cs: (100.0 / fps.max(1) as f64).round() as u16,
            files: Vec::new(),
        })
    }

    /// Write one frame.
    pub fn push(&mut self, img: &RgbaImage) -> Result<(), EpisodeError> {
        let path = self.dir.join(format!("frame_{:04}.png", self.files.len()));
        super::png_file::write_rgba(&path, img.width, img.height, &img.pixels).map_err(io(&path))?;
        self.files.push(path);
        if let Some((e, gif_path)) = self.gif.as_mut() {
            let mut px = img.pixels.clone();
            let mut f = gif::Frame::from_rgba_speed(img.width as u16, img.height as u16, &mut px, 30);
            f.delay = self.delay_cs;
            e.write_frame(&f).map_err(|e| gif_err(gif_path, e))?;
        }
        Ok(())
    }

    /// Close the GIF; returns its path.
    pub fn finish(self) -> Result<Option<PathBuf>, EpisodeError> {
        let Some((e, path)) = self.gif else { return Ok(None) };
        let tmp = partial(&path);
        let mut bw = e.into_inner().map_err(|e| gif_err(&path, e))?;
        std::io::Write::flush(&mut bw).map_err(io(&tmp))?;
        drop(bw);
        std::fs::rename(&tmp, &path).map_err(io(&path))?;
        Ok(Some(path))
    }
}

fn partial(path: &Path) -> PathBuf {
    let mut p = path.as_os_str().to_owned();
    p.push(".partial");
    PathBuf::from(p)
}

fn gif_err(path: &Path, e: impl std::fmt::Display) -> EpisodeError {
    EpisodeError::Gif { path: path.display().to_string(), cause: e.to_string() }
}

/// Render one episode of `actor` from `reset(seed)` into `rec`, until it ends or `rec` holds
/// `max_frames` frames (the first frame is the reset state, each later one follows a step).
pub fn render_episode(
    renderer: &mut dyn Rasterizer,
    env: &mut dyn Env,
    actor: Actor,
    seed: u64,
    max_frames: usize,
    rec: &mut Recorder,
    mut progress: impl FnMut(usize),
) -> Result<EpisodeRender, EpisodeError> {
    let mut act = actor.for_episode(seed, env.spec().action_space.num_outputs());
    let mut obs = env.reset(Some(seed));
    let (mut ret, mut steps, mut last_action) = (0.0, 0usize, String::from("-"));
    let (first, mut render_s, mut done) = (rec.files.len(), 0.0, false);
    while rec.files.len() < max_frames {
        let mut scene = env.scene();
        scene.overlay(&[format!("step {steps}"), format!("return {ret:.2}"), format!("action {last_action}")]);
        let t = std::time::Instant::now();
        let img = renderer.render(&scene)?;
        render_s += t.elapsed().as_secs_f64();
        rec.push(&img)?;
        progress(rec.files.len());
        if done || rec.files.len() >= max_frames {
            break;
        }
        let action = act.act(&*env, &obs)?;
        last_action = describe_action(action);
        let step = env.step(action)?;
        obs = step.obs;
        ret += step.reward;
        steps += 1;
        done = step.terminated || step.truncated;
    }
    Ok(EpisodeRender { frames: rec.files.len() - first, steps, episode_return: ret, render_s })
}
