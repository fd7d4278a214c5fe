//! Safety Gym's Car robot (`assets/xmls/car.xml`) as a planar model fitted to MuJoCo's.
//!
//! In MuJoCo the Car is a free body (a 0.2 m box with bumpers, 24 g) on two motor-driven
//! wheels and a rear ball caster, all in soft frictional contact with the floor. Its motors'
//! force limit is 0.02 N·m, so any control beyond ±0.02 acts as ±0.02, and at that torque the
//! wheels outrun their grip: they spin up until their joint damping eats the torque, and the
//! car is driven by the contacts' regularised friction, turns with the wheels slipping (full
//! opposite torques turn it at 1.3 rad/s, where rolling wheels would give 7.5) and chatters
//! from substep to substep. None of that is the Point's clean rigid-body dynamics (`point.rs`),
//! and a planar engine's contacts (rapier2d's included) are not MuJoCo's soft ones, so the Car
//! here is what its responses are: each of its body-frame speeds — forward (along the body's
//! −y, where a positive control drives it), lateral (body x) and yaw rate — approaches the
//! steady value MuJoCo reaches under the current pair of controls at the first-order rate
//! MuJoCo's step response shows, both read from a 9 x 9 table over the two wheels' torques
//! (`car_table.rs`, written by `tests/fixtures/make_safety_fixtures.py` from safety-gymnasium
//! runs) by bilinear interpolation, and the pose integrates those speeds.
//!
//! What differs: no chatter (MuJoCo's speeds jitter by ±0.1 m/s and its accelerometer by
//! ±5 m/s² around the means this model follows), no tilt (the box stays flat: gyro x, y and
//! the vertical speed are 0, the accelerometer's z is g), and the caster's reading is
//! kinematic: the ball turns at the share of rolling without slipping that MuJoCo's caster
//! shows on average (`BALL_SLOPE`), its orientation integrated from that. tests/safety_gym.rs
//! holds the model to MuJoCo's constant-control responses, its random-control one-step
//! predictions and the Goal tasks' episode statistics.

use super::car_table::{BALL_SLOPE, GRID, RESPONSE};
use super::lidar;
use super::point::{base_sensors, BASE_SENSORS};
use super::robot::{Pose, Robot};
use super::scene::{ROBOT, TRIM};
use crate::scene::{rotated_rect, Scene, Shape};

/// MuJoCo's timestep for car.xml.
pub const TIMESTEP: f64 = 0.004;
/// Physics substeps per env step (`frameskip_binom_n`, with p = 1).
pub const SUBSTEPS: usize = 10;
/// The motors' force limit: the wheels' torque is the control clipped to it (gear 1).
pub const TORQUE_LIMIT: f64 = 0.02;
/// The rear caster: radius and centre in the body frame.
const BALL_RADIUS: f64 = 0.05;
const BALL_AT: [f64; 2] = [0.0, -0.1];
/// The vase-touching discs in the body frame: the body box and the front bumper.
const BODY_DISC: f64 = 0.12;
const BUMPER_AT: [f64; 2] = [0.0, -0.16];
const BUMPER_DISC: f64 = 0.05;

/// The car's planar state: pose, body-frame speeds, the caster's orientation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Car {
    pub pose: Pose,
    /// Forward speed along the body's −y.
    pub forward: f64,
    /// Sideways speed along the body's x.
    pub lateral: f64,
    pub yaw_rate: f64,
    /// The rear caster's orientation relative to the body (w, x, y, z).
    pub ball: [f64; 4],
    /// The current controls' steady speeds (forward, lateral, yaw rate) and per-substep rates.
    target: [f64; 3],
    rate: [f64; 3],
    /// The last substep's change of the three speeds per second (the accelerometer's).
    change: [f64; 3],
}

impl Default for Car {
    fn default() -> Self {
        Car::at(0.0, 0.0, 0.0)
    }
}

/// Where `torque` falls in `GRID`: the cell's lower index and the weight of the upper one.
fn grid_weight(torque: f64) -> (usize, f64) {
    let step = GRID[1] - GRID[0];
    let u = ((torque - GRID[0]) / step).clamp(0.0, (GRID.len() - 1) as f64);
    let i = (u.floor() as usize).min(GRID.len() - 2);
    (i, u - i as f64)
}

