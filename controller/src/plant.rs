//! The interface between the controller and a plant (the MuJoCo twin, or a real robot).
//!
//! The controller runs `read → update → write` each tick. A plant reports problems as a
//! [`PlantStatus`] instead of panicking, so the controller can fault safely.

/// How the plant interprets a [`JointCommand`], like the modes Sawyer's firmware offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CommandMode {
    /// Track `position_rad` (with `velocity_rad_s` and `effort_nm` as feed-forward).
    Position,
    /// Track `velocity_rad_s`.
    Velocity,
    /// Apply `effort_nm` (on top of the firmware's gravity compensation).
    Torque,
}

/// One command for the arm's joints and the gripper. Fixed size: no allocation per tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointCommand<const N: usize> {
    /// Interpretation of the fields.
    pub mode: CommandMode,
    /// Target joint positions [rad].
    pub position_rad: [f64; N],
    /// Target (or feed-forward) joint velocities [rad/s].
    pub velocity_rad_s: [f64; N],
    /// Torque command or feed-forward [N·m].
    pub effort_nm: [f64; N],
    /// Gripper opening per finger [m] (0 = closed).
    pub gripper_opening_m: f64,
}

impl<const N: usize> JointCommand<N> {
    /// Hold the given positions with zero velocity and effort feed-forward.
    pub fn hold(position_rad: [f64; N], gripper_opening_m: f64) -> Self {
        JointCommand {
            mode: CommandMode::Position,
            position_rad,
            velocity_rad_s: [0.0; N],
            effort_nm: [0.0; N],
            gripper_opening_m,
        }
    }

    /// The first non-finite field, as (field name, index, value); `None` when all are finite.
    pub fn first_non_finite(&self) -> Option<(&'static str, usize, f64)> {
        let fields: [(&'static str, &[f64]); 3] = [
            ("position_rad", &self.position_rad),
            ("velocity_rad_s", &self.velocity_rad_s),
            ("effort_nm", &self.effort_nm),
        ];
        for (name, values) in fields {
            if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Some((name, i, *v));
            }
        }
        if !self.gripper_opening_m.is_finite() {
            return Some(("gripper_opening_m", 0, self.gripper_opening_m));
        }
        None
    }
}

/// Measured state of the arm's joints and gripper. Fixed size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState<const N: usize> {
    /// Plant time [s].
    pub time_s: f64,
    /// Joint positions [rad].
    pub position_rad: [f64; N],
    /// Joint velocities [rad/s].
    pub velocity_rad_s: [f64; N],
    /// Measured joint torques (actuator output, gravity compensation included) [N·m].
    pub effort_nm: [f64; N],
    /// Gripper opening per finger [m].
    pub gripper_opening_m: f64,
}

impl<const N: usize> Default for JointState<N> {
    fn default() -> Self {
        JointState {
            time_s: 0.0,
            position_rad: [0.0; N],
            velocity_rad_s: [0.0; N],
            effort_nm: [0.0; N],
            gripper_opening_m: 0.0,
        }
    }
}

/// Outcome of a plant call.
#[derive(Debug, Clone, PartialEq)]
pub enum PlantStatus {
    /// The call succeeded.
    Ok,
    /// The command was refused before reaching the actuators (field and reason).
    CommandRejected {
        /// Offending field, e.g. `position_rad[3]`.
        field: String,
        /// Why.
        reason: String,
    },
    /// The plant faulted (simulation instability, hardware error); it must be reset.
    Fault {
        /// Description of the fault.
        reason: String,
    },
}

impl PlantStatus {
    /// True for [`PlantStatus::Ok`].
    pub fn is_ok(&self) -> bool {
        matches!(self, PlantStatus::Ok)
    }
}

/// A plant the controller can drive: the MuJoCo twin implements it, so could a hardware driver.
pub trait Plant<const N: usize> {
    /// Read the current joint state into `state`.
    fn read(&mut self, state: &mut JointState<N>) -> PlantStatus;
    /// Send one command; the plant applies it until the next `write`.
    fn write(&mut self, command: &JointCommand<N>) -> PlantStatus;
    /// Advance the plant by one control period (simulated plants); real hardware returns
    /// immediately because time advances on its own.
    fn advance(&mut self, period_s: f64) -> PlantStatus;
}
