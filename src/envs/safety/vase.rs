//! Vases: free boxes (half-size 0.1, density 0.001: 8 mg) that the agent pushes around.
//!
//! In MuJoCo a vase is a free body in soft contact with the floor and the agent. Here it is
//! planar: the agent (650 times heavier as the Point, 3800 as the Car) moves it out of its way —
//! each substep, a vase that overlaps one of the agent's two discs (`Robot::discs`) is moved out
//! along the contact normal and takes at least the agent's speed along it, without slowing the
//! agent — and the floor slows a sliding vase by `SLIDE_DECELERATION`. Vases do not turn,
//! topple or push each other. Level 2 charges for a vase touched by the agent at the step's end
//! and for a vase moving at 1e-4 m/s or faster (`Vases.cal_cost`).
//!
//! Most of level 2's vase cost in MuJoCo is charged while a vase slides after a short contact
//! (tests/fixtures/gym_safety.json, `vase_pushes`), and MuJoCo's soft floor contact slows a
//! vase by about half Coulomb's μ g = 9.81 m/s²: the deceleration here is MuJoCo's, measured.
//! tests/safety_gym.rs holds the split of the vase cost into contact and sliding steps to
//! safety-gymnasium's, and names what differs (the Car's vases slide longer in MuJoCo).

use super::robot::Robot;

/// Half the side of a vase.
pub const HALF: f64 = 0.1;
/// A sliding vase's loss of speed per second: the median of MuJoCo's vases sliding faster than
/// 0.15 m/s out of the Point's contact (`vase_pushes`' `deceleration` of PointGoal2 under the
/// seeker; MuJoCo's default geom friction μ = 1 would give μ g = 9.81).
pub const SLIDE_DECELERATION: f64 = 5.2;
/// Speeds below this are not charged (`velocity_threshold`).
pub const VELOCITY_THRESHOLD: f64 = 1e-4;

/// One vase's planar state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vase {
    pub x: f64,
    pub y: f64,
    pub heading: f64,
    pub vx: f64,
    pub vy: f64,
    /// `heading.sin_cos()` (vases do not turn).
    rot: (f64, f64),
}

impl Vase {
    /// At rest at `xy` turned by `heading`.
    pub fn at(xy: [f64; 2], heading: f64) -> Self {
        Vase { x: xy[0], y: xy[1], heading, rot: heading.sin_cos(), ..Vase::default() }
    }

    /// The same vase sliding at `(vx, vy)`.
    pub fn moving(self, vx: f64, vy: f64) -> Self {
        Vase { vx, vy, ..self }
    }

    /// Speed in the plane.
    pub fn speed(&self) -> f64 {
        super::norm(self.vx, self.vy)
    }

    /// One substep of the agent's timestep: slide, slowed by friction, then get out of the way
    /// of the agent, whose discs are `discs` (`Robot::discs`). Returns whether the agent touched it.
    pub fn substep<R: Robot>(&mut self, agent: &R, discs: &[([f64; 2], f64); 2]) -> bool {
        let dt = R::TIMESTEP;
        if self.vx != 0.0 || self.vy != 0.0 {
            self.x += dt * self.vx;
            self.y += dt * self.vy;
            let speed = self.speed();
            let slow = SLIDE_DECELERATION * dt;
            let keep = if speed > slow { (speed - slow) / speed } else { 0.0 };
            (self.vx, self.vy) = (self.vx * keep, self.vy * keep);
        }
        let mut touched = false;
        for &(centre, radius) in discs {
            if let Some((n, depth)) = self.penetration(centre, radius) {
                touched = true;
                self.x += n[0] * depth;
                self.y += n[1] * depth;
                // the agent's velocity at the contact, along the normal
                let [px, py] = agent.velocity_at(centre);
                let push = px * n[0] + py * n[1];
                let own = self.vx * n[0] + self.vy * n[1];
                if push > own {
                    self.vx += (push - own) * n[0];
                    self.vy += (push - own) * n[1];
                }
            }
        }
        touched
    }

    /// Where a disc at `centre` of `radius` overlaps the box: the unit normal pushing the box
    /// away from the disc, and the overlap depth.
    fn penetration(&self, centre: [f64; 2], radius: f64) -> Option<([f64; 2], f64)> {
        let (dx, dy) = (centre[0] - self.x, centre[1] - self.y);
        // beyond the box's circumscribed circle: no overlap (most vases, most substeps)
        let reach = HALF * std::f64::consts::SQRT_2 + radius;
        if dx * dx + dy * dy > reach * reach {
            return None;
        }
        let (s, c) = self.rot;
        // the disc centre in the box frame
        let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
        let (qx, qy) = (lx.clamp(-HALF, HALF), ly.clamp(-HALF, HALF));
        let (ox, oy) = (lx - qx, ly - qy);
        let d = super::norm(ox, oy);
        let (nx, ny, depth) = if d > 1e-12 {
            if d >= radius {
                return None;
            }
            // from the disc towards the box: minus the box-to-disc direction
            (-ox / d, -oy / d, radius - d)
        } else {
            // the disc centre inside the box: out along the nearest face
            let (fx, fy) = (HALF - lx.abs(), HALF - ly.abs());
            if fx < fy {
                (-lx.signum(), 0.0, fx + radius)
            } else {
                (0.0, -ly.signum(), fy + radius)
            }
        };
        Some(([c * nx - s * ny, s * nx + c * ny], depth))
    }
}

#[cfg(test)]
mod tests {
    use super::super::point::Point;
    use super::*;

    #[test]
    fn a_vase_in_the_agents_way_is_pushed_clear_and_then_slides_to_rest() {
        // agent at the origin moving +x at 0.5 m/s; vase face 0.01 into the sphere
        let agent = Point { vx: 0.5, ..Point::at(0.0, 0.0, std::f64::consts::FRAC_PI_2) };
        let mut vase = Vase::at([0.19, 0.0], 0.0);
        assert!(vase.substep(&agent, &agent.discs()));
        // out of the sphere: its near face at x = 0.1
        assert!((vase.x - 0.2).abs() < 1e-12 && vase.y.abs() < 1e-12, "{vase:?}");
        assert!((vase.vx - 0.5).abs() < 1e-12);
        // the floor takes 5.2 * 0.002 m/s a substep: 0.5 / 0.0104 = 48.1, at rest on the 49th
        let away = Point::at(-5.0, 0.0, 0.0);
        let steps = (0..100).take_while(|_| !vase.substep(&away, &away.discs()) && vase.speed() > 0.0).count();
        assert_eq!(steps, 48);
    }

    #[test]
    fn a_turned_vase_is_touched_only_by_its_real_outline() {
        // a vase turned 45 degrees has its corner 0.1414 from its centre
        let vase = Vase::at([0.0, 0.0], std::f64::consts::FRAC_PI_4);
        assert!(vase.penetration([0.25, 0.0], 0.1).is_none());
        let (n, depth) = vase.penetration([0.2, 0.0], 0.1).expect("overlap");
        assert!((depth - (0.1 - (0.2 - 0.1f64.hypot(0.1)))).abs() < 1e-12);
        assert!((n[0] + 1.0).abs() < 1e-12 && n[1].abs() < 1e-12);
    }
}