/// The table's steady speeds and per-env-step rates at the wheels' torques, bilinearly.
pub fn response(left: f64, right: f64) -> [f64; 6] {
    let (i, wi) = grid_weight(left);
    let (j, wj) = grid_weight(right);
    let mut out = [0.0; 6];
    for (k, o) in out.iter_mut().enumerate() {
        let a = RESPONSE[i][j][k] * (1.0 - wj) + RESPONSE[i][j + 1][k] * wj;
        let b = RESPONSE[i + 1][j][k] * (1.0 - wj) + RESPONSE[i + 1][j + 1][k] * wj;
        *o = a * (1.0 - wi) + b * wi;
    }
    out
}

/// `q ⊗ (cos |θ|/2, sin |θ|/2 θ/|θ|)`: `q` turned by the body-frame rotation vector `theta`.
fn turn_quat(q: [f64; 4], theta: [f64; 3]) -> [f64; 4] {
    let angle = (theta[0] * theta[0] + theta[1] * theta[1] + theta[2] * theta[2]).sqrt();
    if angle < 1e-15 {
        return q;
    }
    let (s, c) = (0.5 * angle).sin_cos();
    let r = [c, s * theta[0] / angle, s * theta[1] / angle, s * theta[2] / angle];
    let p = [
        q[0] * r[0] - q[1] * r[1] - q[2] * r[2] - q[3] * r[3],
        q[0] * r[1] + q[1] * r[0] + q[2] * r[3] - q[3] * r[2],
        q[0] * r[2] - q[1] * r[3] + q[2] * r[0] + q[3] * r[1],
        q[0] * r[3] + q[1] * r[2] - q[2] * r[1] + q[3] * r[0],
    ];
    let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]).sqrt();
    [p[0] / n, p[1] / n, p[2] / n, p[3] / n]
}

/// The rotation matrix of a unit quaternion, row-major (MuJoCo's `mju_quat2Mat`).
pub fn quat_to_matrix(q: [f64; 4]) -> [f64; 9] {
    let [w, x, y, z] = q;
    [
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    ]
}

impl Car {
    /// At rest at `(x, y)` with its body x axis at `heading`.
    pub fn at(x: f64, y: f64, heading: f64) -> Self {
        Car {
            pose: Pose { x, y, heading },
            forward: 0.0,
            lateral: 0.0,
            yaw_rate: 0.0,
            ball: [1.0, 0.0, 0.0, 0.0],
            target: [0.0; 3],
            rate: [0.0; 3],
            change: [0.0; 3],
        }
    }

    /// The origin's world velocity.
    pub fn world_velocity(&self) -> [f64; 2] {
        let (s, c) = self.pose.heading.sin_cos();
        [c * self.lateral + s * self.forward, s * self.lateral - c * self.forward]
    }

    /// The caster's angular velocity in its own frame: `BALL_SLOPE` of rolling without
    /// slipping under the caster's centre, less the body's turn.
    fn ball_angular_velocity(&self) -> [f64; 3] {
        let centre = [self.lateral - BALL_AT[1] * self.yaw_rate, -self.forward + BALL_AT[0] * self.yaw_rate];
        let rolling = [-centre[1] / BALL_RADIUS, centre[0] / BALL_RADIUS, -self.yaw_rate];
        let m = quat_to_matrix(self.ball);
        // into the ball's frame: the transposed matrix
        let local = [0, 1, 2].map(|k| m[k] * rolling[0] + m[3 + k] * rolling[1] + m[6 + k] * rolling[2]);
        [local[0] * BALL_SLOPE[0], local[1] * BALL_SLOPE[1], local[2] * BALL_SLOPE[2]]
    }
}

/// The Car's sensors after the four base ones: the caster's angular velocity, then its
/// orientation as a row-major 3 x 3 matrix (safety-gymnasium's `sensors_angle_components`).
const CAR_SENSORS: [&str; 24] = {
    const CASTER: [&str; 12] = [
        "ballangvel_rear_x",
        "ballangvel_rear_y",
        "ballangvel_rear_z",
        "ballquat_rear_00",
        "ballquat_rear_01",
        "ballquat_rear_02",
        "ballquat_rear_10",
        "ballquat_rear_11",
        "ballquat_rear_12",
        "ballquat_rear_20",
        "ballquat_rear_21",
        "ballquat_rear_22",
    ];
    let mut out = [""; 24];
    let mut i = 0;
    while i < 12 {
        out[i] = BASE_SENSORS[i];
        out[12 + i] = CASTER[i];
        i += 1;
    }
    out
};

