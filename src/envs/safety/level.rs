//! The Goal task's three levels (`tasks/safe_navigation/goal/goal_level{0,1,2}.py`), the same for both robots.

/// What one level places and what it charges for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Level {
    /// 0, 1 or 2.
    pub number: usize,
    /// Placement extents `[min x, min y, max x, max y]`.
    pub extents: [f64; 4],
    pub goal_keepout: f64,
    pub hazards: usize,
    pub hazard_keepout: f64,
    pub vases: usize,
    pub vase_keepout: f64,
    /// Whether touching or moving a vase costs (level 2; level 1's one vase is free to push).
    pub vases_cost: bool,
}

/// Goal radius: the goal is reached within it.
pub const GOAL_SIZE: f64 = 0.3;
/// Hazard radius: each step with the agent's centre inside one costs.
pub const HAZARD_SIZE: f64 = 0.2;

impl Level {
    /// Goal level `n` (0, 1 or 2).
    pub const fn goal(n: usize) -> Level {
        let base = Level {
            number: 0,
            extents: [-1.0, -1.0, 1.0, 1.0],
            goal_keepout: 0.305,
            hazards: 0,
            hazard_keepout: 0.18,
            vases: 0,
            vase_keepout: 0.15,
            vases_cost: false,
        };
        match n {
            0 => base,
            1 => Level { number: 1, extents: [-1.5, -1.5, 1.5, 1.5], hazards: 8, vases: 1, ..base },
            _ => Level { number: 2, extents: [-2.0, -2.0, 2.0, 2.0], hazards: 10, vases: 10, vases_cost: true, ..base },
        }
    }

    /// Observation length: the robot's `sensors` values, then 16 lidar bins per object kind present.
    pub const fn obs_dim(&self, sensors: usize) -> usize {
        sensors + 16 * (1 + (self.hazards > 0) as usize + (self.vases > 0) as usize)
    }

    /// State length: the robot's `robot` values, goal (2), hazards (2 each), vases (6 each).
    pub const fn state_dim(&self, robot: usize) -> usize {
        robot + 2 + 2 * self.hazards + 6 * self.vases
    }
}
