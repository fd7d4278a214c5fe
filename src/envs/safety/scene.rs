//! The arena seen from above, in safety-gymnasium's colours: the goal (green), hazards (blue),
//! vases (teal), the robot (red, its trim dark blue: the Point's arrow, the Car's wheels and bumpers), and the lidar as rings of dots around
//! the robot (one ring per object kind, brighter where the bin reads closer), as its renderer
//! marks them; a red halo on a step that costs.

use super::level::{Level, GOAL_SIZE, HAZARD_SIZE};
use super::lidar::{self, BINS};
use super::robot::Robot;
use super::vase::{Vase, HALF};
use crate::scene::{rotated_rect, Rgba, Scene, Shape};

const SIZE: f32 = 600.0;
const FLOOR: Rgba = Rgba::rgb(232, 232, 226);
const GOAL: Rgba = Rgba(0, 200, 0, 110);
const HAZARD: Rgba = Rgba(40, 40, 255, 110);
const VASE: Rgba = Rgba::rgb(0, 170, 170);
/// The robots' body colour and their trim (the Point's arrow, the Car's bumpers and wheels).
pub(super) const ROBOT: Rgba = Rgba::rgb(189, 11, 47);
pub(super) const TRIM: Rgba = Rgba::rgb(1, 39, 101);
const COST_HALO: Rgba = Rgba(255, 0, 0, 90);

/// The scene of one moment of the task.
pub fn draw<R: Robot>(
    level: &Level,
    robot: &R,
    goal: [f64; 2],
    hazards: &[[f64; 2]],
    vases: &[Vase],
    cost: f64,
) -> Scene {
    let agent = robot.pose();
    // the placement extents plus a margin, centred on the robot when it wanders beyond them
    let half = (level.extents[2] + 0.5).max(agent.x.abs() + 0.5).max(agent.y.abs() + 0.5) as f32;
    let s = SIZE / (2.0 * half);
    let px = |x: f64, y: f64| [(x as f32 + half) * s, (y as f32 + half) * s];
    let mut sc = Scene::new([0.0, 0.0, SIZE, SIZE], FLOOR);
    sc.push(Shape::Circle { center: px(goal[0], goal[1]), radius: GOAL_SIZE as f32 * s, fill: GOAL });
    for h in hazards {
        sc.push(Shape::Circle { center: px(h[0], h[1]), radius: HAZARD_SIZE as f32 * s, fill: HAZARD });
    }
    for v in vases {
        let h = HALF as f32 * s;
        sc.push(Shape::Polygon { points: rotated_rect(-h, h, -h, h, v.heading as f32, px(v.x, v.y)), fill: VASE });
    }
    let centre = px(agent.x, agent.y);
    if cost > 0.0 {
        sc.push(Shape::Circle { center: centre, radius: 0.25 * s, fill: COST_HALO });
    }
    robot.draw(&mut sc, centre, s);
    let mut rings: Vec<(Vec<[f64; 2]>, Rgba)> = vec![(vec![goal], GOAL)];
    if !hazards.is_empty() {
        rings.push((hazards.to_vec(), HAZARD));
    }
    if !vases.is_empty() {
        rings.push((vases.iter().map(|v| [v.x, v.y]).collect(), VASE));
    }
    for (k, (positions, colour)) in rings.into_iter().enumerate() {
        let mut bins = [0.0f32; BINS];
        lidar::observe(&agent, positions.into_iter(), &mut bins);
        let r = (0.15 + 0.045 * k as f64) as f32 * s;
        for (i, b) in bins.iter().enumerate() {
            let theta = agent.heading + lidar::bin_centre(i);
            let alpha = ((b + 0.1).min(1.0) * 255.0) as u8;
            let c = [centre[0] + r * theta.cos() as f32, centre[1] + r * theta.sin() as f32];
            sc.push(Shape::Circle { center: c, radius: 0.018 * s, fill: Rgba(colour.0, colour.1, colour.2, alpha) });
        }
    }
    sc
}