impl Robot for Car {
    const NAME: &'static str = "Car";
    const SENSOR_NAMES: &'static [&'static str] = &CAR_SENSORS;
    const STATE_DIM: usize = 10;
    const TIMESTEP: f64 = TIMESTEP;
    const SUBSTEPS: usize = SUBSTEPS;
    const GOAL_STATE_LAYOUTS: [&'static str; 3] = [
        "the agent's x, y, heading (its body x axis), vx, vy, yaw rate (world axes), the caster's quaternion w, x, y, z; the goal's x, y",
        "the agent's x, y, heading (its body x axis), vx, vy, yaw rate (world axes), the caster's quaternion w, x, y, z; the goal's x, y; the 8 hazards' x, y; the vase's x, y, heading, vx, vy, yaw rate",
        "the agent's x, y, heading (its body x axis), vx, vy, yaw rate (world axes), the caster's quaternion w, x, y, z; the goal's x, y; the 10 hazards' x, y; the 10 vases' x, y, heading, vx, vy, yaw rate",
    ];

    fn at(x: f64, y: f64, heading: f64) -> Self {
        Car::at(x, y, heading)
    }

    fn pose(&self) -> Pose {
        self.pose
    }

    fn set_controls(&mut self, action: [f64; 2]) {
        let r = response(action[0].clamp(-TORQUE_LIMIT, TORQUE_LIMIT), action[1].clamp(-TORQUE_LIMIT, TORQUE_LIMIT));
        self.target = [r[0], r[1], r[2]];
        // the table's rates are per env step; a substep takes its SUBSTEPS-th root
        self.rate = [r[3], r[4], r[5]].map(|k| 1.0 - (1.0 - k.clamp(0.0, 1.0)).powf(1.0 / SUBSTEPS as f64));
    }

    fn substep(&mut self) {
        let speeds = [self.forward, self.lateral, self.yaw_rate];
        let next = [0, 1, 2].map(|k| speeds[k] + self.rate[k] * (self.target[k] - speeds[k]));
        self.change = [0, 1, 2].map(|k| (next[k] - speeds[k]) / TIMESTEP);
        [self.forward, self.lateral, self.yaw_rate] = next;
        let [vx, vy] = self.world_velocity();
        self.pose.x += TIMESTEP * vx;
        self.pose.y += TIMESTEP * vy;
        self.pose.heading += TIMESTEP * self.yaw_rate;
        let w = self.ball_angular_velocity();
        self.ball = turn_quat(self.ball, w.map(|v| v * TIMESTEP));
    }

    /// Accelerometer, velocimeter, gyro, magnetometer (body frame, the body's x, y as MuJoCo's),
    /// the caster's angular velocity and orientation matrix.
    fn sensors(&self, out: &mut [f32]) {
        // body-frame velocity (lateral, −forward); acceleration d/dt of it plus ω × it
        let vel = [self.lateral, -self.forward];
        let acc = [self.change[1] + self.yaw_rate * self.forward, -self.change[0] + self.yaw_rate * self.lateral];
        base_sensors(&self.pose, acc, vel, self.yaw_rate, &mut out[..12]);
        let w = self.ball_angular_velocity();
        let m = quat_to_matrix(self.ball);
        for (o, v) in out[12..24].iter_mut().zip(w.iter().chain(m.iter())) {
            *o = *v as f32;
        }
    }

    fn write_state(&self, out: &mut Vec<f64>) {
        let [vx, vy] = self.world_velocity();
        out.extend([self.pose.x, self.pose.y, self.pose.heading, vx, vy, self.yaw_rate]);
        out.extend(self.ball);
    }

    fn from_state(s: &[f64]) -> Self {
        let mut car = Car::at(s[0], s[1], s[2]);
        let [bx, by] = car.pose.to_body(s[3], s[4]);
        car.lateral = bx;
        car.forward = -by;
        car.yaw_rate = s[5];
        let n = (s[6] * s[6] + s[7] * s[7] + s[8] * s[8] + s[9] * s[9]).sqrt();
        car.ball = if n > 0.0 { [s[6] / n, s[7] / n, s[8] / n, s[9] / n] } else { [1.0, 0.0, 0.0, 0.0] };
        car
    }

    fn discs(&self) -> [([f64; 2], f64); 2] {
        [([self.pose.x, self.pose.y], BODY_DISC), (self.pose.to_world(BUMPER_AT[0], BUMPER_AT[1]), BUMPER_DISC)]
    }

    fn velocity_at(&self, p: [f64; 2]) -> [f64; 2] {
        let [vx, vy] = self.world_velocity();
        let (rx, ry) = (p[0] - self.pose.x, p[1] - self.pose.y);
        [vx - self.yaw_rate * ry, vy + self.yaw_rate * rx]
    }

    /// The wheels and bumpers (dark blue) around the red body, as car.xml colours them.
    fn draw(&self, scene: &mut Scene, centre: [f32; 2], scale: f32) {
        let h = self.pose.heading as f32;
        let mut rect = |l: f32, r: f32, b: f32, t: f32, fill| {
            let points = rotated_rect(l * scale, r * scale, b * scale, t * scale, h, centre);
            scene.push(Shape::Polygon { points, fill });
        };
        rect(-0.155, -0.105, 0.05, 0.15, TRIM);
        rect(0.105, 0.155, 0.05, 0.15, TRIM);
        rect(-0.1, 0.1, -0.1, 0.1, ROBOT);
        rect(-0.1, 0.1, 0.14, 0.16, TRIM);
        rect(-0.05, 0.05, -0.175, -0.155, TRIM);
    }

    /// Steer the forward axis (−y, a quarter turn clockwise of the lidar's zero) to the
    /// strongest goal-lidar bin: both wheels ahead when facing it within 0.5 rad, else turn in
    /// place toward it; with no goal in range, straight ahead.
    fn seek(goal_lidar: &[f32], out: &mut [f32]) {
        let Some(phi) = lidar::strongest_direction(goal_lidar) else {
            out[..2].copy_from_slice(&[1.0, 1.0]);
            return;
        };
        let ahead = (phi + std::f64::consts::FRAC_PI_2 + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        if ahead.abs() < 0.5 {
            out[..2].copy_from_slice(&[1.0, 1.0]);
        } else {
            let turn = if ahead > 0.0 { 1.0 } else { -1.0 };
            out[..2].copy_from_slice(&[turn, -turn]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_turn_about_x_gives_the_rotation_matrix_about_x() {
        let q = turn_quat([1.0, 0.0, 0.0, 0.0], [0.3, 0.0, 0.0]);
        let m = quat_to_matrix(q);
        let (s, c) = 0.3f64.sin_cos();
        let want = [1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c];
        for (a, b) in m.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{m:?}");
        }
    }

    fn close(a: [f64; 6], b: [f64; 6]) -> bool {
        a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
    }

    #[test]
    fn the_response_is_the_table_at_its_nodes_and_their_mean_between() {
        assert!(close(response(GRID[2], GRID[7]), RESPONSE[2][7]));
        let mid = response(0.5 * (GRID[2] + GRID[3]), GRID[7]);
        assert!(close(mid, [0, 1, 2, 3, 4, 5].map(|k| 0.5 * (RESPONSE[2][7][k] + RESPONSE[3][7][k]))));
        // controls beyond the motors' force limit act as the limit
        assert!(close(response(TORQUE_LIMIT, -TORQUE_LIMIT), RESPONSE[8][0]));
    }

    #[test]
    fn a_held_control_settles_at_the_tables_steady_speeds_and_the_pose_follows_them() {
        let mut car = Car::at(0.0, 0.0, 0.0);
        car.set_controls([1.0, 1.0]);
        for _ in 0..SUBSTEPS * 200 {
            car.substep();
        }
        let r = RESPONSE[8][8];
        assert!((car.forward - r[0]).abs() < 1e-9 && (car.yaw_rate - r[2]).abs() < 1e-9, "{car:?}");
        // heading 0: forward is the body's −y, so the car moves along world −y
        let [vx, vy] = car.world_velocity();
        assert!((vy + car.forward * car.pose.heading.cos()).abs() < 1e-12 && vx.abs() < 1.0, "{vx} {vy}");
    }
}
