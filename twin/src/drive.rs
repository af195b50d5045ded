//! Joint drives as Sawyer's firmware offers them to a user: gravity compensation is always on
//! (MuJoCo `actuatorgravcomp`), and on top of it one of three command modes.
//!
//! * position: τ = Kp (q* − q) + Kd (q̇* − q̇) + τ_ff
//! * velocity: τ = Kp (q_ref − q) + Kv (q̇* − q̇) + τ_ff, with q_ref integrating q̇* from the
//!   position at which velocity mode was entered (as a firmware velocity mode built on the position
//!   servo does: no steady-state velocity error against joint damping and friction)
//! * torque:   τ = τ*
//!
//! τ is clamped to the joint's effort limit (MuJoCo additionally clamps τ + gravity compensation to
//! `actuatorfrcrange`). Gains (chosen): Kp saturates the effort limit at 0.05 rad of error;
//! Kd = 2·sqrt(Kp·I), critically damped for I, the largest diagonal of the joint-space inertia at the
//! neutral pose plus armature (rounded up); Kv = Kd.

use flowbot_controller::{CommandMode, JointCommand};

/// Number of arm joints.
pub const ARM_DOF: usize = 7;

/// Gains of the firmware-style joint servo.
#[derive(Debug, Clone, PartialEq)]
pub struct DriveGains {
    /// Position gain [N·m/rad].
    pub kp: [f64; ARM_DOF],
    /// Damping gain in position mode [N·m·s/rad].
    pub kd: [f64; ARM_DOF],
    /// Velocity-mode gain [N·m·s/rad].
    pub kv: [f64; ARM_DOF],
}

impl Default for DriveGains {
    fn default() -> Self {
        // Kp = effort / 0.05 rad; I ≈ [2.5, 2.0, 0.4, 0.3, 0.05, 0.03, 0.012] kg·m².
        let kp: [f64; ARM_DOF] = [1600.0, 1600.0, 800.0, 800.0, 180.0, 180.0, 180.0];
        let inertia: [f64; ARM_DOF] = [2.5, 2.0, 0.4, 0.3, 0.05, 0.03, 0.012];
        let mut kd = [0.0; ARM_DOF];
        for i in 0..ARM_DOF {
            kd[i] = 2.0 * (kp[i] * inertia[i]).sqrt();
        }
        DriveGains { kp, kd, kv: kd }
    }
}

/// Torque [N·m] the firmware applies for `cmd` at state (q, q̇), before clamping. In velocity mode
/// `cmd.position_rad` must hold the integrated reference q_ref (the twin maintains it).
pub fn servo_torque(
    gains: &DriveGains,
    cmd: &JointCommand<ARM_DOF>,
    q: &[f64],
    qd: &[f64],
    out: &mut [f64; ARM_DOF],
) {
    for i in 0..ARM_DOF {
        out[i] = match cmd.mode {
            CommandMode::Position => {
                gains.kp[i] * (cmd.position_rad[i] - q[i])
                    + gains.kd[i] * (cmd.velocity_rad_s[i] - qd[i])
                    + cmd.effort_nm[i]
            }
            CommandMode::Velocity => {
                gains.kp[i] * (cmd.position_rad[i] - q[i])
                    + gains.kv[i] * (cmd.velocity_rad_s[i] - qd[i])
                    + cmd.effort_nm[i]
            }
            CommandMode::Torque => cmd.effort_nm[i],
        };
    }
}
