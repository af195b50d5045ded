//! Contact selection from the predicted flow, restricted to points a parallel jaw can pinch.
//!
//! The masked part's points are fitted with a plane (PCA; normal oriented toward the camera). Points
//! that stand out of that plane by more than `handle_min_height_m` are handle candidates; without
//! a handle, points within `edge_band_m` of the part's extent along its largest-flow direction are
//! panel-edge candidates. Among the candidates, those whose flow is at least `strong_flow_fraction`
//! of the largest count as equally good for the motion, and the contact is the mean of the top-k of
//! them nearest their centroid. Along a handle bar the exact flow is uniform (the bar runs along
//! the hinge, or the part slides); a predicted flow often is not, and the default band (5 %) then
//! puts the contact towards one end of the bar. A wider band (0.8) centres it again; measured on
//! the benchmark with the shipped weights it trades categories rather than gaining (README). The
//! gripper approaches against the plane normal, with its jaws closing across the handle bar (or
//! across the panel). At an edge whose flow runs into the seen surface the pinch often closes on
//! nothing; the last such pinch goes on as a push with the closed fingertips ([`as_push`],
//! `push_into_surface`, on by default). `edge_from_side` (off) pinches an edge from beyond it,
//! within the part's plane.

use nalgebra::{Matrix3, Rotation3, SymmetricEigen, Vector3};
use serde::{Deserialize, Serialize};

/// Contact selection settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContactConfig {
    /// Mean of the top-k candidates by flow magnitude (1 = the max-flow point).
    pub top_k: usize,
    /// Minimum height above the part's plane for a handle point [m].
    pub handle_min_height_m: f64,
    /// Fewest handle points that make a handle.
    pub handle_min_points: usize,
    /// Width of the band at the part's far edge used when there is no handle [m].
    pub edge_band_m: f64,
    /// How far the grasp point sits behind the observed surface, along the line of sight [m].
    pub grasp_depth_m: f64,
    /// Candidates whose flow magnitude is at least this fraction of the largest count as equally
    /// good for the motion; the contact is taken among them nearest their centroid.
    pub strong_flow_fraction: f64,
    /// When the last pinch of an edge whose flow runs into the observed surface ([`as_push`])
    /// closes on nothing, push the surface with the closed fingertips instead of faulting.
    pub push_into_surface: bool,
    /// Least cosine between the contact's flow and the approach (into the surface) that makes an
    /// edge contact a push.
    pub push_min_cos: f64,
    /// Pinch an edge from the side: approach within the part's plane towards its inside, jaws
    /// across the panel (along its normal), instead of against the normal with the jaws in the
    /// plane. A push ([`as_push`]) keeps the approach against the normal.
    pub edge_from_side: bool,
    /// How far inside the edge the grasp site goes when pinching from the side [m].
    pub edge_overlap_m: f64,
}

impl Default for ContactConfig {
    fn default() -> Self {
        ContactConfig {
            top_k: 5,
            handle_min_height_m: 0.015,
            handle_min_points: 4,
            edge_band_m: 0.02,
            grasp_depth_m: 0.008,
            strong_flow_fraction: 0.95,
            push_into_surface: true,
            push_min_cos: 0.5,
            edge_from_side: false,
            edge_overlap_m: 0.01,
        }
    }
}

/// What is pinched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GraspFeature {
    /// A handle standing out of the part's surface.
    Handle,
    /// The part's edge.
    Edge,
    /// No pinch: the closed fingertips push on the surface, whose flow runs away from them.
    Push,
}

/// A selected contact with its grasp frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GraspCandidate {
    /// Observed contact point (mean of the top-k candidates) [m].
    pub contact: Vector3<f64>,
    /// Where the grasp site should go [m].
    pub grasp_point: Vector3<f64>,
    /// Unit approach direction (gripper +z): into the part.
    pub approach: Vector3<f64>,
    /// Unit jaw direction (gripper +y): the fingers close along it.
    pub jaw: Vector3<f64>,
    /// Flow at the contact (mean over the top-k).
    pub flow: Vector3<f64>,
    /// Handle or edge.
    pub feature: GraspFeature,
    /// Index of the max-flow candidate point.
    pub index: usize,
}

impl GraspCandidate {
    /// Gripper orientation (columns x, y = jaw, z = approach).
    pub fn rotation(&self) -> Rotation3<f64> {
        let x = self.jaw.cross(&self.approach);
        Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, self.jaw, self.approach]))
    }
}

