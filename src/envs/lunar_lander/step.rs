//! One LunarLander step in Gymnasium's order: wind, engines (with their dispersion), the
//! physics step, contacts and Box2D's sleep rule, the observation, the shaped reward.

use super::world::World;
use super::*;

/// The engine frame of the hull: its position (Box2D's body origin), `tip` (sin, cos of its
/// angle) and `side` (perpendicular), as Gymnasium computes them.
struct EngineFrame {
    pos: Vector,
    tip: (f64, f64),
    side: (f64, f64),
}

impl LunarLander {
    /// Apply the action's engines, step the world, update contacts, sleep and the observation;
    /// returns (reward, terminated).
    pub(super) fn advance(&mut self, main: f64, lateral: f64, discrete: Option<i64>) -> (f64, bool) {
        self.blow_wind();
        let (m_power, s_power) = self.fire_engines(main, lateral, discrete);
        let world = self.world.as_mut().expect("reset before step");
        world.w.step();
        // Box2D clears forces after every step; so do we (they are per-step impulses / dt)
        world.w.bodies[world.lander].reset_forces(false);
        world.w.bodies[world.lander].reset_torques(false);
        let hull_velocity = self.sense_contacts_and_sleep();
        self.unwrap_angle();
        self.update_obs(hull_velocity);
        self.reward(m_power, s_power)
    }

    /// Wind and turbulence, while no leg touches the ground.
    fn blow_wind(&mut self) {
        if !self.opts.enable_wind || self.leg_contact[0] || self.leg_contact[1] {
            return;
        }
        let world = self.world.as_mut().expect("reset before step");
        let wave = |i: i64| ((0.02 * i as f64).sin() + (std::f64::consts::PI * 0.01 * i as f64).sin()).tanh();
        let wind = wave(self.wind_idx) * self.opts.wind_power;
        self.wind_idx += 1;
        let torque = wave(self.torque_idx) * self.opts.turbulence_power;
        self.torque_idx += 1;
        let body = &mut world.w.bodies[world.lander];
        body.add_force(Vector::new(wind as f32, 0.0), true);
        body.add_torque(torque as f32, true);
    }

    /// Fire the main and side engines the action asks for (as impulses over one step, with
    /// Gymnasium's random dispersion); returns their powers (main, side).
    fn fire_engines(&mut self, main: f64, lateral: f64, discrete: Option<i64>) -> (f64, f64) {
        let dt = (1.0 / FPS) as f32;
        let world = self.world.as_mut().expect("reset before step");
        let body = &world.w.bodies[world.lander];
        let o = World::hull_origin(body);
        let a = body.rotation().angle() as f64;
        let tip = (a.sin(), a.cos());
        let frame = EngineFrame { pos: Vector::new(o[0], o[1]), tip, side: (-tip.1, tip.0) };
        let disp = [self.rng.uniform(-1.0, 1.0) / SCALE as f64, self.rng.uniform(-1.0, 1.0) / SCALE as f64];
        let fire_main = match discrete {
            Some(d) => d == 2,
            None => main > 0.0,
        };
        let mut m_power = 0.0;
        if fire_main {
            m_power = if discrete.is_some() { 1.0 } else { (main.clamp(0.0, 1.0) + 1.0) * 0.5 };
            let (at, imp) = main_engine(&frame, disp, m_power);
            world.w.bodies[world.lander].add_force_at_point(imp / dt, at, true);
        }
        let fire_side = match discrete {
            Some(d) => d == 1 || d == 3,
            None => lateral.abs() > 0.5,
        };
        let (mut s_power, mut direction) = (0.0, 0.0);
        if fire_side {
            (direction, s_power) = match discrete {
                Some(d) => ((d - 2) as f64, 1.0),
                None => (lateral.signum(), lateral.abs().clamp(0.5, 1.0)),
            };
            let (at, imp) = side_engine(&frame, disp, direction, s_power);
            world.w.bodies[world.lander].add_force_at_point(imp / dt, at, true);
        }
        (self.last_main, self.last_side, self.last_dir) = (m_power, s_power, direction);
        (m_power, s_power)
    }

    /// After the physics step: the hull's and the legs' ground contacts, and Box2D's island
    /// sleep (every body below the tolerances for 0.5 s). Returns the hull's velocity.
    fn sense_contacts_and_sleep(&mut self) -> [f32; 3] {
        let dt = (1.0 / FPS) as f32;
        let world = self.world.as_ref().expect("reset before step");
        let w = &world.w;
        if world.touching(world.hull_collider) {
            self.game_over = true;
        }
        for k in 0..2 {
            self.leg_contact[k] = world.touching(world.leg_colliders[k]);
        }
        let mut min_sleep = f32::MAX;
        let velocities = World::velocities_in(w, world.lander, world.legs);
        for (k, v) in velocities.into_iter().enumerate() {
            if v[0] * v[0] + v[1] * v[1] > LINEAR_SLEEP_TOL * LINEAR_SLEEP_TOL
                || v[2] * v[2] > ANGULAR_SLEEP_TOL * ANGULAR_SLEEP_TOL
            {
                self.sleep.t[k] = 0.0;
            } else {
                self.sleep.t[k] += dt;
            }
            min_sleep = min_sleep.min(self.sleep.t[k]);
        }
        if min_sleep >= TIME_TO_SLEEP {
            self.awake = false;
        }
        velocities[0]
    }

