//! K-step articulation trajectories (paper eq. 6 and 7) with the end-effector orientation carried
//! along (appendix: q_i = R(φ_g/K) q_{i−1}).

use nalgebra::{Matrix3, Rotation3, Vector3};

/// One end-effector pose of a trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// Position of the grasp point [m].
    pub position: Vector3<f64>,
    /// Orientation of the end-effector frame.
    pub rotation: Rotation3<f64>,
}

/// Skew-symmetric matrix [ω]× of `w`.
pub fn skew(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// Rodrigues' formula (eq. 5): R(φ) = I + sin φ [ω]× + (1 − cos φ) [ω]×², for a unit axis ω.
pub fn rodrigues(axis: &Vector3<f64>, phi: f64) -> Rotation3<f64> {
    let k = skew(axis);
    Rotation3::from_matrix_unchecked(
        Matrix3::identity() + k * phi.sin() + k * k * (1.0 - phi.cos()),
    )
}

/// Revolute trajectory (eq. 6): K + 1 poses rotating `contact` by `phi_goal` [rad] about the axis
/// through `origin` with unit direction `axis`; q_0 = `rotation`, q_i = R(φ_g/K) q_{i−1}.
pub fn revolute_trajectory(
    contact: &Vector3<f64>,
    rotation: &Rotation3<f64>,
    axis: &Vector3<f64>,
    origin: &Vector3<f64>,
    phi_goal: f64,
    k: usize,
) -> Vec<Waypoint> {
    let k = k.max(1);
    let step = rodrigues(axis, phi_goal / k as f64);
    let mut q = *rotation;
    let mut out = Vec::with_capacity(k + 1);
    for i in 0..=k {
        let r = rodrigues(axis, phi_goal * i as f64 / k as f64);
        let p = r * (contact - origin) + origin;
        if i > 0 {
            q = step * q;
        }
        out.push(Waypoint {
            position: p,
            rotation: q,
        });
    }
    out
}

/// Prismatic trajectory (eq. 7): K + 1 poses translating `contact` by `length_goal` [m] along the
/// unit `axis`; the orientation stays q_0.
pub fn prismatic_trajectory(
    contact: &Vector3<f64>,
    rotation: &Rotation3<f64>,
    axis: &Vector3<f64>,
    length_goal: f64,
    k: usize,
) -> Vec<Waypoint> {
    let k = k.max(1);
    (0..=k)
        .map(|i| Waypoint {
            position: contact + axis * (length_goal * i as f64 / k as f64),
            rotation: *rotation,
        })
        .collect()
}
