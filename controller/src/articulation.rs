//! Articulation inference from per-point Articulation Flow f and Articulation Projection r.
//!
//! Revolute (paper eq. 5 with the Gram-Schmidt correction of Sec. 3.3):
//! r̃_p = r_p − proj_{f_p} r_p, ω̂_p = normalise(r̃_p × f_p), v̂_p = p + r̃_p, aggregated over the
//! masked part. AP-only skips the correction (v̂_p = p + r_p). The axis sign is then fixed so that a
//! positive rotation about ω̂ moves the points along their predicted flow.
//!
//! Prismatic (eq. 7): ω̂ = normalise(mean of f_p / ‖f_p‖); the axis passes through the centroid of
//! the masked points (the CAD convention the paper follows).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Joint type the planner should assume (from the classifier, or the oracle).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArticulationType {
    /// Rotation about an axis.
    Revolute,
    /// Translation along an axis.
    Prismatic,
}

/// How projection and flow are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InferenceMode {
    /// Gram-Schmidt-corrected projection (FlowBot++ default).
    Combined,
    /// Projection as predicted (the paper's "AP only" ablation).
    ApOnly,
}

/// How per-point estimates become one estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Aggregation {
    /// Mean over the masked points (the paper's choice).
    Mean,
    /// Component-wise median of axis and origin estimates.
    Median,
    /// Mean after dropping the `trim_fraction` of points farthest from the median estimate.
    Trimmed {
        /// Fraction of points dropped, in [0, 0.9].
        trim_fraction: f64,
    },
    /// Revolute origin as the mean of the per-point origins p + r̃ weighted by
    /// (|r̃| + 0.01 m)^−`power`: points near the axis, whose projections are short, count more
    /// (a projection whose error grows with its length gives them the smaller error). The axis
    /// direction and prismatic estimates are aggregated as with [`Aggregation::Mean`].
    InverseRadius {
        /// Exponent, in [0, 4]; 0 is the plain mean.
        power: f64,
    },
}

/// Added to |r̃| in [`Aggregation::InverseRadius`]'s weights [m].
const INVERSE_RADIUS_SOFTENING_M: f64 = 0.01;

/// Inference settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InferenceConfig {
    /// Combined or AP-only.
    pub mode: InferenceMode,
    /// Aggregation over the mask.
    pub aggregation: Aggregation,
    /// Fewer usable masked points than this is an error.
    pub min_points: usize,
    /// Flow vectors shorter than this are ignored (per point).
    pub min_flow_norm: f64,
    /// Angle within which a per-point axis counts as an inlier [rad].
    pub inlier_angle_rad: f64,
    /// Distance within which a per-point origin counts as an inlier [m].
    pub inlier_distance_m: f64,
    /// Weight in [0, 1] of the flow's twist axis ([`crate::flow_twist`]) in the revolute axis
    /// direction: the axis is normalise((1 − w) ω̂_proj + w ω̂_twist), the projection-based ω̂_proj
    /// of the mode above. 0 is the paper's estimate; the origin always comes from the projection.
    pub twist_axis_weight: f64,
    /// A part the classifier calls prismatic is treated as revolute when rotation explains more
    /// than this share of its predicted flow ([`FlowTwist::rotational_fraction`], 0 … 1; 1 turns
    /// the check off). See [`check_type`]. The default 0.03 was chosen on the validation clouds
    /// (there it changes no type; 0.02 turns one correct prismatic call into an error).
    ///
    /// [`FlowTwist::rotational_fraction`]: crate::flow_twist::FlowTwist::rotational_fraction
    pub prismatic_max_rotational_fraction: f64,
}

impl Default for InferenceConfig {
    fn default() -> Self {
        InferenceConfig {
            mode: InferenceMode::Combined,
            aggregation: Aggregation::Mean,
            min_points: 10,
            min_flow_norm: 1e-6,
            inlier_angle_rad: 10f64.to_radians(),
            inlier_distance_m: 0.03,
            twist_axis_weight: 0.0,
            prismatic_max_rotational_fraction: 0.03,
        }
    }
}

