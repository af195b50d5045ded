//! Command validation, in a fixed order on every tick:
//! rate limit → finite check → position → velocity → acceleration → jerk limits → discontinuity
//! → torque limit. Acceleration and jerk are those of the reference, by finite differences of the
//! commanded velocities over the control period.

use crate::ik::DOF;
use crate::plant::{CommandMode, JointCommand};
use crate::robot::JointLimits;
use crate::runtime::reflex::Reflex;

/// Validator state: the previous accepted command.
#[derive(Debug, Clone)]
pub struct CommandValidator {
    period_s: f64,
    pos_min: [f64; DOF],
    pos_max: [f64; DOF],
    vel: [f64; DOF],
    acc: [f64; DOF],
    jerk: [f64; DOF],
    effort: [f64; DOF],
    /// Tolerance factor on velocity / acceleration / jerk limits (discretisation).
    tolerance: f64,
    last_time_s: Option<f64>,
    last_q: [f64; DOF],
    last_qd: [f64; DOF],
    last_qdd: [f64; DOF],
}

impl CommandValidator {
    /// A validator for `limits` at control period `period_s`.
    pub fn new(limits: &JointLimits, period_s: f64) -> Self {
        let a = |v: &Vec<f64>| -> [f64; DOF] { std::array::from_fn(|i| v[i]) };
        CommandValidator {
            period_s,
            pos_min: a(&limits.position_min_rad),
            pos_max: a(&limits.position_max_rad),
            vel: a(&limits.velocity_rad_s),
            acc: a(&limits.acceleration_rad_s2),
            jerk: a(&limits.jerk_rad_s3),
            effort: a(&limits.effort_nm),
            tolerance: 1.02,
            last_time_s: None,
            last_q: [0.0; DOF],
            last_qd: [0.0; DOF],
            last_qdd: [0.0; DOF],
        }
    }

    /// Forget the history (after a re-activation); the next command is checked without rates.
    pub fn reset(&mut self, q: &[f64; DOF]) {
        self.last_time_s = None;
        self.last_q = *q;
        self.last_qd = [0.0; DOF];
        self.last_qdd = [0.0; DOF];
    }

    /// Validate `cmd` issued at `time_s`; on success it becomes the new reference point.
    pub fn validate(&mut self, time_s: f64, cmd: &JointCommand<DOF>) -> Result<(), Reflex> {
        if let Some(t0) = self.last_time_s {
            let dt = time_s - t0;
            if dt < 0.5 * self.period_s {
                return Err(Reflex::RateLimit {
                    dt_s: dt,
                    period_s: self.period_s,
                });
            }
        }
        for (field, values) in [
            (0u8, &cmd.position_rad),
            (1, &cmd.velocity_rad_s),
            (2, &cmd.effort_nm),
        ] {
            if let Some(j) = values.iter().position(|v| !v.is_finite()) {
                return Err(Reflex::NotFinite { field, joint: j });
            }
        }
        if !cmd.gripper_opening_m.is_finite() {
            return Err(Reflex::NotFinite { field: 3, joint: 0 });
        }
        for i in 0..DOF {
            let q = cmd.position_rad[i];
            if q < self.pos_min[i] || q > self.pos_max[i] {
                return Err(Reflex::PositionLimit { joint: i, value: q });
            }
        }
        for i in 0..DOF {
            if cmd.velocity_rad_s[i].abs() > self.vel[i] * self.tolerance {
                return Err(Reflex::VelocityLimit {
                    joint: i,
                    value: cmd.velocity_rad_s[i],
                });
            }
        }
        let mut qdd = [0.0; DOF];
        if let Some(t0) = self.last_time_s {
            let dt = (time_s - t0).max(1e-9);
            for i in 0..DOF {
                qdd[i] = (cmd.velocity_rad_s[i] - self.last_qd[i]) / dt;
                if qdd[i].abs() > self.acc[i] * self.tolerance {
                    return Err(Reflex::AccelerationLimit {
                        joint: i,
                        value: qdd[i],
                    });
                }
            }
            for i in 0..DOF {
                let j = (qdd[i] - self.last_qdd[i]) / dt;
                if j.abs() > self.jerk[i] * self.tolerance {
                    return Err(Reflex::JerkLimit { joint: i, value: j });
                }
            }
            for i in 0..DOF {
                let jump = (cmd.position_rad[i] - self.last_q[i]).abs();
                if jump > self.vel[i] * dt * 1.5 {
                    return Err(Reflex::Discontinuity { joint: i, jump });
                }
            }
        }
        if cmd.mode == CommandMode::Torque {
            for i in 0..DOF {
                if cmd.effort_nm[i].abs() > self.effort[i] {
                    return Err(Reflex::TorqueTooHigh {
                        joint: i,
                        value: cmd.effort_nm[i],
                    });
                }
            }
        }
        self.last_time_s = Some(time_s);
        self.last_q = cmd.position_rad;
        self.last_qd = cmd.velocity_rad_s;
        self.last_qdd = qdd;
        Ok(())
    }
}
