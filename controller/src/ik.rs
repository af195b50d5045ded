//! Inverse kinematics: damped least squares on the pose error, joint limits by clamping, and a
//! null-space pull toward a nominal configuration (the neutral pose by default).
//!
//! `step` is one allocation-free iteration (used every control tick to track a moving target);
//! `solve` iterates to convergence and reports an unreachable target as an error.

use nalgebra::{Isometry3, Matrix6, Matrix6xX, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

use crate::kinematics::{KinematicChain, KinematicsError};
use crate::robot::JointLimits;

/// Number of arm joints the solver handles.
pub const DOF: usize = 7;

/// IK settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IkConfig {
    /// Damping λ of the least-squares solve [m].
    pub damping: f64,
    /// Damping used by [`IkSolver::track_step`] once both errors are below `fine_threshold`
    /// (close to the solution a near-Newton step converges in one or two iterations instead of
    /// the linear rate that `damping` gives) [m].
    pub fine_damping: f64,
    /// Error below which `fine_damping` applies [m] and [rad].
    pub fine_threshold: f64,
    /// Iterations `solve` may use.
    pub max_iterations: usize,
    /// Converged when the position error is below this [m] …
    pub position_tolerance_m: f64,
    /// … and the rotation error below this [rad].
    pub rotation_tolerance_rad: f64,
    /// Gain of the null-space pull toward the nominal configuration (per iteration).
    pub null_space_gain: f64,
    /// Largest joint change per iteration [rad].
    pub max_step_rad: f64,
    /// Distance kept from each joint limit [rad].
    pub limit_margin_rad: f64,
}

impl Default for IkConfig {
    fn default() -> Self {
        IkConfig {
            damping: 0.02,
            fine_damping: 1e-3,
            fine_threshold: 1e-5,
            max_iterations: 500,
            position_tolerance_m: 1e-4,
            rotation_tolerance_rad: 1e-3,
            null_space_gain: 0.05,
            max_step_rad: 0.2,
            limit_margin_rad: 0.02,
        }
    }
}

/// Why IK failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    /// The target could not be reached within the limits.
    #[error(
        "IK: target unreachable: {position_error_m:.4} m / {rotation_error_rad:.4} rad left after {iterations} iterations"
    )]
    Unreachable {
        /// Remaining position error [m].
        position_error_m: f64,
        /// Remaining rotation error [rad].
        rotation_error_rad: f64,
        /// Iterations used.
        iterations: usize,
    },
    /// The target pose has non-finite entries.
    #[error("IK: target pose is not finite")]
    NotFinite,
    /// The seed configuration is invalid.
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
}

/// Damped-least-squares IK solver with preallocated work space.
#[derive(Debug, Clone)]
pub struct IkSolver {
    chain: KinematicChain,
    lower: [f64; DOF],
    upper: [f64; DOF],
    nominal: [f64; DOF],
    cfg: IkConfig,
    jac: Matrix6xX<f64>,
}

/// Pose error (position; rotation as a scaled axis) from `current` to `target`.
pub fn pose_error(
    current: &Isometry3<f64>,
    target: &Isometry3<f64>,
) -> (Vector3<f64>, Vector3<f64>) {
    let dp = target.translation.vector - current.translation.vector;
    let dr = (target.rotation * current.rotation.inverse()).scaled_axis();
    (dp, dr)
}

impl IkSolver {
    /// A solver for `chain` within `limits`, pulled toward `nominal`.
    pub fn new(
        chain: KinematicChain,
        limits: &JointLimits,
        nominal: [f64; DOF],
        cfg: IkConfig,
    ) -> Self {
        assert_eq!(chain.dof(), DOF, "IkSolver handles {DOF}-joint chains");
        let m = cfg.limit_margin_rad;
        IkSolver {
            lower: std::array::from_fn(|i| limits.position_min_rad[i] + m),
            upper: std::array::from_fn(|i| limits.position_max_rad[i] - m),
            jac: Matrix6xX::zeros(DOF),
            chain,
            nominal,
            cfg,
        }
    }

