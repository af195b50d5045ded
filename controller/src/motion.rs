//! Time parameterisation with ruckig, sampled once per control period into a preallocated track.
//!
//! Two kinds of segment, both state-to-state (no intermediate waypoints are ever given to ruckig):
//! * free motion in joint space: a 7-DoF jerk-limited ruckig trajectory to a target configuration;
//! * Cartesian paths (approach line, articulation trajectory): a 1-DoF ruckig trajectory of the path
//!   parameter s (arc length of the grasp point plus `rotation_weight_m_per_rad` × rotation angle),
//!   with the pose interpolated along the waypoints and IK solved for every sample, warm-started
//!   from the previous one and converged to 1e-10 so that differentiated rates are smooth.
//!
//! Sampling happens at planning time; the control tick only reads the track (no allocation).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use ruckig::{InputParameter, Result as RuckigResult, Ruckig, Trajectory};
use serde::{Deserialize, Serialize};

use crate::ik::{DOF, IkError, IkSolver, pose_error};
use crate::planning::Waypoint;
use crate::robot::JointLimits;

/// Largest IK position residual accepted on a path sample [m].
pub const MAX_RESIDUAL_M: f64 = 2e-3;
/// Largest IK rotation residual accepted on a path sample [rad].
pub const MAX_RESIDUAL_RAD: f64 = 2e-2;

/// Limits of the path parameter for Cartesian segments.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PathLimits {
    /// Path speed [m/s].
    pub speed_m_s: f64,
    /// Path acceleration [m/s²].
    pub acceleration_m_s2: f64,
    /// Path jerk [m/s³].
    pub jerk_m_s3: f64,
    /// Metres of path per radian of end-effector rotation.
    pub rotation_weight_m_per_rad: f64,
}

impl Default for PathLimits {
    fn default() -> Self {
        PathLimits {
            speed_m_s: 0.08,
            acceleration_m_s2: 0.3,
            jerk_m_s3: 3.0,
            rotation_weight_m_per_rad: 0.15,
        }
    }
}

/// Fraction of the robot's joint limits used for free motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct JointScaling {
    /// Fraction of each velocity limit.
    pub velocity: f64,
    /// Fraction of each acceleration limit.
    pub acceleration: f64,
    /// Fraction of each jerk limit.
    pub jerk: f64,
}

impl Default for JointScaling {
    fn default() -> Self {
        JointScaling {
            velocity: 0.5,
            acceleration: 0.5,
            jerk: 0.5,
        }
    }
}

/// Why a segment could not be time-parameterised.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MotionError {
    /// ruckig rejected the input or failed.
    #[error("ruckig: {0}")]
    Ruckig(String),
    /// A sample of a Cartesian path has no IK solution close to the previous sample.
    #[error(
        "path sample {sample} (s = {s_m:.4} m) unreachable: {position_error_m:.2e} m / {rotation_error_rad:.2e} rad left"
    )]
    Unreachable {
        /// Sample index.
        sample: usize,
        /// Path parameter.
        s_m: f64,
        /// Remaining position error [m].
        position_error_m: f64,
        /// Remaining rotation error [rad].
        rotation_error_rad: f64,
    },
    /// The sampled joint motion exceeds a joint limit even after slowing the path down.
    #[error(
        "path exceeds the {what} limit of joint {joint} ({value:.3} > {limit:.3}) even at the slowest time scaling"
    )]
    LimitExceeded {
        /// "velocity", "acceleration" or "jerk".
        what: &'static str,
        /// Joint index.
        joint: usize,
        /// Value reached.
        value: f64,
        /// Limit.
        limit: f64,
    },
    /// The track's preallocated capacity is too small.
    #[error("segment needs {needed} samples, track capacity is {capacity}")]
    TooLong {
        /// Samples needed.
        needed: usize,
        /// Capacity.
        capacity: usize,
    },
    /// The path has fewer than two waypoints.
    #[error("path needs at least two waypoints")]
    EmptyPath,
}

