//! A small MJCF vocabulary for the procedural object families: bodies made of axis-aligned boxes,
//! capsules and cylinders, hinge and slide joints, and bar handles.
//!
//! Every name is prefixed with the object's name (`{name}/…`). All lengths [m], angles [rad].

use crate::model::{JointType, ObjectModel, PartSpec, Pose};

/// A 3-vector [m].
pub type V3 = [f64; 3];

/// Impedance of the joints' friction-loss constraint: close to 1 so that a part held by friction
/// does not creep (MuJoCo's default, 0.9, lets a light part held against a small load slide by
/// millimetres per second).
pub const FRICTION_SOLIMP: &str = "0.998 0.999 0.001";

fn fmt3(v: V3) -> String {
    format!("{} {} {}", v[0], v[1], v[2])
}

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// Visual and mass class of a geom.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Class {
    /// Carcass and structure.
    Body,
    /// A moving panel's face.
    Front,
    /// Handles (metal, denser).
    Handle,
}

impl Class {
    fn suffix(self) -> &'static str {
        match self {
            Class::Body => "obj",
            Class::Front => "front",
            Class::Handle => "handle",
        }
    }
}

/// Geometry of one geom.
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Box centred at `pos` with half sizes `half`.
    Box {
        /// Centre in the body frame.
        pos: V3,
        /// Half sizes.
        half: V3,
    },
    /// Capsule between two points.
    Capsule {
        /// One end of the segment.
        from: V3,
        /// Other end.
        to: V3,
        /// Radius.
        radius: f64,
    },
    /// Cylinder between two points.
    Cylinder {
        /// One end of the axis.
        from: V3,
        /// Other end.
        to: V3,
        /// Radius.
        radius: f64,
    },
}

/// One geom of a body.
#[derive(Debug, Clone, PartialEq)]
pub struct Geom {
    /// Local name (prefixed on output).
    pub name: String,
    /// Geometry.
    pub shape: Shape,
    /// Class.
    pub class: Class,
}

/// A hinge or slide joint at the body's origin.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Local name.
    pub name: String,
    /// Hinge or slide.
    pub kind: JointType,
    /// Unit axis in the body frame.
    pub axis: V3,
    /// Range (lower, upper) [rad] or [m].
    pub range: (f64, f64),
    /// Damping [N·m·s/rad] or [N·s/m].
    pub damping: f64,
    /// Friction loss [N·m] or [N].
    pub frictionloss: f64,
}

/// A body with its geoms, an optional joint and children.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Local name (the root body takes the object's name).
    pub name: String,
    /// Position in the parent frame.
    pub pos: V3,
    /// Joint connecting it to its parent.
    pub joint: Option<Joint>,
    /// Geoms.
    pub geoms: Vec<Geom>,
    /// Child bodies.
    pub children: Vec<Body>,
    /// Fraction of the body's weight carried by a counterbalance (MuJoCo `gravcomp`).
    pub gravcomp: f64,
}

impl Body {
    /// An empty body at `pos`.
    pub fn new(name: &str, pos: V3) -> Body {
        Body {
            name: name.into(),
            pos,
            joint: None,
            geoms: Vec::new(),
            children: Vec::new(),
            gravcomp: 0.0,
        }
    }

    /// Add a geom.
    fn push(&mut self, name: &str, shape: Shape, class: Class) -> &mut Self {
        self.geoms.push(Geom {
            name: name.into(),
            shape,
            class,
        });
        self
    }

    /// Add a box.
    pub fn boxg(&mut self, name: &str, pos: V3, half: V3, class: Class) -> &mut Self {
        self.push(name, Shape::Box { pos, half }, class)
    }

    /// Add a box spanning the corners `lo` and `hi`.
    pub fn span(&mut self, name: &str, lo: V3, hi: V3, class: Class) -> &mut Self {
        let pos = scale(add(lo, hi), 0.5);
        let half = [
            (hi[0] - lo[0]).abs() / 2.0,
            (hi[1] - lo[1]).abs() / 2.0,
            (hi[2] - lo[2]).abs() / 2.0,
        ];
        self.boxg(name, pos, half, class)
    }

    /// Add a capsule.
    pub fn capsule(
        &mut self,
        name: &str,
        from: V3,
        to: V3,
        radius: f64,
        class: Class,
    ) -> &mut Self {
        self.push(name, Shape::Capsule { from, to, radius }, class)
    }