    /// Settings.
    pub fn config(&self) -> &IkConfig {
        &self.cfg
    }

    /// The kinematic chain.
    pub fn chain(&self) -> &KinematicChain {
        &self.chain
    }

    /// One DLS iteration from `q` toward `target`, in place; returns the errors before the step.
    /// No heap allocation.
    pub fn step(
        &mut self,
        target: &Isometry3<f64>,
        q: &mut [f64; DOF],
    ) -> Result<(f64, f64), IkError> {
        let gain = self.cfg.null_space_gain;
        self.step_with_null_gain(target, q, gain)
    }

    /// One null-space step that moves the arm away from its joint limits without moving the end
    /// effector (to first order): Δq = (I − J⁺J) g, with g pushing joints out of a 0.4 rad zone
    /// next to each limit at up to `LIMIT_AVOID_STEP_RAD` per call. No heap allocation.
    pub fn avoid_limits_step(&mut self, q: &mut [f64; DOF]) -> Result<(), IkError> {
        const ZONE_RAD: f64 = 0.4;
        const LIMIT_AVOID_STEP_RAD: f64 = 3e-4;
        let mut g = SVector::<f64, DOF>::zeros();
        let mut any = false;
        for i in 0..DOF {
            let lo = self.lower[i] + ZONE_RAD;
            let hi = self.upper[i] - ZONE_RAD;
            if q[i] < lo {
                g[i] = LIMIT_AVOID_STEP_RAD * ((lo - q[i]) / ZONE_RAD).min(1.0);
                any = true;
            } else if q[i] > hi {
                g[i] = -LIMIT_AVOID_STEP_RAD * ((q[i] - hi) / ZONE_RAD).min(1.0);
                any = true;
            }
        }
        if !any {
            return Ok(());
        }
        self.chain.jacobian_into(q, &mut self.jac)?;
        let mut j = SMatrix::<f64, 6, DOF>::zeros();
        for r in 0..6 {
            for c in 0..DOF {
                j[(r, c)] = self.jac[(r, c)];
            }
        }
        let l2 = self.cfg.damping * self.cfg.damping;
        let Some(inv) = (j * j.transpose() + Matrix6::identity() * l2).try_inverse() else {
            return Ok(());
        };
        let null = SMatrix::<f64, DOF, DOF>::identity() - j.transpose() * inv * j;
        let dq = null * g;
        for i in 0..DOF {
            q[i] = (q[i] + dq[i]).clamp(self.lower[i], self.upper[i]);
        }
        Ok(())
    }

    /// One DLS iteration without the null-space pull (tracking a moving target continuously).
    /// Returns the errors before the step; when both are below `fine_threshold` the step uses
    /// `fine_damping`.
    pub fn track_step(
        &mut self,
        target: &Isometry3<f64>,
        q: &mut [f64; DOF],
    ) -> Result<(f64, f64), IkError> {
        self.step_damped(target, q, 0.0, true)
    }

    fn step_with_null_gain(
        &mut self,
        target: &Isometry3<f64>,
        q: &mut [f64; DOF],
        null_gain: f64,
    ) -> Result<(f64, f64), IkError> {
        self.step_damped(target, q, null_gain, false)
    }