impl InferenceConfig {
    /// Check the fields that have a range; the error names the field as the controller's TOML
    /// file does (`inference.<field>`), its value and the rule.
    pub fn validate(&self) -> Result<(), (&'static str, f64, &'static str)> {
        for (field, v) in [
            ("inference.twist_axis_weight", self.twist_axis_weight),
            (
                "inference.prismatic_max_rotational_fraction",
                self.prismatic_max_rotational_fraction,
            ),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return Err((field, v, "must be a fraction within 0 … 1"));
            }
        }
        for (field, v) in [
            ("inference.min_flow_norm", self.min_flow_norm),
            ("inference.inlier_angle_rad", self.inlier_angle_rad),
            ("inference.inlier_distance_m", self.inlier_distance_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err((field, v, "must be a finite number ≥ 0"));
            }
        }
        if let Aggregation::Trimmed { trim_fraction } = self.aggregation
            && !(trim_fraction.is_finite() && (0.0..=0.9).contains(&trim_fraction))
        {
            return Err((
                "inference.aggregation.trim_fraction",
                trim_fraction,
                "must be within 0 … 0.9",
            ));
        }
        if let Aggregation::InverseRadius { power } = self.aggregation
            && !(power.is_finite() && (0.0..=4.0).contains(&power))
        {
            return Err(("inference.aggregation.power", power, "must be within 0 … 4"));
        }
        Ok(())
    }
}

/// The joint type to plan with: `kind` (the classifier's), except that a part called prismatic
/// whose masked flow is explained by a rotation to more than
/// [`InferenceConfig::prismatic_max_rotational_fraction`] of its energy is revolute. A translating
/// part's flow is uniform, so its rotational share is near 0 (0.001 median on the validation
/// clouds); a turning part's is clearly larger. Without a usable fit `kind` is kept.
pub fn check_type(
    points: &[[f64; 3]],
    flow: &[[f64; 3]],
    mask: &[bool],
    kind: ArticulationType,
    cfg: &InferenceConfig,
) -> ArticulationType {
    if kind != ArticulationType::Prismatic || cfg.prismatic_max_rotational_fraction >= 1.0 {
        return kind;
    }
    match crate::flow_twist::fit_flow_twist(points, flow, mask) {
        Some(t) if t.rotational_fraction > cfg.prismatic_max_rotational_fraction => {
            ArticulationType::Revolute
        }
        _ => kind,
    }
}

/// The inferred articulation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ArticulationEstimate {
    /// Revolute or prismatic.
    pub kind: ArticulationType,
    /// Unit axis; for revolute, positive rotation opens; for prismatic, positive travel opens.
    pub axis: Vector3<f64>,
    /// A point on the axis [m].
    pub origin: Vector3<f64>,
    /// Masked points that contributed.
    pub points_used: usize,
    /// Fraction of contributing points whose own estimate agrees with the aggregate.
    pub inlier_fraction: f64,
}

/// Why no estimate could be made. Never a panic, never a NaN axis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InferenceError {
    /// Input arrays differ in length.
    #[error("inference: {field} has {got} entries, points have {expected}")]
    LengthMismatch {
        /// Which array.
        field: &'static str,
        /// Its length.
        got: usize,
        /// Number of points.
        expected: usize,
    },
    /// A masked point, flow or projection is NaN or infinite.
    #[error("inference: {field}[{index}] is not finite")]
    NotFinite {
        /// Which array.
        field: &'static str,
        /// Point index.
        index: usize,
    },
    /// Too few usable masked points.
    #[error("inference: {found} usable masked points, at least {needed} needed")]
    TooFewPoints {
        /// Usable points found.
        found: usize,
        /// Minimum.
        needed: usize,
    },
    /// Every masked flow vector is (near) zero.
    #[error("inference: all masked flow vectors are zero")]
    ZeroFlow,
    /// The projection is parallel to the flow (or zero) at every masked point.
    #[error("inference: projection is parallel to flow (or zero) at every masked point; no axis")]
    DegenerateProjection,
    /// Per-point axes cancel out (no consistent direction).
    #[error("inference: per-point axis estimates cancel; no consistent axis")]
    InconsistentAxis,
}

/// Median of `v` (sorted in place); the mean of the middle two for an even count. `v` must not
/// be empty.
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn median3(vs: &[Vector3<f64>]) -> Vector3<f64> {
    let mut c = [
        Vec::with_capacity(vs.len()),
        Vec::with_capacity(vs.len()),
        Vec::with_capacity(vs.len()),
    ];
    for v in vs {
        for k in 0..3 {
            c[k].push(v[k]);
        }
    }
    Vector3::new(median(&mut c[0]), median(&mut c[1]), median(&mut c[2]))
}

fn mean3(vs: impl Iterator<Item = Vector3<f64>>) -> (Vector3<f64>, usize) {
    let (mut s, mut n) = (Vector3::zeros(), 0);
    for v in vs {
        s += v;
        n += 1;
    }
    (if n > 0 { s / n as f64 } else { s }, n)
}

/// Distance from `p` to the line through `o` with unit direction `w`.
pub fn distance_to_line(p: &Vector3<f64>, o: &Vector3<f64>, w: &Vector3<f64>) -> f64 {
    (p - o).cross(w).norm()
}