/// How far the fingertips reach beyond the grasp site along the approach [m]: in
/// `robots/sawyer/sawyer.xml` the finger boxes end 0.0975 m from the gripper base (body at
/// 0.02 m, box centre 0.04 m, half-length 0.0375 m) and the grasp site is at 0.0825 m.
pub const FINGERTIP_BEYOND_SITE_M: f64 = 0.015;

/// An edge contact whose flow runs into the observed surface (cosine with the approach at least
/// `push_min_cos`; a door opened so far that the camera sees the face moving away from it) as a
/// push, with `push_into_surface`: feature [`GraspFeature::Push`] and the grasp site
/// [`FINGERTIP_BEYOND_SITE_M`] short of the observed contact, where the closed fingertips touch
/// it. The jaws, which close across the approach, often cannot reach around the panel at such
/// an edge; the controller goes on pushing when the last pinch there closes on nothing. Any other
/// candidate is returned unchanged.
pub fn as_push(g: &GraspCandidate, cfg: &ContactConfig) -> GraspCandidate {
    if g.feature != GraspFeature::Edge || !pushes_into(&g.flow, &g.approach, cfg) {
        return *g;
    }
    GraspCandidate {
        grasp_point: g.contact - g.approach * FINGERTIP_BEYOND_SITE_M,
        feature: GraspFeature::Push,
        ..*g
    }
}

/// Whether, with `push_into_surface`, a contact whose flow is `flow` runs into the surface
/// approached along `approach` (cosine at least `push_min_cos`): the edges [`as_push`] turns
/// into pushes.
fn pushes_into(flow: &Vector3<f64>, approach: &Vector3<f64>, cfg: &ContactConfig) -> bool {
    cfg.push_into_surface
        && flow
            .try_normalize(1e-9)
            .is_some_and(|f| f.dot(approach) >= cfg.push_min_cos)
}

/// Why no contact could be selected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContactError {
    /// Fewer than three usable masked points.
    #[error("contact: {0} masked points with finite flow; at least 3 needed")]
    TooFewPoints(usize),
    /// No point of the part has non-zero flow.
    #[error("contact: no masked point has non-zero flow")]
    ZeroFlow,
}

fn pca(points: &[Vector3<f64>]) -> (Vector3<f64>, Matrix3<f64>, Vector3<f64>) {
    let c = points.iter().sum::<Vector3<f64>>() / points.len() as f64;
    let mut cov = Matrix3::zeros();
    for p in points {
        let d = p - c;
        cov += d * d.transpose();
    }
    let e = SymmetricEigen::new(cov / points.len() as f64);
    (c, e.eigenvectors, e.eigenvalues)
}

/// Select the contact. `camera` orients the surface normal (it points toward the camera);
/// `reference` (current gripper orientation) picks between the two equivalent jaw directions.
pub fn select_contact(
    points: &[[f64; 3]],
    flow: &[[f64; 3]],
    mask: &[bool],
    camera: &Vector3<f64>,
    reference: &Rotation3<f64>,
    cfg: &ContactConfig,
) -> Result<GraspCandidate, ContactError> {
    select_contact_with_hint(points, flow, mask, camera, reference, cfg, None)
}