/// A sampled segment: joint references and the end-effector pose reference per control period.
#[derive(Debug, Clone)]
pub struct Track {
    /// Control period [s].
    pub dt_s: f64,
    /// Joint position reference [rad].
    pub q: Vec<[f64; DOF]>,
    /// Joint velocity reference [rad/s].
    pub qd: Vec<[f64; DOF]>,
    /// Joint acceleration reference [rad/s²].
    pub qdd: Vec<[f64; DOF]>,
    /// End-effector pose reference.
    pub pose: Vec<Isometry3<f64>>,
    /// Path parameter per sample (Cartesian segments; 0 for joint segments) [m].
    pub s_m: Vec<f64>,
    capacity: usize,
}

impl Track {
    /// An empty track that can hold `capacity` samples without reallocating.
    pub fn with_capacity(dt_s: f64, capacity: usize) -> Self {
        Track {
            dt_s,
            q: Vec::with_capacity(capacity),
            qd: Vec::with_capacity(capacity),
            qdd: Vec::with_capacity(capacity),
            pose: Vec::with_capacity(capacity),
            s_m: Vec::with_capacity(capacity),
            capacity,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.q.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.q.is_empty()
    }

    /// Duration [s].
    pub fn duration_s(&self) -> f64 {
        self.len().saturating_sub(1) as f64 * self.dt_s
    }

    /// Remove all samples, keeping the capacity.
    pub fn clear(&mut self) {
        self.q.clear();
        self.qd.clear();
        self.qdd.clear();
        self.pose.clear();
        self.s_m.clear();
    }

    fn reserve_check(&self, needed: usize) -> Result<(), MotionError> {
        if self.len() + needed > self.capacity {
            Err(MotionError::TooLong {
                needed: self.len() + needed,
                capacity: self.capacity,
            })
        } else {
            Ok(())
        }
    }
}

fn ruckig_err(r: RuckigResult) -> MotionError {
    MotionError::Ruckig(format!("{r:?}"))
}

/// Append a jerk-limited joint-space motion from (q0, qd0, qdd0) to rest at `q1`.
#[allow(clippy::too_many_arguments)]
pub fn append_joint_motion(
    track: &mut Track,
    ik: &IkSolver,
    q0: &[f64; DOF],
    qd0: &[f64; DOF],
    qdd0: &[f64; DOF],
    q1: &[f64; DOF],
    limits: &JointLimits,
    scaling: &JointScaling,
) -> Result<(), MotionError> {
    let mut input = InputParameter::new(DOF);
    input.current_position = q0.to_vec();
    input.current_velocity = qd0.to_vec();
    input.current_acceleration = qdd0.to_vec();
    input.target_position = q1.to_vec();
    input.target_velocity = vec![0.0; DOF];
    input.target_acceleration = vec![0.0; DOF];
    input.max_velocity = limits
        .velocity_rad_s
        .iter()
        .map(|v| v * scaling.velocity)
        .collect();
    input.max_acceleration = limits
        .acceleration_rad_s2
        .iter()
        .map(|v| v * scaling.acceleration)
        .collect();
    input.max_jerk = limits
        .jerk_rad_s3
        .iter()
        .map(|v| v * scaling.jerk)
        .collect();
    let mut otg = Ruckig::new_direct_and_offline(DOF);
    let mut traj = Trajectory::new_direct(DOF);
    let r = otg.calculate(&mut input, &mut traj);
    if !matches!(r, RuckigResult::Working | RuckigResult::Finished) {
        return Err(MotionError::Ruckig(format!(
            "{r:?} for joint motion {q0:?} (v {qd0:?}) → {q1:?}"
        )));
    }
    let n = (traj.get_duration() / track.dt_s).ceil() as usize + 1;
    track.reserve_check(n)?;
    for k in 0..n {
        let t = (k as f64 * track.dt_s).min(traj.get_duration());
        let (p, v, a) = traj.at_time(t);
        let q: [f64; DOF] = std::array::from_fn(|i| p[i]);
        track.q.push(q);
        track.qd.push(std::array::from_fn(|i| v[i]));
        track.qdd.push(std::array::from_fn(|i| a[i]));
        track.pose.push(
            ik.chain()
                .forward(&q)
                .map_err(|e| MotionError::Ruckig(e.to_string()))?,
        );
        track.s_m.push(0.0);
    }
    Ok(())
}

/// C2 path through waypoints: a natural cubic spline per channel (position, and rotation as a
/// rotation vector relative to the first waypoint), parameterised by cumulative path length. A
/// piecewise-linear path would have velocity kinks at every waypoint, hence acceleration steps and
/// unbounded jerk; the spline keeps acceleration continuous. Arcs sampled at 5° (eq. 6) are
/// reproduced to well below a millimetre.
#[derive(Debug, Clone)]
pub struct PathSpline {
    knots: Vec<f64>,
    values: Vec<[f64; 6]>,
    second: Vec<[f64; 6]>,
    base: UnitQuaternion<f64>,
}

impl PathSpline {
    /// Fit the spline through `path` with knot parameters `cum` (strictly increasing).
    pub fn new(path: &[Waypoint], cum: &[f64]) -> Self {
        let base = UnitQuaternion::from_rotation_matrix(&path[0].rotation);
        let values: Vec<[f64; 6]> = path
            .iter()
            .map(|w| {
                let r = (base.inverse() * UnitQuaternion::from_rotation_matrix(&w.rotation))
                    .scaled_axis();
                [w.position.x, w.position.y, w.position.z, r.x, r.y, r.z]
            })
            .collect();
        let n = path.len();
        let mut second = vec![[0.0; 6]; n];
        if n > 2 {
            // Tridiagonal solve (Thomas) for the interior second derivatives, natural ends.
            let h: Vec<f64> = (0..n - 1)
                .map(|i| (cum[i + 1] - cum[i]).max(1e-12))
                .collect();
            for ch in 0..6 {
                let m = n - 2;
                let mut a = vec![0.0; m];
                let mut b = vec![0.0; m];
                let mut c = vec![0.0; m];
                let mut d = vec![0.0; m];
                for k in 0..m {
                    let i = k + 1;
                    a[k] = h[i - 1];
                    b[k] = 2.0 * (h[i - 1] + h[i]);
                    c[k] = h[i];
                    d[k] = 6.0
                        * ((values[i + 1][ch] - values[i][ch]) / h[i]
                            - (values[i][ch] - values[i - 1][ch]) / h[i - 1]);
                }
                for k in 1..m {
                    let w = a[k] / b[k - 1];
                    b[k] -= w * c[k - 1];
                    d[k] -= w * d[k - 1];
                }
                let mut x = vec![0.0; m];
                x[m - 1] = d[m - 1] / b[m - 1];
                for k in (0..m - 1).rev() {
                    x[k] = (d[k] - c[k] * x[k + 1]) / b[k];
                }
                for k in 0..m {
                    second[k + 1][ch] = x[k];
                }
            }
        }
        PathSpline {
            knots: cum.to_vec(),
            values,
            second,
            base,
        }
    }

