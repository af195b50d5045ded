//! Checks of a compiled scene before its first step: every placement, size and mass finite, and
//! no object geom interpenetrating the robot or the floor at the start state (the contact forces
//! of the first steps would move the part, and that motion would count as the robot's progress).

use mujoco_rs::prelude::*;

use crate::error::{Result, TwinError};
use crate::twin::Segment;

/// Deepest interpenetration accepted at the start state [m] between a robot geom and an object
/// geom, and between an object geom and the floor: 1 mm. Deeper overlaps are refused by
/// [`Twin::new`](crate::twin::Twin::new), since the contact forces of the first steps would move the object (and that
/// motion would count as the robot's progress). Resting contact (distance 0) and MuJoCo's soft
/// contact margins stay well inside it.
pub const START_PENETRATION_TOLERANCE_M: f64 = 1e-3;

/// Whether body `b` is `root` or lies in its subtree.
pub(crate) fn in_subtree(parent: &[i32], mut b: usize, root: usize) -> bool {
    loop {
        if b == root {
            return true;
        }
        if b == 0 {
            return false;
        }
        b = parent[b] as usize;
    }
}

/// A body's name for messages (`#id` when unnamed).
pub(crate) fn body_label(model: &MjModel, b: usize) -> String {
    match model.id_to_name(MjtObjBase::mjOBJ_BODY, b) {
        Some(n) if !n.is_empty() => n.to_string(),
        _ => format!("#{b}"),
    }
}

/// A geom's name for messages (`'name'`, or `#id` when unnamed).
fn geom_label(model: &MjModel, g: usize) -> String {
    match model.id_to_name(MjtObjBase::mjOBJ_GEOM, g) {
        Some(n) if !n.is_empty() => format!("'{n}'"),
        _ => format!("#{g}"),
    }
}

/// Refuse a compiled model with a non-finite geom, body, joint or site placement, size, mass or
/// default joint position, naming the element (MuJoCo only warns about them). Geoms come first:
/// a body's mass and centre of mass are computed from them.
pub(crate) fn check_model_finite(model: &MjModel, context: &str) -> Result<()> {
    let bad = |element: String, quantity: &'static str, values: &[f64]| -> Result<()> {
        match values.iter().find(|v| !v.is_finite()) {
            None => Ok(()),
            Some(&value) => Err(TwinError::ModelNotFinite {
                context: context.to_string(),
                element,
                quantity,
                value,
            }),
        }
    };
    let geom_body = model.geom_bodyid();
    for g in 0..model.ffi().ngeom as usize {
        let e = || {
            format!(
                "geom {} of body '{}'",
                geom_label(model, g),
                body_label(model, geom_body[g] as usize)
            )
        };
        bad(e(), "position (pos)", &model.geom_pos()[g])?;
        bad(e(), "orientation (quat)", &model.geom_quat()[g])?;
        bad(e(), "size", &model.geom_size()[g])?;
        bad(
            e(),
            "bounding radius (from its size or mesh)",
            &[model.geom_rbound()[g]],
        )?;
        bad(
            e(),
            "bounding box (from its size or mesh)",
            &model.geom_aabb()[g],
        )?;
    }
    for b in 0..model.ffi().nbody as usize {
        let e = || format!("body '{}'", body_label(model, b));
        bad(e(), "position (pos)", &model.body_pos()[b])?;
        bad(e(), "orientation (quat)", &model.body_quat()[b])?;
        bad(e(), "centre of mass (inertial pos)", &model.body_ipos()[b])?;
        bad(e(), "inertia frame (inertial quat)", &model.body_iquat()[b])?;
        bad(e(), "mass", &[model.body_mass()[b]])?;
        bad(e(), "inertia", &model.body_inertia()[b])?;
    }
    let jnt_body = model.jnt_bodyid();
    let qpos0 = model.qpos0();
    let adr = model.jnt_qposadr();
    let nq = qpos0.len();
    let njnt = model.ffi().njnt as usize;
    for j in 0..njnt {
        let e = || {
            format!(
                "joint '{}' of body '{}'",
                model
                    .id_to_name(MjtObjBase::mjOBJ_JOINT, j)
                    .unwrap_or("(unnamed)"),
                body_label(model, jnt_body[j] as usize)
            )
        };
        bad(e(), "anchor (pos)", &model.jnt_pos()[j])?;
        bad(e(), "axis", &model.jnt_axis()[j])?;
        bad(e(), "range", &model.jnt_range()[j])?;
        let start = (adr[j] as usize).min(nq);
        let end = if j + 1 < njnt {
            (adr[j + 1] as usize).min(nq)
        } else {
            nq
        };
        bad(
            e(),
            "default position (qpos0)",
            &qpos0[start..end.max(start)],
        )?;
    }
    for k in 0..model.ffi().nsite as usize {
        let e = || {
            format!(
                "site '{}'",
                model
                    .id_to_name(MjtObjBase::mjOBJ_SITE, k)
                    .unwrap_or("(unnamed)")
            )
        };
        bad(e(), "position (pos)", &model.site_pos()[k])?;
        bad(e(), "orientation (quat)", &model.site_quat()[k])?;
    }
    Ok(())
}

