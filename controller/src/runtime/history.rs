//! The last cycles of state and command, kept in a fixed ring (no allocation) and copied out when
//! the controller faults.

use serde::Serialize;

use crate::ik::DOF;

/// Cycles kept.
pub const HISTORY_LEN: usize = 50;

/// One control cycle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct CycleRecord {
    /// Tick time [s].
    pub time_s: f64,
    /// Phase code (see `Phase::code`).
    pub phase: u8,
    /// Measured joint positions [rad].
    pub q: [f64; DOF],
    /// Measured joint velocities [rad/s].
    pub qd: [f64; DOF],
    /// Measured joint torques [N·m].
    pub effort: [f64; DOF],
    /// Commanded positions [rad].
    pub cmd_q: [f64; DOF],
    /// Commanded velocities [rad/s].
    pub cmd_qd: [f64; DOF],
    /// Commanded torques [N·m].
    pub cmd_effort: [f64; DOF],
    /// Commanded gripper opening [m].
    pub cmd_gripper_m: f64,
}

/// Fixed-size ring of the last [`HISTORY_LEN`] cycles.
#[derive(Debug, Clone)]
pub struct History {
    ring: [CycleRecord; HISTORY_LEN],
    next: usize,
    len: usize,
}

impl Default for History {
    fn default() -> Self {
        History {
            ring: [CycleRecord::default(); HISTORY_LEN],
            next: 0,
            len: 0,
        }
    }
}

impl History {
    /// Record one cycle (overwrites the oldest).
    pub fn push(&mut self, r: CycleRecord) {
        self.ring[self.next] = r;
        self.next = (self.next + 1) % HISTORY_LEN;
        self.len = (self.len + 1).min(HISTORY_LEN);
    }

    /// Cycles in chronological order (allocates: call it when faulting, not per tick).
    pub fn to_vec(&self) -> Vec<CycleRecord> {
        let start = (self.next + HISTORY_LEN - self.len) % HISTORY_LEN;
        (0..self.len)
            .map(|k| self.ring[(start + k) % HISTORY_LEN])
            .collect()
    }

    /// Number of cycles held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
}