    /// Add a cylinder.
    pub fn cylinder(
        &mut self,
        name: &str,
        from: V3,
        to: V3,
        radius: f64,
        class: Class,
    ) -> &mut Self {
        self.push(name, Shape::Cylinder { from, to, radius }, class)
    }

    /// Add a bar handle: a capsule of `length` along the unit vector `along`, `standoff` out of the
    /// surface point `at` along the unit outward normal `out`, on two square posts.
    #[allow(clippy::too_many_arguments)]
    pub fn bar_handle(
        &mut self,
        name: &str,
        at: V3,
        along: V3,
        out: V3,
        length: f64,
        radius: f64,
        standoff: f64,
    ) -> &mut Self {
        let c = add(at, scale(out, standoff));
        let a = add(c, scale(along, -length / 2.0));
        let b = add(c, scale(along, length / 2.0));
        self.capsule(name, a, b, radius, Class::Handle);
        for (i, s) in [-1.0, 1.0].iter().enumerate() {
            let foot = add(at, scale(along, s * (length / 2.0 - 0.01)));
            let mid = add(foot, scale(out, standoff / 2.0));
            // Post: standoff long along `out`, 12 mm square otherwise.
            let half = [
                (out[0].abs() * standoff / 2.0).max(0.006),
                (out[1].abs() * standoff / 2.0).max(0.006),
                (out[2].abs() * standoff / 2.0).max(0.006),
            ];
            self.boxg(&format!("{name}_post{i}"), mid, half, Class::Handle);
        }
        self
    }

    /// Mass [kg] and centre of mass (own frame) [m] of this body's subtree at joint value 0, with
    /// the look's densities (2,700 kg/m³ for handles).
    pub fn mass_properties(&self, look: &Look) -> (f64, V3) {
        let mut m = 0.0;
        let mut c = [0.0; 3];
        for g in &self.geoms {
            let rho = match g.class {
                Class::Handle => 2700.0,
                Class::Front => look.front_density_kg_m3,
                Class::Body => look.density_kg_m3,
            };
            let (v, p) = match &g.shape {
                Shape::Box { pos, half } => (8.0 * half[0] * half[1] * half[2], *pos),
                Shape::Capsule { from, to, radius } | Shape::Cylinder { from, to, radius } => {
                    let l = ((to[0] - from[0]).powi(2)
                        + (to[1] - from[1]).powi(2)
                        + (to[2] - from[2]).powi(2))
                    .sqrt();
                    (
                        std::f64::consts::PI * radius * radius * l,
                        scale(add(*from, *to), 0.5),
                    )
                }
            };
            m += rho * v;
            for k in 0..3 {
                c[k] += rho * v * p[k];
            }
        }
        for ch in &self.children {
            let (mc, cc) = ch.mass_properties(look);
            m += mc;
            for k in 0..3 {
                c[k] += mc * (cc[k] + ch.pos[k]);
            }
        }
        if m > 0.0 {
            c = scale(c, 1.0 / m);
        }
        (m, c)
    }

    /// Counterbalance a part that gravity would move (a hinge whose axis is not vertical, a slide
    /// that is not horizontal): `balance` of its weight is carried (MuJoCo `gravcomp`, like the
    /// springs of an oven door or a stay hinge) and the joint's friction loss is raised to
    /// `factor` × the largest remaining gravity load, so the part stays where it is left.
    pub fn hold_against_gravity(&mut self, look: &Look, balance: f64, factor: f64) {
        let (m, c) = self.mass_properties(look);
        let Some(j) = &mut self.joint else { return };
        let a = j.axis;
        let load = match j.kind {
            // Largest torque over the motion: weight × distance of the COM from the axis, times
            // the share of gravity that acts about the axis (|a × ẑ|).
            JointType::Revolute => {
                let horiz = (a[0] * a[0] + a[1] * a[1]).sqrt();
                let dot = c[0] * a[0] + c[1] * a[1] + c[2] * a[2];
                let perp = [c[0] - dot * a[0], c[1] - dot * a[1], c[2] - dot * a[2]];
                let r = (perp[0] * perp[0] + perp[1] * perp[1] + perp[2] * perp[2]).sqrt();
                m * 9.81 * r * horiz
            }
            JointType::Prismatic => m * 9.81 * a[2].abs(),
        };
        if load < 1e-9 {
            return;
        }
        j.frictionloss = j.frictionloss.max(factor * (1.0 - balance) * load);
        // The counterbalance acts on the whole moving subtree.
        fn set(b: &mut Body, g: f64) {
            b.gravcomp = g;
            for c in &mut b.children {
                set(c, g);
            }
        }
        set(self, balance);
    }