/// Infer the articulation of the masked part.
pub fn infer(
    points: &[[f64; 3]],
    flow: &[[f64; 3]],
    projection: &[[f64; 3]],
    mask: &[bool],
    kind: ArticulationType,
    cfg: &InferenceConfig,
) -> Result<ArticulationEstimate, InferenceError> {
    let n = points.len();
    for (field, len) in [
        ("flow", flow.len()),
        ("projection", projection.len()),
        ("mask", mask.len()),
    ] {
        if len != n {
            return Err(InferenceError::LengthMismatch {
                field,
                got: len,
                expected: n,
            });
        }
    }
    let mut idx = Vec::new();
    for i in (0..n).filter(|i| mask[*i]) {
        for (field, a) in [
            ("points", &points[i]),
            ("flow", &flow[i]),
            ("projection", &projection[i]),
        ] {
            if a.iter().any(|x| !x.is_finite()) {
                return Err(InferenceError::NotFinite { field, index: i });
            }
        }
        idx.push(i);
    }
    if idx.len() < cfg.min_points {
        return Err(InferenceError::TooFewPoints {
            found: idx.len(),
            needed: cfg.min_points,
        });
    }
    let with_flow: Vec<usize> = idx
        .iter()
        .copied()
        .filter(|&i| Vector3::from(flow[i]).norm() > cfg.min_flow_norm)
        .collect();
    if with_flow.is_empty() {
        return Err(InferenceError::ZeroFlow);
    }
    if with_flow.len() < cfg.min_points {
        return Err(InferenceError::TooFewPoints {
            found: with_flow.len(),
            needed: cfg.min_points,
        });
    }
    match kind {
        ArticulationType::Prismatic => infer_prismatic(points, flow, &with_flow, cfg),
        ArticulationType::Revolute => infer_revolute(points, flow, projection, &with_flow, cfg),
    }
}

fn aggregate_dirs(
    dirs: &[Vector3<f64>],
    cfg: &InferenceConfig,
) -> Result<(Vector3<f64>, Vec<bool>), InferenceError> {
    let med = median3(dirs);
    let center = match cfg.aggregation {
        Aggregation::Mean | Aggregation::InverseRadius { .. } => mean3(dirs.iter().copied()).0,
        Aggregation::Median => med,
        Aggregation::Trimmed { trim_fraction } => {
            let m = med
                .try_normalize(1e-12)
                .ok_or(InferenceError::InconsistentAxis)?;
            let mut dev: Vec<(f64, usize)> = dirs
                .iter()
                .enumerate()
                .map(|(i, d)| (1.0 - d.dot(&m), i))
                .collect();
            dev.sort_by(|a, b| a.0.total_cmp(&b.0));
            let keep = ((dirs.len() as f64) * (1.0 - trim_fraction.clamp(0.0, 0.9)))
                .ceil()
                .max(1.0) as usize;
            mean3(dev[..keep].iter().map(|(_, i)| dirs[*i])).0
        }
    };
    let axis = center
        .try_normalize(1e-9)
        .ok_or(InferenceError::InconsistentAxis)?;
    let cos = cfg.inlier_angle_rad.cos();
    let inliers = dirs.iter().map(|d| d.dot(&axis) >= cos).collect();
    Ok((axis, inliers))
}

fn infer_prismatic(
    points: &[[f64; 3]],
    flow: &[[f64; 3]],
    idx: &[usize],
    cfg: &InferenceConfig,
) -> Result<ArticulationEstimate, InferenceError> {
    let dirs: Vec<Vector3<f64>> = idx
        .iter()
        .map(|&i| Vector3::from(flow[i]).normalize())
        .collect();
    let (axis, inliers) = aggregate_dirs(&dirs, cfg)?;
    let (origin, _) = mean3(idx.iter().map(|&i| Vector3::from(points[i])));
    let k = inliers.iter().filter(|b| **b).count();
    Ok(ArticulationEstimate {
        kind: ArticulationType::Prismatic,
        axis,
        origin,
        points_used: idx.len(),
        inlier_fraction: k as f64 / idx.len() as f64,
    })
}

