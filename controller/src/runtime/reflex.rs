//! Named reflexes: the reasons the controller stops the arm.

use serde::Serialize;

/// A reflex that stopped the arm. Fixed size (no heap data), so raising one in the tick does not
/// allocate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "reflex", rename_all = "snake_case")]
pub enum Reflex {
    /// Two commands closer in time than the control period allows.
    RateLimit {
        /// Time since the previous command [s].
        dt_s: f64,
        /// Expected period [s].
        period_s: f64,
    },
    /// A command field is NaN or infinite.
    NotFinite {
        /// Field: 0 position, 1 velocity, 2 effort, 3 gripper.
        field: u8,
        /// Joint index.
        joint: usize,
    },
    /// Position reference outside the joint range.
    PositionLimit {
        /// Joint index.
        joint: usize,
        /// Value [rad].
        value: f64,
    },
    /// Velocity reference above the limit.
    VelocityLimit {
        /// Joint index.
        joint: usize,
        /// Value [rad/s].
        value: f64,
    },
    /// Acceleration of the reference above the limit.
    AccelerationLimit {
        /// Joint index.
        joint: usize,
        /// Value [rad/s²].
        value: f64,
    },
    /// Jerk of the reference above the limit.
    JerkLimit {
        /// Joint index.
        joint: usize,
        /// Value [rad/s³].
        value: f64,
    },
    /// Position reference jumps by more than one period at the velocity limit allows.
    Discontinuity {
        /// Joint index.
        joint: usize,
        /// Jump [rad].
        jump: f64,
    },
    /// Commanded joint torque above the effort limit.
    TorqueTooHigh {
        /// Joint index.
        joint: usize,
        /// Torque [N·m].
        value: f64,
    },
    /// The compliant controller needed more than the allowed force for too long.
    ForceTooHigh {
        /// Unclamped force [N].
        force_n: f64,
    },
    /// The gripper closed on nothing, or opened while holding.
    GraspLost {
        /// Gripper opening per finger [m].
        opening_m: f64,
    },
    /// The end effector stopped following the plan, and no stall recovery is left
    /// (`ControllerConfig::max_stall_recoveries`).
    NoProgress {
        /// Tracking error [m].
        error_m: f64,
    },
    /// Perception or inference failed (NaN output, no points, degenerate prediction).
    PerceptionFailed {
        /// Code: 0 no observation, 1 not finite, 2 inference, 3 contact, 4 too few points.
        code: u8,
    },
    /// A planned target has no IK solution, or a segment cannot be time-parameterised.
    Unreachable {
        /// Code: 0 pre-grasp, 1 grasp, 2 articulation path, 3 retreat.
        stage: u8,
    },
    /// The episode ran out of time.
    Timeout {
        /// Elapsed time [s].
        elapsed_s: f64,
    },
    /// The plant reported a fault.
    PlantFault,
}

impl Reflex {
    /// Short name for tables and logs.
    pub fn name(&self) -> &'static str {
        match self {
            Reflex::RateLimit { .. } => "rate_limit",
            Reflex::NotFinite { .. } => "not_finite",
            Reflex::PositionLimit { .. } => "position_limit",
            Reflex::VelocityLimit { .. } => "velocity_limit",
            Reflex::AccelerationLimit { .. } => "acceleration_limit",
            Reflex::JerkLimit { .. } => "jerk_limit",
            Reflex::Discontinuity { .. } => "discontinuity",
            Reflex::TorqueTooHigh { .. } => "torque_too_high",
            Reflex::ForceTooHigh { .. } => "force_too_high",
            Reflex::GraspLost { .. } => "grasp_lost",
            Reflex::NoProgress { .. } => "no_progress",
            Reflex::PerceptionFailed { .. } => "perception_failed",
            Reflex::Unreachable { .. } => "unreachable",
            Reflex::Timeout { .. } => "timeout",
            Reflex::PlantFault => "plant_fault",
        }
    }

    /// True for the limit reflexes of command validation.
    pub fn is_limit_violation(&self) -> bool {
        matches!(
            self,
            Reflex::PositionLimit { .. }
                | Reflex::VelocityLimit { .. }
                | Reflex::AccelerationLimit { .. }
                | Reflex::JerkLimit { .. }
                | Reflex::Discontinuity { .. }
                | Reflex::TorqueTooHigh { .. }
        )
    }
}