    /// Add a child body.
    pub fn child(&mut self, b: Body) -> &mut Self {
        self.children.push(b);
        self
    }

    fn names(&self, out: &mut Vec<String>) {
        out.push(self.name.clone());
        for c in &self.children {
            c.names(out);
        }
    }

    fn write(&self, prefix: &str, indent: usize, root: bool, x: &mut String) {
        let pad = " ".repeat(indent);
        let name = if root {
            prefix.to_string()
        } else {
            format!("{prefix}/{}", self.name)
        };
        if !root {
            let gc = if self.gravcomp > 0.0 {
                format!(" gravcomp=\"{}\"", self.gravcomp)
            } else {
                String::new()
            };
            x.push_str(&format!(
                "{pad}<body name=\"{name}\" pos=\"{}\"{gc}>\n",
                fmt3(self.pos)
            ));
        }
        if let Some(j) = &self.joint {
            let t = match j.kind {
                JointType::Revolute => "hinge",
                JointType::Prismatic => "slide",
            };
            x.push_str(&format!(
                "{pad}  <joint name=\"{prefix}/{}\" type=\"{t}\" axis=\"{}\" range=\"{} {}\" damping=\"{}\" frictionloss=\"{}\" solimpfriction=\"{FRICTION_SOLIMP}\"/>\n",
                j.name,
                fmt3(j.axis),
                j.range.0,
                j.range.1,
                j.damping,
                j.frictionloss
            ));
        }
        for g in &self.geoms {
            let class = format!("{prefix}/{}", g.class.suffix());
            let gname = format!("{prefix}/{}", g.name);
            let shape = match &g.shape {
                Shape::Box { pos, half } => format!(
                    "type=\"box\" pos=\"{}\" size=\"{}\"",
                    fmt3(*pos),
                    fmt3(*half)
                ),
                Shape::Capsule { from, to, radius } => format!(
                    "type=\"capsule\" fromto=\"{} {}\" size=\"{radius}\"",
                    fmt3(*from),
                    fmt3(*to)
                ),
                Shape::Cylinder { from, to, radius } => format!(
                    "type=\"cylinder\" fromto=\"{} {}\" size=\"{radius}\"",
                    fmt3(*from),
                    fmt3(*to)
                ),
            };
            x.push_str(&format!(
                "{pad}  <geom name=\"{gname}\" {shape} class=\"{class}\"/>\n"
            ));
        }
        for c in &self.children {
            c.write(prefix, indent + 2, false, x);
        }
        if !root {
            x.push_str(&format!("{pad}</body>\n"));
        }
    }
}

/// A movable part to declare: its short name, its body (local name) and the joint's goal value.
#[derive(Debug, Clone, PartialEq)]
pub struct PartDecl {
    /// Short name.
    pub name: String,
    /// Local body name.
    pub body: String,
    /// Local joint name.
    pub joint: String,
    /// Joint type.
    pub joint_type: JointType,
    /// Closed value.
    pub closed: f64,
    /// Open (goal) value.
    pub open: f64,
}

/// Material and mass settings of an object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Look {
    /// Density of the structure [kg/m³].
    pub density_kg_m3: f64,
    /// Effective density of the moving panels [kg/m³] (hollow or framed panels weigh much less
    /// than solid ones of the same outer size).
    pub front_density_kg_m3: f64,
    /// RGBA of the structure.
    pub body_rgba: [f64; 4],
    /// RGBA of the moving panels.
    pub front_rgba: [f64; 4],
}

impl Default for Look {
    fn default() -> Self {
        Look {
            density_kg_m3: 600.0,
            front_density_kg_m3: 400.0,
            body_rgba: [0.78, 0.66, 0.5, 1.0],
            front_rgba: [0.86, 0.8, 0.7, 1.0],
        }
    }
}

