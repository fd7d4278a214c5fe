//! One BipedalWalker step in Gymnasium's order: the motors from the action, the physics step,
//! the contacts, the lidar, the observation, the shaped reward and the end of the episode.

use super::terrain::sign;
use super::*;
use crate::envs::box2d::unwrap_angle;

impl BipedalWalker {
    /// Drive the motors with `action`, step the world, sense; returns (reward, terminated).
    pub(super) fn advance(&mut self, action: [f32; 4]) -> (f64, bool) {
        let world = self.world.as_mut().expect("reset before step");
        for (k, a) in action.iter().enumerate() {
            let top_speed = if k % 2 == 0 { SPEED_HIP } else { SPEED_KNEE };
            world.drive(
                k,
                (top_speed * sign(*a as f64)) as f32,
                (MOTORS_TORQUE * (a.abs() as f64).clamp(0.0, 1.0)) as f32,
            );
        }
        if world.step() {
            self.game_over = true;
        }
        self.angle = unwrap_angle(self.angle, world.w.bodies[world.hull].rotation().angle());
        self.frames = self.frames.wrapping_add(1);
        self.sense();
        self.reward(&action)
    }

    /// The state of a new episode (at reset, or at a set state whose hull angle is `angle`).
    pub(super) fn begin_episode(&mut self, angle: f64) {
        self.game_over = false;
        self.ground_contact = [false; 2];
        self.angle = angle;
        self.prev_shaping = None;
        self.frames = 0;
    }

    /// The lower legs' contact flags, the lidar, and the observation.
    pub(super) fn sense(&mut self) {
        let world = self.world.as_ref().expect("built");
        self.ground_contact = [world.contacts[1].flag, world.contacts[2].flag];
        let pose = world.pose();
        let pos = world.hull_origin();
        for i in 0..LIDAR_RAYS {
            let a = 1.5 * i as f64 / 10.0;
            let to = [(pos[0] as f64 + a.sin() * LIDAR_RANGE) as f32, (pos[1] as f64 - a.cos() * LIDAR_RANGE) as f32];
            self.lidar_end[i] = to;
            self.lidar_fraction[i] = world.lidar(pos, to);
        }
        let [_, _, _, vx, vy, w] = pose.hull.map(|v| v as f64);
        let j = pose.joints.map(|j| [j[0] as f64, j[1] as f64]);
        let contact = |k: usize| if self.ground_contact[k] { 1.0 } else { 0.0 };
        let state: [f64; 14] = [
            self.angle,
            2.0 * w / FPS,
            0.3 * vx * (VIEWPORT_W / SCALE) / FPS,
            0.3 * vy * (VIEWPORT_H / SCALE) / FPS,
            j[0][0],
            j[0][1] / SPEED_HIP,
            j[1][0] + 1.0,
            j[1][1] / SPEED_KNEE,
            contact(0),
            j[2][0],
            j[2][1] / SPEED_HIP,
            j[3][0] + 1.0,
            j[3][1] / SPEED_KNEE,
            contact(1),
        ];
        for (o, s) in self.obs.iter_mut().zip(state) {
            *o = s as f32;
        }
        self.obs[14..].copy_from_slice(&self.lidar_fraction);
    }

    /// Gymnasium's reward: progress `130 x / SCALE` less `5 |hull angle|` as a shaping
    /// difference, the torque cost, −100 on a fall or leaving the terrain's start; the episode
    /// also ends past the finish.
    fn reward(&mut self, action: &[f32; 4]) -> (f64, bool) {
        let x = self.world.as_ref().expect("built").hull_origin()[0] as f64;
        let shaping = 130.0 * x / SCALE - 5.0 * (self.obs[0] as f64).abs();
        let mut reward = match self.prev_shaping {
            Some(prev) => shaping - prev,
            None => 0.0,
        };
        self.prev_shaping = Some(shaping);
        for a in action {
            reward -= 0.00035 * MOTORS_TORQUE * (a.abs() as f64).clamp(0.0, 1.0);
        }
        let mut terminated = false;
        if self.game_over || x < 0.0 {
            reward = -100.0;
            terminated = true;
        }
        if x > FINISH_X {
            terminated = true;
        }
        (reward, terminated)
    }
}