    /// Pose at path parameter `s` (clamped to the path).
    pub fn pose(&self, s: f64) -> Isometry3<f64> {
        let n = self.knots.len();
        let s = s.clamp(self.knots[0], self.knots[n - 1]);
        let i = match self.knots.iter().position(|k| *k > s) {
            Some(0) => 0,
            Some(i) => i - 1,
            None => n - 2,
        }
        .min(n - 2);
        let h = (self.knots[i + 1] - self.knots[i]).max(1e-12);
        let a = (self.knots[i + 1] - s) / h;
        let b = (s - self.knots[i]) / h;
        let mut v = [0.0; 6];
        for ch in 0..6 {
            v[ch] = a * self.values[i][ch]
                + b * self.values[i + 1][ch]
                + ((a * a * a - a) * self.second[i][ch] + (b * b * b - b) * self.second[i + 1][ch])
                    * h
                    * h
                    / 6.0;
        }
        let rot = self.base * UnitQuaternion::from_scaled_axis(Vector3::new(v[3], v[4], v[5]));
        Isometry3::from_parts(Translation3::new(v[0], v[1], v[2]), rot)
    }
}

/// Angle between two rotations [rad]; robust near identity (no NaN from acos round-off).
pub fn rotation_angle(a: &nalgebra::Rotation3<f64>, b: &nalgebra::Rotation3<f64>) -> f64 {
    let qa = UnitQuaternion::from_rotation_matrix(a);
    let qb = UnitQuaternion::from_rotation_matrix(b);
    let d = qa.inverse() * qb;
    2.0 * d.imag().norm().atan2(d.w.abs())
}

fn path_lengths(path: &[Waypoint], w: f64) -> Vec<f64> {
    let mut cum = vec![0.0];
    for k in 1..path.len() {
        let dp = (path[k].position - path[k - 1].position).norm();
        let dr = rotation_angle(&path[k].rotation, &path[k - 1].rotation);
        cum.push(cum[k - 1] + dp + w * dr);
    }
    cum
}

/// Solve `q` (warm-started DLS steps, at most 300) until both errors are below 1e-10, as every
/// sample of a Cartesian path is. Returns the errors before the last step, [m] and [rad].
pub fn solve_sample(
    ik: &mut IkSolver,
    target: &Isometry3<f64>,
    q: &mut [f64; DOF],
) -> Result<(f64, f64), IkError> {
    let mut err = (f64::INFINITY, f64::INFINITY);
    for _ in 0..300 {
        err = ik.track_step(target, q)?;
        if err.0 < 1e-10 && err.1 < 1e-10 {
            break;
        }
    }
    Ok(err)
}

fn sample_path_once(
    track: &mut Track,
    ik: &mut IkSolver,
    path: &[Waypoint],
    q_start: &[f64; DOF],
    lim: &PathLimits,
) -> Result<(), MotionError> {
    let cum = path_lengths(path, lim.rotation_weight_m_per_rad);
    let total = *cum.last().unwrap_or(&0.0);
    let spline = PathSpline::new(path, &cum);
    let start_len = track.len();
    let mut input = InputParameter::new(1);
    input.current_position = vec![0.0];
    input.current_velocity = vec![0.0];
    input.current_acceleration = vec![0.0];
    input.target_position = vec![total];
    input.target_velocity = vec![0.0];
    input.target_acceleration = vec![0.0];
    input.max_velocity = vec![lim.speed_m_s];
    input.max_acceleration = vec![lim.acceleration_m_s2];
    input.max_jerk = vec![lim.jerk_m_s3];
    let mut otg = Ruckig::new_direct_and_offline(1);
    let mut traj = Trajectory::new_direct(1);
    let r = otg.calculate(&mut input, &mut traj);
    if !matches!(r, RuckigResult::Working | RuckigResult::Finished) {
        return Err(ruckig_err(r));
    }
    let dt = track.dt_s;
    let n = (traj.get_duration() / dt).ceil() as usize + 1;
    track.reserve_check(n)?;
    let mut q = *q_start;
    for k in 0..n {
        let t = (k as f64 * dt).min(traj.get_duration());
        let (s, _, _) = traj.at_time(t);
        let target = spline.pose(s[0]);
        let err =
            solve_sample(ik, &target, &mut q).map_err(|e| MotionError::Ruckig(e.to_string()))?;
        let x = ik
            .chain()
            .forward(&q)
            .map_err(|e| MotionError::Ruckig(e.to_string()))?;
        let (dp, dr) = pose_error(&x, &target);
        // Near a singularity DLS trades a small, smoothly varying residual for bounded joint
        // rates; the compliant drive absorbs it. Larger residuals mean the pose is out of reach.
        if dp.norm() > MAX_RESIDUAL_M || dr.norm() > MAX_RESIDUAL_RAD {
            track.q.truncate(start_len);
            track.qd.truncate(start_len);
            track.qdd.truncate(start_len);
            track.pose.truncate(start_len);
            track.s_m.truncate(start_len);
            let _ = err;
            return Err(MotionError::Unreachable {
                sample: k,
                s_m: s[0],
                position_error_m: dp.norm(),
                rotation_error_rad: dr.norm(),
            });
        }
        track.q.push(q);
        track.pose.push(target);
        track.s_m.push(s[0]);
    }
    // Rates by central differences of the converged samples (end samples at rest).
    for k in start_len..track.len() {
        let prev = track.q[k.saturating_sub(1).max(start_len)];
        let next = track.q[(k + 1).min(track.len() - 1)];
        let span = if k == start_len || k + 1 == track.len() {
            1.0
        } else {
            2.0
        };
        track.qd.push(std::array::from_fn(|i| {
            if k == start_len || k + 1 == track.len() {
                0.0
            } else {
                (next[i] - prev[i]) / (span * dt)
            }
        }));
    }
    for k in start_len..track.len() {
        let prev = track.qd[k.saturating_sub(1).max(start_len)];
        let next = track.qd[(k + 1).min(track.len() - 1)];
        track.qdd.push(std::array::from_fn(|i| {
            if k == start_len || k + 1 == track.len() {
                0.0
            } else {
                (next[i] - prev[i]) / (2.0 * dt)
            }
        }));
    }
    Ok(())
}

/// Largest ratio of |rate| / limit over the samples from `start` (velocity, acceleration, jerk).
fn worst_ratio(
    track: &Track,
    start: usize,
    limits: &JointLimits,
) -> (f64, &'static str, usize, f64, f64) {
    let mut worst = (0.0, "velocity", 0, 0.0, 0.0);
    for k in start..track.len() {
        for i in 0..DOF {
            for (what, v, lim) in [
                ("velocity", track.qd[k][i], limits.velocity_rad_s[i]),
                (
                    "acceleration",
                    track.qdd[k][i],
                    limits.acceleration_rad_s2[i],
                ),
            ] {
                let r = v.abs() / lim;
                if r > worst.0 {
                    worst = (r, what, i, v.abs(), lim);
                }
            }
            if k > start {
                let j = (track.qdd[k][i] - track.qdd[k - 1][i]) / track.dt_s;
                let r = j.abs() / limits.jerk_rad_s3[i];
                if r > worst.0 {
                    worst = (r, "jerk", i, j.abs(), limits.jerk_rad_s3[i]);
                }
            }
            // The command validator differentiates the commanded velocity backwards, tick by
            // tick: check those estimates too (they see more of the IK samples' fine detail).
            if k > start + 1 {
                let dt = track.dt_s;
                let a = |m: usize| (track.qd[m][i] - track.qd[m - 1][i]) / dt;
                let j = (a(k) - a(k - 1)) / dt;
                let r = j.abs() / limits.jerk_rad_s3[i];
                if r > worst.0 {
                    worst = (r, "jerk", i, j.abs(), limits.jerk_rad_s3[i]);
                }
                let r = a(k).abs() / limits.acceleration_rad_s2[i];
                if r > worst.0 {
                    worst = (
                        r,
                        "acceleration",
                        i,
                        a(k).abs(),
                        limits.acceleration_rad_s2[i],
                    );
                }
            }
        }
    }
    worst
}

/// Append a Cartesian path, slowing it down (up to four times) until the sampled joint motion
/// stays within `limit_fraction` of the joint limits.
pub fn append_cartesian_path(
    track: &mut Track,
    ik: &mut IkSolver,
    path: &[Waypoint],
    q_start: &[f64; DOF],
    lim: &PathLimits,
    limits: &JointLimits,
    limit_fraction: f64,
) -> Result<(), MotionError> {
    if path.len() < 2 {
        return Err(MotionError::EmptyPath);
    }
    let start = track.len();
    let mut l = *lim;
    for attempt in 0..5 {
        sample_path_once(track, ik, path, q_start, &l)?;
        let (ratio, what, joint, value, limit) = worst_ratio(track, start, limits);
        if ratio <= limit_fraction {
            return Ok(());
        }
        // Far above the limits means a singularity on the path, which slowing down cannot fix.
        if attempt == 4 || ratio > 3.0 * limit_fraction {
            return Err(MotionError::LimitExceeded {
                what,
                joint,
                value,
                limit,
            });
        }
        track.q.truncate(start);
        track.qd.truncate(start);
        track.qdd.truncate(start);
        track.pose.truncate(start);
        track.s_m.truncate(start);
        // Time scaling by c: velocity ∝ c, acceleration ∝ c², jerk ∝ c³.
        let c = (limit_fraction / ratio).clamp(0.2, 0.9);
        l.speed_m_s *= c;
        l.acceleration_m_s2 *= c * c;
        l.jerk_m_s3 *= c * c * c;
    }
    Ok(())
}

/// Distance between two poses in the path metric.
pub fn pose_distance(
    a: &Isometry3<f64>,
    b: &Isometry3<f64>,
    rotation_weight_m_per_rad: f64,
) -> f64 {
    (a.translation.vector - b.translation.vector).norm()
        + rotation_weight_m_per_rad * a.rotation.angle_to(&b.rotation)
}

/// Straight-line path of `k` + 1 poses from `from` to `to` (same orientation interpolation).
pub fn line_path(from: &Isometry3<f64>, to: &Isometry3<f64>, k: usize) -> Vec<Waypoint> {
    let k = k.max(1);
    (0..=k)
        .map(|i| {
            let u = i as f64 / k as f64;
            let p: Vector3<f64> = from.translation.vector.lerp(&to.translation.vector, u);
            let r = from.rotation.slerp(&to.rotation, u);
            Waypoint {
                position: p,
                rotation: r.to_rotation_matrix(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> JointLimits {
        JointLimits {
            position_min_rad: vec![-3.0; DOF],
            position_max_rad: vec![3.0; DOF],
            velocity_rad_s: vec![1.0; DOF],
            acceleration_rad_s2: vec![10.0; DOF],
            jerk_rad_s3: vec![40.0; DOF],
            effort_nm: vec![10.0; DOF],
        }
    }

    /// A track at rest except for a one-sample velocity blip of `blip_rad_s` on joint 2, with
    /// accelerations by central differences, as `sample_path_once` writes them.
    fn blip_track(blip_rad_s: f64) -> Track {
        let n = 12;
        let mut t = Track::with_capacity(1e-3, n);
        for k in 0..n {
            t.q.push([0.0; DOF]);
            let mut qd = [0.0; DOF];
            if k == 6 {
                qd[2] = blip_rad_s;
            }
            t.qd.push(qd);
            t.pose.push(Isometry3::identity());
            t.s_m.push(0.0);
        }
        for k in 0..n {
            let prev = t.qd[k.saturating_sub(1)];
            let next = t.qd[(k + 1).min(n - 1)];
            t.qdd.push(std::array::from_fn(|i| {
                (next[i] - prev[i]) / (2.0 * t.dt_s)
            }));
        }
        t
    }

    #[test]
    fn when_only_the_validators_backward_differences_exceed_the_jerk_limit_expect_that_jerk_reported()
     {
        // Central differences see a jerk of v / (2 dt²) = 20 rad/s³ (half the limit); the
        // validator's backward differences of the velocity see 2 v / dt² = 80 rad/s³.
        let t = blip_track(4e-5);
        let lim = limits();
        let central = (1..t.len())
            .map(|k| ((t.qdd[k][2] - t.qdd[k - 1][2]) / t.dt_s).abs())
            .fold(0.0, f64::max);
        assert!(
            (central - 20.0).abs() < 1e-6,
            "central-difference jerk {central}"
        );
        let (ratio, what, joint, value, limit) = worst_ratio(&t, 0, &lim);
        assert_eq!((what, joint), ("jerk", 2));
        assert!((value - 80.0).abs() < 1e-6, "jerk {value}");
        assert_eq!(limit, 40.0);
        assert!((ratio - 2.0).abs() < 1e-6, "ratio {ratio}");
    }

    #[test]
    fn when_the_blip_is_small_expect_every_estimate_within_the_limits() {
        let (ratio, ..) = worst_ratio(&blip_track(1e-5), 0, &limits());
        assert!(ratio <= 0.5 + 1e-9, "ratio {ratio}");
        assert!(ratio > 0.4, "the blip is seen: ratio {ratio}");
    }
}
