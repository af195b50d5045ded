//! Movable-part archetypes shared by the families: vertical-hinge doors, drop-down doors, lids,
//! hanging levers, drawers, slides, lift-off lids and bails. Each returns the part's body, its declaration and the centre
//! of its handle bar in the parent frame at the closed state.

use crate::builder::{Body, Class, Joint, PartDecl, V3};
use crate::model::JointType;

use super::Rng;

/// Handle bar dimensions.
#[derive(Debug, Clone, Copy)]
pub struct Handle {
    /// Bar length [m].
    pub length: f64,
    /// Bar radius [m] (diameter well under the gripper's 41.7 mm stroke).
    pub radius: f64,
    /// Bar axis to panel surface [m].
    pub standoff: f64,
}

impl Handle {
    /// A seeded bar: length `lo..hi`, radius 8–11 mm, stand-off 30–38 mm.
    pub fn draw(r: &mut Rng, lo: f64, hi: f64) -> Handle {
        Handle {
            length: r.u(lo, hi),
            radius: r.u(0.008, 0.011),
            standoff: r.u(0.030, 0.038),
        }
    }
}

/// Joint dynamics.
#[derive(Debug, Clone, Copy)]
pub struct Dyn {
    /// Damping.
    pub damping: f64,
    /// Friction loss.
    pub frictionloss: f64,
}

impl Dyn {
    /// Seeded damping and friction for a hinge of a light part.
    pub fn hinge(r: &mut Rng) -> Dyn {
        Dyn {
            damping: r.u(0.2, 0.8),
            frictionloss: r.u(0.05, 0.3),
        }
    }

    /// Seeded damping and friction for a slide.
    pub fn slide(r: &mut Rng) -> Dyn {
        Dyn {
            damping: r.u(1.0, 3.0),
            frictionloss: r.u(0.3, 1.5),
        }
    }
}

/// A built part.
pub struct Part {
    /// Its body (add it to the parent).
    pub body: Body,
    /// Its declaration.
    pub decl: PartDecl,
    /// Handle bar centre in the parent frame, closed state [m].
    pub handle: V3,
}

fn joint(name: &str, kind: JointType, axis: V3, range: (f64, f64), d: Dyn) -> Joint {
    Joint {
        name: name.into(),
        kind,
        axis,
        range,
        damping: d.damping,
        frictionloss: d.frictionloss,
    }
}

/// A part's body at `pos` with its joint `{name}_joint` (range 0 … `upper`).
fn jointed(name: &str, pos: V3, kind: JointType, axis: V3, upper: f64, d: Dyn) -> Body {
    let mut b = Body::new(name, pos);
    b.joint = Some(joint(&format!("{name}_joint"), kind, axis, (0.0, upper), d));
    b
}

fn decl(name: &str, kind: JointType, open: f64) -> PartDecl {
    PartDecl {
        name: name.into(),
        body: name.into(),
        joint: format!("{name}_joint"),
        joint_type: kind,
        closed: 0.0,
        open,
    }
}

/// A door hinged on a vertical axis at its −y edge, standing in the plane x = `hinge[0]` (its back
/// face), `width` toward +y and `height` up from `hinge`; it opens toward −x. Vertical bar handle
/// 6 cm from the free edge at `handle_z` above the hinge.
#[allow(clippy::too_many_arguments)]
pub fn vertical_door(
    name: &str,
    hinge: V3,
    width: f64,
    height: f64,
    thick: f64,
    handle_z: f64,
    h: Handle,
    range: f64,
    goal: f64,
    d: Dyn,
) -> Part {
    let mut b = jointed(name, hinge, JointType::Revolute, [0.0, 0.0, 1.0], range, d);
    b.boxg(
        &format!("{name}_panel"),
        [-thick / 2.0, width / 2.0, height / 2.0],
        [thick / 2.0, width / 2.0, height / 2.0],
        Class::Front,
    );
    let at = [-thick, width - 0.06, handle_z];
    b.bar_handle(
        &format!("{name}_handle"),
        at,
        [0.0, 0.0, 1.0],
        [-1.0, 0.0, 0.0],
        h.length,
        h.radius,
        h.standoff,
    );
    Part {
        body: b,
        decl: decl(name, JointType::Revolute, goal),
        handle: [
            hinge[0] - thick - h.standoff,
            hinge[1] + width - 0.06,
            hinge[2] + handle_z,
        ],
    }
}