fn infer_revolute(
    points: &[[f64; 3]],
    flow: &[[f64; 3]],
    projection: &[[f64; 3]],
    idx: &[usize],
    cfg: &InferenceConfig,
) -> Result<ArticulationEstimate, InferenceError> {
    let mut dirs = Vec::with_capacity(idx.len());
    let mut feet = Vec::with_capacity(idx.len());
    let mut used = Vec::with_capacity(idx.len());
    let mut weights = Vec::with_capacity(idx.len());
    for &i in idx {
        let f = Vector3::from(flow[i]);
        let r = Vector3::from(projection[i]);
        let r_t = match cfg.mode {
            InferenceMode::Combined => r - f * (r.dot(&f) / f.norm_squared()),
            InferenceMode::ApOnly => r,
        };
        let c = r_t.cross(&f);
        let cn = c.norm();
        if cn <= 1e-9 * (1.0 + r_t.norm() * f.norm()) || cn < 1e-12 {
            continue;
        }
        dirs.push(c / cn);
        weights.push(cn);
        feet.push(Vector3::from(points[i]) + r_t);
        used.push(i);
    }
    if dirs.len() < cfg.min_points {
        return if dirs.is_empty() {
            Err(InferenceError::DegenerateProjection)
        } else {
            Err(InferenceError::TooFewPoints {
                found: dirs.len(),
                needed: cfg.min_points,
            })
        };
    }
    // Per-point axes may disagree in sign (noise); align them to the strongest one first.
    let reference = dirs[weights
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i)
        .unwrap_or(0)];
    for d in dirs.iter_mut() {
        if d.dot(&reference) < 0.0 {
            *d = -*d;
        }
    }
    let (mut axis, mut dir_inliers) = aggregate_dirs(&dirs, cfg)?;
    if cfg.twist_axis_weight > 0.0 {
        let mut used_mask = vec![false; points.len()];
        for &i in &used {
            used_mask[i] = true;
        }
        if let Some((t_axis, _)) =
            crate::flow_twist::fit_flow_twist(points, flow, &used_mask).and_then(|t| t.axis_line())
        {
            let t_axis = if t_axis.dot(&axis) < 0.0 {
                -t_axis
            } else {
                t_axis
            };
            let w = cfg.twist_axis_weight.clamp(0.0, 1.0);
            if let Some(fused) = (axis * (1.0 - w) + t_axis * w).try_normalize(1e-9) {
                axis = fused;
                let cos = cfg.inlier_angle_rad.cos();
                dir_inliers = dirs.iter().map(|d| d.dot(&axis) >= cos).collect();
            }
        }
    }
    let med_foot = median3(&feet);
    let origin = match cfg.aggregation {
        Aggregation::Mean => mean3(feet.iter().copied()).0,
        Aggregation::InverseRadius { power } => {
            let (mut sum, mut total) = (Vector3::zeros(), 0.0);
            for (foot, &i) in feet.iter().zip(&used) {
                let radius_m = (foot - Vector3::from(points[i])).norm();
                let w = (radius_m + INVERSE_RADIUS_SOFTENING_M).powf(-power);
                sum += foot * w;
                total += w;
            }
            sum / total
        }
        Aggregation::Median => med_foot,
        Aggregation::Trimmed { trim_fraction } => {
            let mut dev: Vec<(f64, usize)> = feet
                .iter()
                .enumerate()
                .map(|(i, p)| (distance_to_line(p, &med_foot, &axis), i))
                .collect();
            dev.sort_by(|a, b| a.0.total_cmp(&b.0));
            let keep = ((feet.len() as f64) * (1.0 - trim_fraction.clamp(0.0, 0.9)))
                .ceil()
                .max(1.0) as usize;
            mean3(dev[..keep].iter().map(|(_, i)| feet[*i])).0
        }
    };
    // Orient the axis so that positive rotation moves points along their flow.
    let agreement: f64 = used
        .iter()
        .map(|&i| {
            axis.cross(&(Vector3::from(points[i]) - origin))
                .dot(&Vector3::from(flow[i]))
        })
        .sum();
    if agreement < 0.0 {
        axis = -axis;
    }
    let inliers = used
        .iter()
        .zip(&feet)
        .zip(&dir_inliers)
        .filter(|((_, foot), d_ok)| {
            **d_ok && distance_to_line(foot, &origin, &axis) <= cfg.inlier_distance_m
        })
        .count();
    if !(axis.iter().all(|x| x.is_finite()) && origin.iter().all(|x| x.is_finite())) {
        return Err(InferenceError::InconsistentAxis);
    }
    Ok(ArticulationEstimate {
        kind: ArticulationType::Revolute,
        axis,
        origin,
        points_used: used.len(),
        inlier_fraction: inliers as f64 / used.len() as f64,
    })
}