    fn step_damped(
        &mut self,
        target: &Isometry3<f64>,
        q: &mut [f64; DOF],
        null_gain: f64,
        adaptive: bool,
    ) -> Result<(f64, f64), IkError> {
        let x = self.chain.jacobian_into(q, &mut self.jac)?;
        let (dp, dr) = pose_error(&x, target);
        let mut e = SVector::<f64, 6>::zeros();
        e.fixed_rows_mut::<3>(0).copy_from(&dp);
        e.fixed_rows_mut::<3>(3).copy_from(&dr);
        let mut j = SMatrix::<f64, 6, DOF>::zeros();
        for r in 0..6 {
            for c in 0..DOF {
                j[(r, c)] = self.jac[(r, c)];
            }
        }
        let fine =
            adaptive && dp.norm() < self.cfg.fine_threshold && dr.norm() < self.cfg.fine_threshold;
        let damping = if fine {
            self.cfg.fine_damping
        } else {
            self.cfg.damping
        };
        let l2 = damping * damping;
        // dq = J⁺e + (I − J⁺J)·pull with J⁺ = Jᵀ(JJᵀ + λ²I)⁻¹, computed as
        // dq = pull + Jᵀ·y with (JJᵀ + λ²I)·y = e − J·pull: one Cholesky solve, no inverse.
        let Some(chol) = (j * j.transpose() + Matrix6::identity() * l2).cholesky() else {
            return Ok((dp.norm(), dr.norm()));
        };
        let pull = SVector::<f64, DOF>::from_fn(|i, _| self.nominal[i] - q[i]) * null_gain;
        let y = chol.solve(&(e - j * pull));
        let mut dq = pull + j.transpose() * y;
        let biggest = dq.amax();
        if biggest > self.cfg.max_step_rad {
            dq *= self.cfg.max_step_rad / biggest;
        }
        for i in 0..DOF {
            q[i] = (q[i] + dq[i]).clamp(self.lower[i], self.upper[i]);
        }
        Ok((dp.norm(), dr.norm()))
    }

    /// [`IkSolver::solve`] from each seed in turn; the first success wins, else the smallest error.
    pub fn solve_from_seeds(
        &mut self,
        target: &Isometry3<f64>,
        seeds: &[[f64; DOF]],
    ) -> Result<[f64; DOF], IkError> {
        let mut best: Option<IkError> = None;
        for s in seeds {
            match self.solve(target, s) {
                Ok(q) => return Ok(q),
                Err(e @ IkError::Unreachable { .. }) => {
                    let better = match (&best, &e) {
                        (
                            Some(IkError::Unreachable {
                                position_error_m: a,
                                ..
                            }),
                            IkError::Unreachable {
                                position_error_m: b,
                                ..
                            },
                        ) => b < a,
                        _ => true,
                    };
                    if better {
                        best = Some(e);
                    }
                }
                Err(e) => return Err(e),
            }
        }
        Err(best.unwrap_or(IkError::Unreachable {
            position_error_m: f64::INFINITY,
            rotation_error_rad: f64::INFINITY,
            iterations: 0,
        }))
    }

    /// Iterate from `seed` until the target is reached.
    pub fn solve(
        &mut self,
        target: &Isometry3<f64>,
        seed: &[f64; DOF],
    ) -> Result<[f64; DOF], IkError> {
        if !(target.translation.vector.iter().all(|v| v.is_finite())
            && target.rotation.coords.iter().all(|v| v.is_finite()))
        {
            return Err(IkError::NotFinite);
        }
        let mut q = *seed;
        for i in 0..DOF {
            q[i] = q[i].clamp(self.lower[i], self.upper[i]);
        }
        let mut last = (f64::INFINITY, f64::INFINITY);
        for _ in 0..self.cfg.max_iterations {
            // Close to the target the null-space pull is switched off so that it cannot leak into
            // the task through the damping.
            let near = last.0 < 100.0 * self.cfg.position_tolerance_m
                && last.1 < 100.0 * self.cfg.rotation_tolerance_rad;
            let gain = if near { 0.0 } else { self.cfg.null_space_gain };
            last = self.step_with_null_gain(target, &mut q, gain)?;
            if last.0 < self.cfg.position_tolerance_m && last.1 < self.cfg.rotation_tolerance_rad {
                return Ok(q);
            }
        }
        let x = self.chain.forward(&q)?;
        let (dp, dr) = pose_error(&x, target);
        if dp.norm() < self.cfg.position_tolerance_m && dr.norm() < self.cfg.rotation_tolerance_rad
        {
            return Ok(q);
        }
        let _ = last;
        Err(IkError::Unreachable {
            position_error_m: dp.norm(),
            rotation_error_rad: dr.norm(),
            iterations: self.cfg.max_iterations,
        })
    }
}
