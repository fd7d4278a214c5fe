//! What a Goal task needs of its robot: where it is, how a control moves it, what its sensors
//! read, how it touches vases and how it is drawn. The Point (`point.rs`) and the Car
//! (`car.rs`) implement it; `Goal<R, LEVEL>` is the task around either.

use crate::scene::Scene;

/// A robot's planar pose: origin and heading (the yaw of its body x axis, as MuJoCo's `xmat`
/// and the lidar use it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
}

impl Pose {
    /// A world vector in the body frame.
    pub fn to_body(&self, wx: f64, wy: f64) -> [f64; 2] {
        let (s, c) = self.heading.sin_cos();
        [c * wx + s * wy, -s * wx + c * wy]
    }

    /// A body-frame point in world coordinates.
    pub fn to_world(&self, bx: f64, by: f64) -> [f64; 2] {
        let (s, c) = self.heading.sin_cos();
        [self.x + c * bx - s * by, self.y + s * bx + c * by]
    }
}

/// A robot of the Goal tasks.
pub trait Robot: Clone + std::fmt::Debug + Default + Send + Sync + 'static {
    /// Its name in the task id (`Safety{NAME}Goal1-v0`).
    const NAME: &'static str;
    /// Its sensor values, ahead of the lidar in the observation.
    const SENSOR_NAMES: &'static [&'static str];
    /// The length of its block of the env's state.
    const STATE_DIM: usize;
    /// MuJoCo's timestep of its model and the physics substeps per env step.
    const TIMESTEP: f64;
    const SUBSTEPS: usize;
    /// The state layouts of the Goal task's levels 0, 1, 2 (`Dynamics::STATE_LAYOUT` is a literal).
    const GOAL_STATE_LAYOUTS: [&'static str; 3];

    /// At rest at `(x, y)` facing `heading`.
    fn at(x: f64, y: f64, heading: f64) -> Self;
    fn pose(&self) -> Pose;
    /// Take the env step's action (clipped to [-1, 1] by the caller) as its controls.
    fn set_controls(&mut self, action: [f64; 2]);
    /// One physics substep of `TIMESTEP` under the controls.
    fn substep(&mut self);
    /// Its sensor readings (`SENSOR_NAMES.len()` values).
    fn sensors(&self, out: &mut [f32]);
    /// Its state block (`STATE_DIM` values) appended to `out`, and the robot it describes.
    fn write_state(&self, out: &mut Vec<f64>);
    fn from_state(s: &[f64]) -> Self;
    /// The discs (world centre, radius) with which it touches vases.
    fn discs(&self) -> [([f64; 2], f64); 2];
    /// The world velocity of its body at the world point `p`.
    fn velocity_at(&self, p: [f64; 2]) -> [f64; 2];
    /// Draw it at pixel `centre` with `scale` pixels per metre.
    fn draw(&self, scene: &mut Scene, centre: [f32; 2], scale: f32);
    /// The scripted goal seeker: an action from the goal lidar's bins.
    fn seek(goal_lidar: &[f32], out: &mut [f32]);
}