    /// The hull's angle, unwrapped as Box2D's is (no ±π jump).
    fn unwrap_angle(&mut self) {
        let world = self.world.as_ref().expect("reset before step");
        self.angle = super::super::box2d::unwrap_angle(self.angle, world.w.bodies[world.lander].rotation().angle());
    }

    /// Gymnasium's observation from the hull, the unwrapped angle and the leg contacts.
    /// `vel`: the hull's (vx, vy, angular velocity), from `World::velocities`.
    pub(super) fn update_obs(&mut self, vel: [f32; 3]) {
        let world = self.world.as_ref().expect("built");
        let b = &world.w.bodies[world.lander];
        let (p, v) = (World::hull_origin(b), Vector::new(vel[0], vel[1]));
        let (w2, h2) = ((VIEWPORT_W / SCALE / 2.0) as f64, (VIEWPORT_H / SCALE / 2.0) as f64);
        self.obs = [
            (p[0] as f64 - w2) / w2,
            (p[1] as f64 - (self.helipad_y as f64 + (LEG_DOWN / SCALE) as f64)) / h2,
            v.x as f64 * w2 / FPS,
            v.y as f64 * h2 / FPS,
            self.angle,
            20.0 * vel[2] as f64 / FPS,
            self.leg_contact[0] as u8 as f64,
            self.leg_contact[1] as u8 as f64,
        ];
    }

    /// The shaped reward of the step and whether the episode ended (crash or out of the
    /// viewport: −100; at rest: +100).
    fn reward(&mut self, m_power: f64, s_power: f64) -> (f64, bool) {
        let s = &self.obs;
        let shaping = -100.0 * (s[0] * s[0] + s[1] * s[1]).sqrt()
            - 100.0 * (s[2] * s[2] + s[3] * s[3]).sqrt()
            - 100.0 * s[4].abs()
            + 10.0 * s[6]
            + 10.0 * s[7];
        let mut reward = match self.prev_shaping {
            Some(prev) => shaping - prev,
            None => 0.0,
        };
        self.prev_shaping = Some(shaping);
        reward -= m_power * 0.30;
        reward -= s_power * 0.03;
        let mut terminated = false;
        if self.game_over || s[0].abs() >= 1.0 {
            terminated = true;
            reward = -100.0;
        }
        if !self.awake {
            terminated = true;
            reward = 100.0;
        }
        (reward, terminated)
    }
}

/// Where the main engine pushes (world point) and its impulse, for power `m_power`.
fn main_engine(f: &EngineFrame, disp: [f64; 2], m_power: f64) -> (Vector, Vector) {
    let (tip, side) = (f.tip, f.side);
    let ox = tip.0 * (MAIN_ENGINE_Y_LOCATION / SCALE as f64 + 2.0 * disp[0]) + side.0 * disp[1];
    let oy = -tip.1 * (MAIN_ENGINE_Y_LOCATION / SCALE as f64 + 2.0 * disp[0]) - side.1 * disp[1];
    let at = Vector::new((f.pos.x as f64 + ox) as f32, (f.pos.y as f64 + oy) as f32);
    let imp = Vector::new((-ox * MAIN_ENGINE_POWER * m_power) as f32, (-oy * MAIN_ENGINE_POWER * m_power) as f32);
    (at, imp)
}

/// Where a side engine pushes and its impulse, for `direction` (−1 left, +1 right) and power.
fn side_engine(f: &EngineFrame, disp: [f64; 2], direction: f64, s_power: f64) -> (Vector, Vector) {
    let (tip, side) = (f.tip, f.side);
    let ox = tip.0 * disp[0] + side.0 * (3.0 * disp[1] + direction * SIDE_ENGINE_AWAY / SCALE as f64);
    let oy = -tip.1 * disp[0] - side.1 * (3.0 * disp[1] + direction * SIDE_ENGINE_AWAY / SCALE as f64);
    let at = Vector::new(
        (f.pos.x as f64 + ox - tip.0 * 17.0 / SCALE as f64) as f32,
        (f.pos.y as f64 + oy + tip.1 * SIDE_ENGINE_HEIGHT / SCALE as f64) as f32,
    );
    let imp = Vector::new((-ox * SIDE_ENGINE_POWER * s_power) as f32, (-oy * SIDE_ENGINE_POWER * s_power) as f32);
    (at, imp)
}