/// Refuse a start state in which an object geom penetrates a robot geom or the floor deeper
/// than [`START_PENETRATION_TOLERANCE_M`]. Every pair of colliding geoms (contype or
/// conaffinity set) whose bounding spheres meet is measured with MuJoCo's signed geom
/// distance, so overlaps between bodies that never generate contacts (the fixed pedestal and
/// a fixed object base) are found as well.
pub(crate) fn check_start_overlap(
    data: &mut MjData<Box<MjModel>>,
    geom_segment: &[Segment],
) -> Result<()> {
    let tol = START_PENETRATION_TOLERANCE_M;
    let model = data.model();
    let colliding = |g: usize| model.geom_contype()[g] != 0 || model.geom_conaffinity()[g] != 0;
    let select = |f: &dyn Fn(Segment) -> bool| -> Vec<usize> {
        (0..geom_segment.len())
            .filter(|&g| f(geom_segment[g]) && colliding(g))
            .collect()
    };
    let object = select(&|s| matches!(s, Segment::ObjectBase | Segment::Part(_)));
    let robot = select(&|s| s == Segment::Robot);
    let floor = model.name_to_id(MjtObjBase::mjOBJ_GEOM, "floor");
    let xpos = data.geom_xpos();
    let rbound = model.geom_rbound();
    let mut pairs = Vec::new();
    for &o in &object {
        for &r in &robot {
            let d2: f64 = (0..3).map(|i| (xpos[o][i] - xpos[r][i]).powi(2)).sum();
            if d2.sqrt() < rbound[o] + rbound[r] + tol {
                pairs.push((o, r));
            }
        }
    }
    // (signed distance, object geom, other geom, the other is the robot)
    let mut worst: Option<(f64, usize, usize, bool)> = None;
    for (o, r) in pairs {
        let d = data.geom_distance(r, o, 0.01, None);
        if d < -tol && worst.is_none_or(|w| d < w.0) {
            worst = Some((d, o, r, true));
        }
    }
    if worst.is_none()
        && let Some(floor) = floor
    {
        for &o in &object {
            let d = data.geom_distance(floor, o, 0.01, None);
            if d < -tol && worst.is_none_or(|w| d < w.0) {
                worst = Some((d, o, floor, false));
            }
        }
    }
    let Some((dist, o, other, is_robot)) = worst else {
        return Ok(());
    };
    let model = data.model();
    let gb = model.geom_bodyid();
    Err(TwinError::StartOverlap(Box::new(
        crate::error::StartOverlap {
            other: if is_robot { "the robot" } else { "the floor" },
            object_geom: geom_label(model, o),
            object_body: body_label(model, gb[o] as usize),
            other_geom: if is_robot {
                format!("robot geom {}", geom_label(model, other))
            } else {
                "geom 'floor'".into()
            },
            other_body: body_label(model, gb[other] as usize),
            depth_mm: -dist * 1e3,
            tolerance_mm: tol * 1e3,
        },
    )))
}
