//! Rigid-motion (twist) fit of a per-point flow field.
//!
//! The instantaneous velocity of a rigid part is a twist: v(p) = a × (p − c) + b, with angular
//! part `a` and the linear velocity `b` at a reference point `c`. Articulation Flow is such a
//! velocity up to scale (revolute: a = ω / max‖ω × (q − v)‖; prismatic: a = 0, b = ω), so a
//! least-squares twist fit of a predicted flow says, from the flow alone:
//!
//! * how much of the flow the rotation explains ([`FlowTwist::rotational_fraction`]): near 0 for
//!   a translating part, clearly above 0 for a part that turns about an axis near it;
//! * where a revolute axis is ([`FlowTwist::axis_line`]): direction a, through the point of the
//!   screw axis nearest `c`.
//!
//! With `c` the centroid of the points, the normal equations decouple: b is the mean flow and
//! a solves (Σ ‖q‖² I − q qᵀ) a = Σ q × f with q = p − c (the part's "inertia tensor" against the
//! flow's angular moment).

use nalgebra::{Matrix3, Vector3};

/// A least-squares twist fitted to a flow field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowTwist {
    /// Angular part a (per metre, in flow units) [1/m].
    pub angular: Vector3<f64>,
    /// Linear part b: the fitted flow at `centroid`.
    pub linear: Vector3<f64>,
    /// Centroid c of the points used [m].
    pub centroid: Vector3<f64>,
    /// Σ‖a × q‖² / Σ‖f‖²: the share of the flow's energy explained by the rotation (0 … 1).
    pub rotational_fraction: f64,
    /// Σ‖f − (a × q + b)‖² / Σ‖f‖²: the share left unexplained (0 … 1).
    pub residual_fraction: f64,
    /// Points used.
    pub points: usize,
}

impl FlowTwist {
    /// The screw axis of a revolute fit: unit direction a/‖a‖ (positive rotation moves points
    /// along the flow) and the point of the axis nearest the centroid, c + (a × b)/‖a‖² [m].
    /// None when the angular part is (near) zero.
    pub fn axis_line(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let a2 = self.angular.norm_squared();
        if a2.is_nan() || a2 <= 1e-18 {
            return None;
        }
        let axis = self.angular / a2.sqrt();
        let origin = self.centroid + self.angular.cross(&self.linear) / a2;
        Some((axis, origin))
    }
}

/// Fit a twist to the flow of the masked points whose flow and position are finite. None with
/// fewer than 3 such points, zero flow everywhere, or points on one line (no unique rotation).
pub fn fit_flow_twist(points: &[[f64; 3]], flow: &[[f64; 3]], mask: &[bool]) -> Option<FlowTwist> {
    let n = points.len().min(flow.len()).min(mask.len());
    let idx: Vec<usize> = (0..n)
        .filter(|&i| {
            mask[i]
                && points[i].iter().all(|x| x.is_finite())
                && flow[i].iter().all(|x| x.is_finite())
        })
        .collect();
    if idx.len() < 3 {
        return None;
    }
    let m = idx.len() as f64;
    let centroid = idx
        .iter()
        .map(|&i| Vector3::from(points[i]))
        .sum::<Vector3<f64>>()
        / m;
    let linear = idx
        .iter()
        .map(|&i| Vector3::from(flow[i]))
        .sum::<Vector3<f64>>()
        / m;
    let mut inertia = Matrix3::zeros();
    let mut moment = Vector3::zeros();
    let mut energy = 0.0;
    let mut extent2 = 0.0f64;
    for &i in &idx {
        let q = Vector3::from(points[i]) - centroid;
        let f = Vector3::from(flow[i]);
        inertia += Matrix3::identity() * q.norm_squared() - q * q.transpose();
        moment += q.cross(&f);
        energy += f.norm_squared();
        extent2 = extent2.max(q.norm_squared());
    }
    if energy.is_nan() || energy <= 1e-18 || extent2.is_nan() || extent2 <= 1e-18 {
        return None;
    }
    // Points on a line leave the rotation about that line undetermined.
    let eig = inertia.symmetric_eigenvalues();
    let (lo, hi) = eig
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &e| (l.min(e), h.max(e)));
    let floor = 1e-9 * hi.max(1e-18);
    if lo.is_nan() || lo <= floor {
        return None;
    }
    let angular = inertia.try_inverse()? * moment;
    let (mut rot, mut res) = (0.0, 0.0);
    for &i in &idx {
        let q = Vector3::from(points[i]) - centroid;
        let r = angular.cross(&q);
        rot += r.norm_squared();
        res += (Vector3::from(flow[i]) - r - linear).norm_squared();
    }
    let out = FlowTwist {
        angular,
        linear,
        centroid,
        rotational_fraction: (rot / energy).clamp(0.0, 1.0),
        residual_fraction: (res / energy).clamp(0.0, 1.0),
        points: idx.len(),
    };
    (out.angular.iter().all(|x| x.is_finite()) && out.linear.iter().all(|x| x.is_finite()))
        .then_some(out)
}
