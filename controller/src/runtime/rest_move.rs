//! A rest-to-rest joint move of the held reference: the yield onto the measured arm after a
//! stall, and the unload before the final release.
//!
//! Every joint follows the quintic smoothstep s(u) = 10u³ − 15u⁴ + 6u⁵, u = (t − t₀) / T, from
//! `from` to `to` over one common duration T. The move starts and ends at rest with zero
//! acceleration; its largest velocity, acceleration and jerk are 15/8 · Δ/T, 10/√3 · Δ/T² and
//! 60 · Δ/T³ for a joint that moves by Δ. T is the shortest duration that keeps every joint
//! within `share` of its velocity, acceleration and jerk limits, and at least a given minimum.
//! A sample gives the position and the velocity to command, so the command validation's finite
//! differences of the commanded velocity see the move's own acceleration and jerk.
//!
//! `Copy` and allocation-free: it is sampled in the tick.

use crate::robot::JointLimits;

/// Largest s′(u) over u ∈ [0, 1] (at u = 1/2).
const PEAK_VELOCITY: f64 = 15.0 / 8.0;
/// Largest |s″(u)| (at u = 1/2 ∓ √3/6): 10/√3.
const PEAK_ACCELERATION: f64 = 5.773_502_691_896_258;
/// Largest |s‴(u)| (at u = 0 and u = 1).
const PEAK_JERK: f64 = 60.0;

/// A rest-to-rest move of `N` joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestMove<const N: usize> {
    from_rad: [f64; N],
    to_rad: [f64; N],
    /// When the move starts [s].
    start_s: f64,
    /// How long it takes [s].
    duration_s: f64,
}

impl<const N: usize> RestMove<N> {
    /// A move from `from_rad` to `to_rad` starting at `start_s`, as short as `share` (0 … 1] of
    /// each joint's velocity, acceleration and jerk limits allow and at least `min_duration_s`.
    /// A limit that is not a positive finite number bounds nothing.
    pub fn new(
        from_rad: [f64; N],
        to_rad: [f64; N],
        start_s: f64,
        limits: &JointLimits,
        share: f64,
        min_duration_s: f64,
    ) -> Self {
        let bound = |v: &[f64], i: usize| {
            v.get(i)
                .map(|l| l * share)
                .filter(|l| l.is_finite() && *l > 0.0)
        };
        let mut duration_s = min_duration_s.max(0.0);
        for i in 0..N {
            let delta_rad = (to_rad[i] - from_rad[i]).abs();
            if let Some(v) = bound(&limits.velocity_rad_s, i) {
                duration_s = duration_s.max(PEAK_VELOCITY * delta_rad / v);
            }
            if let Some(a) = bound(&limits.acceleration_rad_s2, i) {
                duration_s = duration_s.max((PEAK_ACCELERATION * delta_rad / a).sqrt());
            }
            if let Some(j) = bound(&limits.jerk_rad_s3, i) {
                duration_s = duration_s.max((PEAK_JERK * delta_rad / j).cbrt());
            }
        }
        RestMove {
            from_rad,
            to_rad,
            start_s,
            duration_s,
        }
    }

    /// The move's duration [s].
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Where it ends [rad].
    pub fn target_rad(&self) -> &[f64; N] {
        &self.to_rad
    }

    /// Whether the move has ended by `time_s`.
    pub fn finished(&self, time_s: f64) -> bool {
        time_s - self.start_s >= self.duration_s
    }

    /// Position [rad] and velocity [rad/s] at `time_s`: `from` at rest before the start, `to`
    /// at rest from the end on.
    pub fn sample(&self, time_s: f64) -> ([f64; N], [f64; N]) {
        if self.duration_s <= 0.0 || self.finished(time_s) {
            return (self.to_rad, [0.0; N]);
        }
        let u = ((time_s - self.start_s) / self.duration_s).clamp(0.0, 1.0);
        let s = u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
        let ds_dt = 30.0 * u * u * (1.0 - u) * (1.0 - u) / self.duration_s; // [1/s]
        let mut q = [0.0; N];
        let mut qd = [0.0; N];
        for i in 0..N {
            let delta_rad = self.to_rad[i] - self.from_rad[i];
            q[i] = self.from_rad[i] + delta_rad * s;
            qd[i] = delta_rad * ds_dt;
        }
        (q, qd)
    }
}