/// Emit an [`ObjectModel`]: `root` (geoms in the object's local frame: front toward −x, floor at
/// z = 0) placed at `pose`, raised by `stand_m` on a fixed stand when positive, with the declared
/// parts. Contacts between the object's own bodies are excluded (joint ranges keep parts in place).
pub fn finish(
    name: &str,
    mut root: Body,
    parts: &[PartDecl],
    pose: Pose,
    stand_m: f64,
    free_base: bool,
    look: Look,
) -> ObjectModel {
    let n = name;
    let mut x = String::new();
    let stand = if stand_m > 0.0 {
        // The stand is a separate fixed body so that a free-standing object rests on it.
        let (lo, hi) = footprint(&root);
        let half = [
            (hi[0] - lo[0]) / 2.0 + 0.03,
            (hi[1] - lo[1]) / 2.0 + 0.03,
            stand_m / 2.0,
        ];
        let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, stand_m / 2.0];
        format!(
            "<body name=\"{n}/stand\" pos=\"{}\" quat=\"{}\" childclass=\"{n}/obj\">\n  <geom name=\"{n}/stand_top\" type=\"box\" pos=\"{}\" size=\"{}\" rgba=\"0.45 0.45 0.48 1\"/>\n</body>\n",
            pose.pos_attr(),
            pose.quat_attr(),
            fmt3(c),
            fmt3(half)
        )
    } else {
        String::new()
    };
    x += &stand;
    let lifted = Pose {
        position_m: [
            pose.position_m[0],
            pose.position_m[1],
            pose.position_m[2] + stand_m.max(0.0),
        ],
        yaw_rad: pose.yaw_rad,
    };
    root.name = n.into();
    x += &format!(
        "<body name=\"{n}\" pos=\"{}\" quat=\"{}\" childclass=\"{n}/obj\">\n",
        lifted.pos_attr(),
        lifted.quat_attr()
    );
    if free_base {
        x += &format!("  <freejoint name=\"{n}/base_free\"/>\n");
    }
    root.write(n, 0, true, &mut x);
    x += "</body>\n";
    let mut bodies = Vec::new();
    root.names(&mut bodies);
    let full = |b: &String| {
        if b == n {
            n.to_string()
        } else {
            format!("{n}/{b}")
        }
    };
    let mut contact = String::new();
    for i in 0..bodies.len() {
        for j in i + 1..bodies.len() {
            contact += &format!(
                "<exclude body1=\"{}\" body2=\"{}\"/>\n",
                full(&bodies[i]),
                full(&bodies[j])
            );
        }
    }
    if stand_m > 0.0 {
        for b in &bodies {
            if b != n {
                contact += &format!("<exclude body1=\"{n}/stand\" body2=\"{}\"/>\n", full(b));
            }
        }
    }
    let rgba = |c: [f64; 4]| format!("{} {} {} {}", c[0], c[1], c[2], c[3]);
    let default_xml = format!(
        "<default class=\"{n}/obj\">\n  <geom contype=\"1\" conaffinity=\"3\" density=\"{}\" rgba=\"{}\" friction=\"0.8 0.005 0.0001\"/>\n  <default class=\"{n}/front\"><geom rgba=\"{}\" density=\"{}\"/></default>\n  <default class=\"{n}/handle\"><geom rgba=\"0.6 0.6 0.62 1\" density=\"2700\"/></default>\n</default>\n",
        look.density_kg_m3,
        rgba(look.body_rgba),
        rgba(look.front_rgba),
        look.front_density_kg_m3
    );
    ObjectModel {
        name: n.into(),
        root_body: n.into(),
        worldbody_xml: x,
        asset_xml: String::new(),
        contact_xml: contact,
        default_xml,
        parts: parts
            .iter()
            .map(|p| PartSpec {
                name: p.name.clone(),
                body: format!("{n}/{}", p.body),
                joint: format!("{n}/{}", p.joint),
                joint_type: p.joint_type,
                closed: p.closed,
                open: p.open,
            })
            .collect(),
    }
}

/// Axis-aligned footprint (x, y) of the root body's own geoms and its children's (ignores
/// joint motion).
fn footprint(root: &Body) -> (V3, V3) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    fn visit(b: &Body, off: V3, lo: &mut V3, hi: &mut V3) {
        let o = add(off, b.pos);
        for g in &b.geoms {
            let (a, c) = match &g.shape {
                Shape::Box { pos, half } => (
                    add(o, add(*pos, scale(*half, -1.0))),
                    add(o, add(*pos, *half)),
                ),
                Shape::Capsule { from, to, radius } | Shape::Cylinder { from, to, radius } => {
                    let mn = [from[0].min(to[0]), from[1].min(to[1]), from[2].min(to[2])];
                    let mx = [from[0].max(to[0]), from[1].max(to[1]), from[2].max(to[2])];
                    (add(o, add(mn, [-radius; 3])), add(o, add(mx, [*radius; 3])))
                }
            };
            for k in 0..3 {
                lo[k] = lo[k].min(a[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        for c in &b.children {
            visit(c, o, lo, hi);
        }
    }
    visit(root, [0.0; 3], &mut lo, &mut hi);
    (lo, hi)
}