/// [`select_contact`] with a fallback direction for the handle bar, used when the observed handle
/// points are not clearly elongated (fewer than [`BAR_MIN_ELONGATION`] between the spreads along
/// their two main directions: a short bar seen from its end, or side faces of a narrow part mixed
/// in). For a revolute part the controller passes the inferred hinge axis: handles on doors,
/// lids and levers run along it.
pub fn select_contact_with_hint(
    points: &[[f64; 3]],
    flow: &[[f64; 3]],
    mask: &[bool],
    camera: &Vector3<f64>,
    reference: &Rotation3<f64>,
    cfg: &ContactConfig,
    bar_hint: Option<&Vector3<f64>>,
) -> Result<GraspCandidate, ContactError> {
    let idx: Vec<usize> = (0..points.len().min(flow.len()).min(mask.len()))
        .filter(|&i| {
            mask[i]
                && points[i]
                    .iter()
                    .chain(flow[i].iter())
                    .all(|x| x.is_finite())
        })
        .collect();
    if idx.len() < 3 {
        return Err(ContactError::TooFewPoints(idx.len()));
    }
    let pts: Vec<Vector3<f64>> = idx.iter().map(|&i| Vector3::from(points[i])).collect();
    let (c, vecs, vals) = plane_fit(&pts);
    let order = {
        let mut o = [0usize, 1, 2];
        o.sort_by(|a, b| vals[*a].total_cmp(&vals[*b]));
        o
    };
    let mut normal: Vector3<f64> = vecs.column(order[0]).into();
    if normal.dot(&(camera - c)) < 0.0 {
        normal = -normal;
    }
    let heights: Vec<f64> = pts.iter().map(|p| (p - c).dot(&normal)).collect();
    let mut sorted = heights.clone();
    sorted.sort_by(|a, b| a.total_cmp(b));
    let surface = sorted[sorted.len() / 2];
    let handle: Vec<usize> = (0..pts.len())
        .filter(|&j| heights[j] - surface > cfg.handle_min_height_m)
        .collect();
    let flow_of = |j: usize| Vector3::from(flow[idx[j]]);
    let (feature, mut cands) = if handle.len() >= cfg.handle_min_points {
        (GraspFeature::Handle, handle)
    } else {
        // Far edge: the band of points with the largest flow magnitude's extent.
        let fmax = (0..pts.len())
            .map(|j| flow_of(j).norm())
            .fold(0.0, f64::max);
        if fmax <= 0.0 {
            return Err(ContactError::ZeroFlow);
        }
        let jmax = (0..pts.len())
            .max_by(|a, b| flow_of(*a).norm().total_cmp(&flow_of(*b).norm()))
            .unwrap_or(0);
        (
            GraspFeature::Edge,
            (0..pts.len())
                .filter(|&j| (pts[j] - pts[jmax]).norm() < cfg.edge_band_m.max(1e-3) * 3.0)
                .collect(),
        )
    };
    cands.sort_by(|a, b| flow_of(*b).norm().total_cmp(&flow_of(*a).norm()));
    if flow_of(cands[0]).norm() <= 0.0 {
        return Err(ContactError::ZeroFlow);
    }
    // Candidates near the largest flow (by default within 5 %) are equally good for the motion
    // (for a prismatic part: all of them); among those take the k nearest their centroid, so
    // that the jaws close on the middle of the handle rather than on its end or a stand-off post.
    let fmax = flow_of(cands[0]).norm();
    let strong: Vec<usize> = cands
        .iter()
        .copied()
        .filter(|&j| flow_of(j).norm() >= cfg.strong_flow_fraction * fmax)
        .collect();
    let centre = strong.iter().map(|&j| pts[j]).sum::<Vector3<f64>>() / strong.len() as f64;
    let mut near = strong.clone();
    near.sort_by(|a, b| {
        (pts[*a] - centre)
            .norm()
            .total_cmp(&(pts[*b] - centre).norm())
    });
    let k = cfg.top_k.clamp(1, near.len());
    let top = &near[..k];
    let contact = top.iter().map(|&j| pts[j]).sum::<Vector3<f64>>() / k as f64;
    let fmean = top.iter().map(|&j| flow_of(j)).sum::<Vector3<f64>>() / k as f64;
    let approach = -normal;
    // Jaws close across the handle bar: the bar runs along the handle points' main direction.
    let bar_dir = if feature == GraspFeature::Handle && cands.len() >= 3 {
        // The bar near the contact only: other raised features of the part (a dial, a second
        // handle) would turn the principal direction.
        let near_contact: Vec<Vector3<f64>> = cands
            .iter()
            .map(|&j| pts[j])
            .filter(|p| (p - contact).norm() < BAR_FIT_RADIUS_M)
            .collect();
        let hp: Vec<Vector3<f64>> = if near_contact.len() >= 3 {
            near_contact
        } else {
            cands.iter().map(|&j| pts[j]).collect()
        };
        let (_, hv, hl) = pca(&hp);
        let mut o = [0usize, 1, 2];
        o.sort_by(|a, b| hl[*b].total_cmp(&hl[*a]));
        let pca_dir: Vector3<f64> = hv.column(o[0]).into();
        let hinted = bar_hint
            .filter(|_| hl[o[0]] < BAR_MIN_ELONGATION * hl[o[1]].max(0.0))
            .and_then(|h| (h - approach * h.dot(&approach)).try_normalize(1e-6));
        hinted.unwrap_or(pca_dir)
    } else {
        // Edge: the edge runs perpendicular to the flow within the plane.
        normal
            .cross(&fmean)
            .try_normalize(1e-12)
            .unwrap_or_else(|| vecs.column(order[2]).into())
    };
    let mut jaw = approach.cross(&bar_dir);
    jaw = jaw
        .try_normalize(1e-9)
        .unwrap_or_else(|| approach.cross(&Vector3::x()).normalize());
    // Of the two equivalent grasps (jaw, −jaw) keep the one nearer the current orientation.
    let ref_y: Vector3<f64> = reference.matrix().column(1).into();
    if jaw.dot(&ref_y) < 0.0 {
        jaw = -jaw;
    }
    // The observed points lie on the side of the handle facing the camera: its centre line is
    // about one bar radius further along the line of sight.
    let view = (contact - camera).try_normalize(1e-9).unwrap_or(approach);
    let grasp_point = contact + view * cfg.grasp_depth_m;
    // An edge pinched from the side: the approach runs in the plane from beyond the edge towards
    // the part's centre, the jaws close along the normal on both faces of the panel. An edge
    // that may end as a push keeps the approach against the normal.
    if feature == GraspFeature::Edge && cfg.edge_from_side && !pushes_into(&fmean, &approach, cfg) {
        let out = contact - c;
        if let Some(u) = (out - normal * out.dot(&normal)).try_normalize(1e-6) {
            let mut side_jaw = normal;
            if side_jaw.dot(&ref_y) < 0.0 {
                side_jaw = -side_jaw;
            }
            return Ok(GraspCandidate {
                contact,
                grasp_point: contact - u * cfg.edge_overlap_m,
                approach: -u,
                jaw: side_jaw,
                flow: fmean,
                feature,
                index: idx[cands[0]],
            });
        }
    }
    Ok(GraspCandidate {
        contact,
        grasp_point,
        approach,
        jaw,
        flow: fmean,
        feature,
        index: idx[cands[0]],
    })
}