/// Move a revolute estimate's origin so that the radius at `at` is perpendicular to the flow
/// predicted there.
///
/// The origin `p + r̃` aggregated over the whole part inherits the projection errors of every
/// point, and a few degrees of error in the mean can put the axis centimetres in front of or
/// behind the part's plane; the first step of the arc then pulls the handle sideways. The flow
/// near the grasp is what the gripper follows first, so this removes the component of
/// `origin − p̄` along `f̄` (the mean position and mean flow direction, made perpendicular to the
/// axis, of the `k` masked points nearest `at`). With exact labels the component is already
/// zero. Prismatic estimates, `k = 0`, and neighbourhoods without usable flow are returned
/// unchanged.
pub fn align_origin_to_local_flow(
    est: &ArticulationEstimate,
    points: &[[f64; 3]],
    flow: &[[f64; 3]],
    mask: &[bool],
    at: &Vector3<f64>,
    k: usize,
) -> ArticulationEstimate {
    if est.kind != ArticulationType::Revolute || k == 0 {
        return *est;
    }
    let n = points.len().min(flow.len()).min(mask.len());
    let mut near: Vec<(f64, usize)> = (0..n)
        .filter(|&i| mask[i])
        .map(|i| ((Vector3::from(points[i]) - at).norm_squared(), i))
        .filter(|(d, _)| d.is_finite())
        .collect();
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    near.truncate(k);
    let w = est.axis;
    let mut f_sum = Vector3::zeros();
    let mut p_sum = Vector3::zeros();
    let mut used = 0usize;
    for &(_, i) in &near {
        let f = Vector3::from(flow[i]);
        let f_perp = f - w * f.dot(&w);
        if let Some(u) = f_perp.try_normalize(1e-9) {
            f_sum += u;
            p_sum += Vector3::from(points[i]);
            used += 1;
        }
    }
    let Some(f_hat) = f_sum.try_normalize(1e-9) else {
        return *est;
    };
    let p_bar = p_sum / used as f64;
    let origin = est.origin - f_hat * (est.origin - p_bar).dot(&f_hat);
    ArticulationEstimate { origin, ..*est }
}

#[cfg(test)]
mod local_flow_tests {
    use super::*;

    /// A door in the plane x = 0.5 (y from 0 to 0.6), hinged about z at (0.5, 0): flow along
    /// −x, growing with the distance from the hinge.
    fn door() -> (Vec<[f64; 3]>, Vec<[f64; 3]>, Vec<bool>) {
        let mut p = Vec::new();
        let mut f = Vec::new();
        for i in 0..30 {
            for j in 0..10 {
                let y = 0.02 * i as f64;
                p.push([0.5, y, 0.8 + 0.05 * j as f64]);
                f.push([-y / 0.6, 0.0, 0.0]);
            }
        }
        let m = vec![true; p.len()];
        (p, f, m)
    }

    fn est(origin: [f64; 3]) -> ArticulationEstimate {
        ArticulationEstimate {
            kind: ArticulationType::Revolute,
            axis: Vector3::new(0.0, 0.0, 1.0),
            origin: Vector3::from(origin),
            points_used: 300,
            inlier_fraction: 1.0,
        }
    }

    #[test]
    fn when_the_origin_is_off_the_door_plane_expect_it_moved_back_onto_it() {
        let (p, f, m) = door();
        let e = est([0.58, 0.03, 1.0]);
        let a = align_origin_to_local_flow(&e, &p, &f, &m, &Vector3::new(0.5, 0.55, 1.0), 16);
        assert!((a.origin.x - 0.5).abs() < 1e-9, "{:?}", a.origin);
        // The component along the door (and along the axis) is left alone.
        assert!((a.origin.y - 0.03).abs() < 1e-9 && (a.origin.z - 1.0).abs() < 1e-9);
        assert_eq!(a.axis, e.axis);
    }

    #[test]
    fn when_the_origin_is_exact_or_k_is_zero_expect_no_change() {
        let (p, f, m) = door();
        let e = est([0.5, 0.0, 1.0]);
        let at = Vector3::new(0.5, 0.55, 1.0);
        assert_eq!(
            align_origin_to_local_flow(&e, &p, &f, &m, &at, 16).origin,
            e.origin
        );
        let off = est([0.6, 0.0, 1.0]);
        assert_eq!(align_origin_to_local_flow(&off, &p, &f, &m, &at, 0), off);
    }

    #[test]
    fn when_the_neighbourhood_has_no_flow_expect_no_change() {
        let (p, _, m) = door();
        let zero = vec![[0.0; 3]; p.len()];
        let e = est([0.6, 0.0, 1.0]);
        let at = Vector3::new(0.5, 0.3, 1.0);
        assert_eq!(align_origin_to_local_flow(&e, &p, &zero, &m, &at, 16), e);
    }
}