/// A door hinged on a horizontal axis (along y) at its bottom edge, standing in the plane
/// x = `hinge[0]` (back face), `width` across y centred on `hinge[1]`, `height` up; it opens
/// toward −x and down. Horizontal bar handle `handle_drop` below its top edge.
#[allow(clippy::too_many_arguments)]
pub fn dropdown_door(
    name: &str,
    hinge: V3,
    width: f64,
    height: f64,
    thick: f64,
    handle_drop: f64,
    h: Handle,
    range: f64,
    goal: f64,
    d: Dyn,
) -> Part {
    let mut b = jointed(name, hinge, JointType::Revolute, [0.0, -1.0, 0.0], range, d);
    b.boxg(
        &format!("{name}_panel"),
        [-thick / 2.0, 0.0, height / 2.0],
        [thick / 2.0, width / 2.0, height / 2.0],
        Class::Front,
    );
    b.bar_handle(
        &format!("{name}_handle"),
        [-thick, 0.0, height - handle_drop],
        [0.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
        h.length,
        h.radius,
        h.standoff,
    );
    Part {
        body: b,
        decl: decl(name, JointType::Revolute, goal),
        handle: [
            hinge[0] - thick - h.standoff,
            hinge[1],
            hinge[2] + height - handle_drop,
        ],
    }
}

/// A lid hinged on a horizontal axis (along y) at its back edge `hinge` (bottom face of the lid),
/// extending `depth` toward −x and `width` across y; opening lifts its front. Horizontal bar
/// handle on top, `handle_in` behind the front edge.
#[allow(clippy::too_many_arguments)]
pub fn lid(
    name: &str,
    hinge: V3,
    depth: f64,
    width: f64,
    thick: f64,
    handle_in: f64,
    h: Handle,
    range: f64,
    goal: f64,
    d: Dyn,
) -> Part {
    let mut b = jointed(name, hinge, JointType::Revolute, [0.0, 1.0, 0.0], range, d);
    b.boxg(
        &format!("{name}_panel"),
        [-depth / 2.0, 0.0, thick / 2.0],
        [depth / 2.0, width / 2.0, thick / 2.0],
        Class::Front,
    );
    b.bar_handle(
        &format!("{name}_handle"),
        [-depth + handle_in, 0.0, thick],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        h.length,
        h.radius,
        h.standoff,
    );
    Part {
        body: b,
        decl: decl(name, JointType::Revolute, goal),
        handle: [
            hinge[0] - depth + handle_in,
            hinge[1],
            hinge[2] + thick + h.standoff,
        ],
    }
}

/// A lever hanging down from a horizontal axis (along y) at `hinge`, `length` long, `width`
/// wide; opening swings its end toward −x and up. Horizontal bar handle near its end.
#[allow(clippy::too_many_arguments)]
pub fn lever(
    name: &str,
    hinge: V3,
    length: f64,
    width: f64,
    thick: f64,
    h: Handle,
    range: f64,
    goal: f64,
    d: Dyn,
) -> Part {
    let mut b = jointed(name, hinge, JointType::Revolute, [0.0, 1.0, 0.0], range, d);
    b.boxg(
        &format!("{name}_arm"),
        [-thick / 2.0, 0.0, -length / 2.0],
        [thick / 2.0, width / 2.0, length / 2.0],
        Class::Front,
    );
    b.cylinder(
        &format!("{name}_pivot"),
        [-thick / 2.0, -width / 2.0 - 0.01, 0.0],
        [-thick / 2.0, width / 2.0 + 0.01, 0.0],
        0.012,
        Class::Handle,
    );
    b.bar_handle(
        &format!("{name}_handle"),
        [-thick, 0.0, -length + 0.03],
        [0.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
        h.length,
        h.radius,
        h.standoff,
    );
    Part {
        body: b,
        decl: decl(name, JointType::Revolute, goal),
        handle: [
            hinge[0] - thick - h.standoff,
            hinge[1],
            hinge[2] - length + 0.03,
        ],
    }
}

/// A drawer sliding toward −x: an open box `box_size` (x, y, z) whose front face is the plane
/// x = `front[0]` (the front panel's back face), centred at y = `front[1]`, its bottom at
/// z = `front[2]`; a front panel `front_size` (y, z) centred on the box; horizontal bar handle.
#[allow(clippy::too_many_arguments)]
pub fn drawer(
    name: &str,
    front: V3,
    box_size: V3,
    front_size: (f64, f64),
    thick: f64,
    h: Handle,
    travel: f64,
    goal: f64,
    d: Dyn,
) -> Part {
    let (bx, by, bz) = (box_size[0], box_size[1], box_size[2]);
    let centre = [front[0] + bx / 2.0, front[1], front[2] + bz / 2.0];
    let mut b = jointed(
        name,
        centre,
        JointType::Prismatic,
        [-1.0, 0.0, 0.0],
        travel,
        d,
    );
    let t = thick / 2.0;
    let (hx, hy, hz) = (bx / 2.0, by / 2.0, bz / 2.0);
    b.span(
        &format!("{name}_bottom"),
        [-hx, -hy, -hz],
        [hx, hy, -hz + t],
        Class::Body,
    );
    b.span(
        &format!("{name}_left"),
        [-hx, -hy, -hz],
        [hx, -hy + t, hz],
        Class::Body,
    );
    b.span(
        &format!("{name}_right"),
        [-hx, hy - t, -hz],
        [hx, hy, hz],
        Class::Body,
    );
    b.span(
        &format!("{name}_back"),
        [hx - t, -hy, -hz],
        [hx, hy, hz],
        Class::Body,
    );
    let (fy, fz) = front_size;
    b.boxg(
        &format!("{name}_front"),
        [-hx - thick / 2.0, 0.0, 0.0],
        [thick / 2.0, fy / 2.0, fz / 2.0],
        Class::Front,
    );
    b.bar_handle(
        &format!("{name}_handle"),
        [-hx - thick, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
        h.length,
        h.radius,
        h.standoff,
    );
    Part {
        body: b,
        decl: decl(name, JointType::Prismatic, goal),
        handle: [centre[0] - hx - thick - h.standoff, centre[1], centre[2]],
    }
}

/// A panel sliding along `axis` (unit, in the y–z plane), `size` (y, z) with its back face in the
/// plane x = `centre[0]`; vertical bar handle on its front face, `handle_dy` from its centre.
#[allow(clippy::too_many_arguments)]
pub fn sliding_panel(
    name: &str,
    centre: V3,
    size: (f64, f64),
    thick: f64,
    axis: V3,
    handle_dy: f64,
    h: Handle,
    travel: f64,
    goal: f64,
    d: Dyn,
) -> Part {
    let mut b = jointed(name, centre, JointType::Prismatic, axis, travel, d);
    b.boxg(
        &format!("{name}_panel"),
        [-thick / 2.0, 0.0, 0.0],
        [thick / 2.0, size.0 / 2.0, size.1 / 2.0],
        Class::Front,
    );
    b.bar_handle(
        &format!("{name}_handle"),
        [-thick, handle_dy, 0.0],
        [0.0, 0.0, 1.0],
        [-1.0, 0.0, 0.0],
        h.length,
        h.radius,
        h.standoff,
    );
    Part {
        body: b,
        decl: decl(name, JointType::Prismatic, goal),
        handle: [
            centre[0] - thick - h.standoff,
            centre[1] + handle_dy,
            centre[2],
        ],
    }
}

/// A lid lifted straight up (+z): a plate `size` (x, y) with its bottom at `centre`, horizontal
/// bar handle on top across y.
#[allow(clippy::too_many_arguments)]
pub fn lift_lid(
    name: &str,
    centre: V3,
    size: (f64, f64),
    thick: f64,
    h: Handle,
    travel: f64,
    goal: f64,
    d: Dyn,
) -> Part {
    let mut b = jointed(
        name,
        centre,
        JointType::Prismatic,
        [0.0, 0.0, 1.0],
        travel,
        d,
    );
    b.boxg(
        &format!("{name}_plate"),
        [0.0, 0.0, thick / 2.0],
        [size.0 / 2.0, size.1 / 2.0, thick / 2.0],
        Class::Front,
    );
    b.bar_handle(
        &format!("{name}_handle"),
        [0.0, 0.0, thick],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        h.length,
        h.radius,
        h.standoff,
    );
    Part {
        body: b,
        decl: decl(name, JointType::Prismatic, goal),
        handle: [centre[0], centre[1], centre[2] + thick + h.standoff],
    }
}

/// The two ears on a round body's rim at y = ±`rad` that carry a bail's pivots: blocks
/// `2·half_x` × `2·half_y`, from `z.0` up to `z.1` [m].
pub fn bail_ears(b: &mut Body, rad: f64, half_x: f64, half_y: f64, z: (f64, f64)) {
    for (i, y) in [-1.0, 1.0].iter().enumerate() {
        b.span(
            &format!("ear{i}"),
            [-half_x, y * rad - half_y, z.0],
            [half_x, y * rad + half_y, z.1],
            Class::Body,
        );
    }
}

/// A bail: two arms pivoting at `pivot` on a horizontal axis (along y), `arm` out to each side,
/// joined by a bar `height` above the pivot, with a grip bar standing `h.standoff` out of the
/// bail's plane on its −x side. Upright at q = 0; the joint runs from lying toward +x (q =
/// `lying`, the closed state) to upright (q = 0, the open state). Body `{name}`, joint
/// `{name}_joint`.
pub fn bail(name: &str, pivot: V3, arm: f64, height: f64, lying: f64, h: Handle, d: Dyn) -> Part {
    let mut b = Body::new(name, pivot);
    b.joint = Some(joint(
        &format!("{name}_joint"),
        JointType::Revolute,
        [0.0, 1.0, 0.0],
        (0.0, lying),
        d,
    ));
    for (i, y) in [-1.0, 1.0].iter().enumerate() {
        b.capsule(
            &format!("{name}_arm{i}"),
            [0.0, y * arm, 0.0],
            [0.0, y * arm * 0.6, height],
            0.005,
            Class::Handle,
        );
    }
    b.capsule(
        &format!("{name}_bar"),
        [0.0, -arm * 0.6, height],
        [0.0, arm * 0.6, height],
        0.008,
        Class::Handle,
    );
    b.bar_handle(
        &format!("{name}_grip"),
        [-0.008, 0.0, height],
        [0.0, 1.0, 0.0],
        [-1.0, 0.0, 0.0],
        h.length,
        h.radius,
        h.standoff,
    );
    // Grip centre at q = lying: (−standoff − 0.008, 0, height) turned about +y by `lying`.
    let (s, c) = lying.sin_cos();
    let g = [-h.standoff - 0.008, 0.0, height];
    Part {
        body: b,
        decl: PartDecl {
            name: name.into(),
            body: name.into(),
            joint: format!("{name}_joint"),
            joint_type: JointType::Revolute,
            closed: lying,
            open: 0.0,
        },
        handle: [
            pivot[0] + c * g[0] + s * g[2],
            pivot[1],
            pivot[2] - s * g[0] + c * g[2],
        ],
    }
}

/// A [`carcass`] on the floor with its front closed too: a box open only at the top, as bins,
/// pots and chests are (the front panel is the geom `front`).
pub fn closed_box(b: &mut Body, depth: f64, width: f64, height: f64, t: f64) {
    carcass(b, "", depth, width, height, t, 0.0);
    b.span(
        "front",
        [-depth / 2.0, -width / 2.0, 0.0],
        [-depth / 2.0 + t, width / 2.0, height],
        Class::Body,
    );
}

/// Hollow rectangular carcass open at the front (x = −depth/2): back, sides, top and bottom panels
/// of thickness `t`, from z = `z0` to `z0 + height`.
pub fn carcass(b: &mut Body, prefix: &str, depth: f64, width: f64, height: f64, t: f64, z0: f64) {
    let (hd, hw) = (depth / 2.0, width / 2.0);
    let z1 = z0 + height;
    b.span(
        &format!("{prefix}back"),
        [hd - t, -hw, z0],
        [hd, hw, z1],
        Class::Body,
    );
    b.span(
        &format!("{prefix}left"),
        [-hd, -hw, z0],
        [hd, -hw + t, z1],
        Class::Body,
    );
    b.span(
        &format!("{prefix}right"),
        [-hd, hw - t, z0],
        [hd, hw, z1],
        Class::Body,
    );
    b.span(
        &format!("{prefix}top"),
        [-hd, -hw + t, z1 - t],
        [hd - t, hw - t, z1],
        Class::Body,
    );
    b.span(
        &format!("{prefix}bottom"),
        [-hd, -hw + t, z0],
        [hd - t, hw - t, z0 + t],
        Class::Body,
    );
}