/// Ratio of the variances along the handle points' first and second main directions below which
/// the bar direction is taken from the hint instead (a ratio of 9 is a 3:1 spread).
pub const BAR_MIN_ELONGATION: f64 = 9.0;

/// Handle points within this distance of the contact give the bar's direction [m].
const BAR_FIT_RADIUS_M: f64 = 0.12;

/// The part's plane: PCA of all points, then PCA again of the points within
/// `PLANE_INLIER_M` (5 cm, more than a handle's stand-off) of that first plane (median height), so
/// that a few points seen through a gap far behind the panel do not tilt it; then once more with
/// the points within `PLANE_SURFACE_M` (1 cm, less than a handle's stand-off) of the second plane,
/// so that a handle that makes up a large share of a small part's points does not tilt it either.
fn plane_fit(pts: &[Vector3<f64>]) -> (Vector3<f64>, Matrix3<f64>, Vector3<f64>) {
    const PLANE_INLIER_M: f64 = 0.05;
    const PLANE_SURFACE_M: f64 = 0.01;
    let mut fit = pca(pts);
    for band in [PLANE_INLIER_M, PLANE_SURFACE_M] {
        let (c, vecs, vals) = fit;
        let k = (0..3)
            .min_by(|a, b| vals[*a].total_cmp(&vals[*b]))
            .unwrap_or(0);
        let n: Vector3<f64> = vecs.column(k).into();
        let h: Vec<f64> = pts.iter().map(|p| (p - c).dot(&n)).collect();
        let mut sorted = h.clone();
        sorted.sort_by(|a, b| a.total_cmp(b));
        let med = sorted[sorted.len() / 2];
        let inliers: Vec<Vector3<f64>> = pts
            .iter()
            .zip(&h)
            .filter(|(_, v)| (*v - med).abs() < band)
            .map(|(p, _)| *p)
            .collect();
        if inliers.len() >= 10 && inliers.len() < pts.len() {
            fit = pca(&inliers);
        }
    }
    fit
}

/// Unit surface normal at point `i` from its 40 nearest masked neighbours (PCA; wide enough that a
/// handle does not dominate the part's surface), oriented toward
/// `camera`. `None` with fewer than three masked points.
pub fn surface_normal(
    points: &[[f64; 3]],
    mask: &[bool],
    i: usize,
    camera: &Vector3<f64>,
) -> Option<Vector3<f64>> {
    let c = Vector3::from(points[i]);
    let mut nb: Vec<Vector3<f64>> = (0..points.len())
        .filter(|&j| mask[j])
        .map(|j| Vector3::from(points[j]))
        .collect();
    if nb.len() < 3 {
        return None;
    }
    nb.sort_by(|a, b| (a - c).norm_squared().total_cmp(&(b - c).norm_squared()));
    nb.truncate(40);
    let (m, vecs, vals) = pca(&nb);
    let k = (0..3).min_by(|a, b| vals[*a].total_cmp(&vals[*b]))?;
    let mut n: Vector3<f64> = vecs.column(k).into();
    if n.dot(&(camera - m)) < 0.0 {
        n = -n;
    }
    n.try_normalize(1e-12)
}
