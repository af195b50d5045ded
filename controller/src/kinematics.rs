//! Serial kinematic chain from the world frame to one site: forward kinematics and the geometric
//! Jacobian, composed exactly the way MuJoCo composes body frames so that both agree to round-off.

use nalgebra::{Isometry3, Matrix6xX, Translation3, UnitQuaternion, Vector3};
use roxmltree::Node;

use crate::error::DescriptionError;
use crate::mjcf::Mjcf;

/// Joint types a serial chain can contain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum JointKind {
    /// Rotation about `axis` through `anchor` [rad].
    Revolute,
    /// Translation along `axis` [m].
    Prismatic,
}

/// One joint of the chain, expressed in the frame of the body that carries it.
#[derive(Debug, Clone)]
pub struct ChainJoint {
    /// Joint name in the description.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Unit axis in the body frame.
    pub axis: Vector3<f64>,
    /// Anchor (joint `pos`) in the body frame [m].
    pub anchor: Vector3<f64>,
    /// Position range (lower, upper) [rad] or [m].
    pub range: (f64, f64),
}

/// One body on the path: its fixed offset from the parent body, then its joints.
#[derive(Debug, Clone)]
pub struct ChainLink {
    /// Body name.
    pub body: String,
    /// Body frame relative to the parent body frame at zero joint positions.
    pub offset: Isometry3<f64>,
    /// Joints of this body, in document order.
    pub joints: Vec<ChainJoint>,
}

/// Errors from evaluating the chain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// The joint vector has the wrong length.
    #[error("kinematics: expected {expected} joint positions, got {got}")]
    WrongLength {
        /// Number of chain joints.
        expected: usize,
        /// Length passed.
        got: usize,
    },
    /// A joint position is NaN or infinite.
    #[error("kinematics: joint position q[{index}] ({name}) is not finite: {value}")]
    NotFinite {
        /// Index in the joint vector.
        index: usize,
        /// Joint name.
        name: String,
        /// The value.
        value: f64,
    },
}

/// A serial chain from the world to a tip site.
#[derive(Debug, Clone)]
pub struct KinematicChain {
    links: Vec<ChainLink>,
    tip: Isometry3<f64>,
    tip_name: String,
    joint_names: Vec<String>,
}

/// The motion of joint `j` at position `q` in its body's frame.
fn joint_motion(j: &ChainJoint, q: f64) -> Isometry3<f64> {
    match j.kind {
        JointKind::Revolute => {
            // `axis` is unit length (checked when parsed): no normalisation here.
            let r = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_unchecked(j.axis), q);
            // Rotate about the anchor: T(a) R T(-a).
            Isometry3::from_parts(Translation3::from(j.anchor - r * j.anchor), r)
        }
        JointKind::Prismatic => {
            Isometry3::from_parts(Translation3::from(j.axis * q), UnitQuaternion::identity())
        }
    }
}

impl KinematicChain {
    /// Build the chain from the world body to site `site` in an MJCF description.
    pub fn from_mjcf(mjcf: &Mjcf<'_>, site: &str) -> Result<Self, DescriptionError> {
        let site_node = mjcf
            .find("site", site)
            .ok_or_else(|| DescriptionError::UnknownName {
                source_name: mjcf.source_name().to_string(),
                kind: "site",
                name: site.to_string(),
            })?;
        let tip = mjcf.local_frame(site_node)?;
        // Walk up to the worldbody collecting bodies.
        let mut bodies: Vec<Node<'_, '_>> = Vec::new();
        let mut cur = site_node.parent_element();
        while let Some(n) = cur {
            match n.tag_name().name() {
                "body" => bodies.push(n),
                "worldbody" => break,
                "frame" => {
                    return Err(mjcf.unsupported(
                        n,
                        "<frame>",
                        "fold the frame into its child bodies' pos/quat",
                    ));
                }
                other => {
                    return Err(mjcf.unsupported(
                        n,
                        other,
                        "sites must sit inside bodies under <worldbody>",
                    ));
                }
            }
            cur = n.parent_element();
        }
        bodies.reverse();
        let mut links = Vec::with_capacity(bodies.len());
        let mut joint_names = Vec::new();
        for body in bodies {
            let offset = mjcf.local_frame(body)?;
            let mut joints = Vec::new();
            for j in body
                .children()
                .filter(|n| n.has_tag_name("joint") || n.has_tag_name("freejoint"))
            {
                if j.has_tag_name("freejoint") {
                    return Err(mjcf.unsupported(
                        j,
                        "freejoint",
                        "a serial chain cannot contain a free joint",
                    ));
                }
                let kind = match mjcf.attr(j, "type").unwrap_or("hinge") {
                    "hinge" => JointKind::Revolute,
                    "slide" => JointKind::Prismatic,
                    other => {
                        return Err(mjcf.unsupported(
                            j,
                            &format!("type=\"{other}\""),
                            "only hinge and slide joints form a serial chain",
                        ));
                    }
                };
                let name = j
                    .attribute("name")
                    .ok_or_else(|| mjcf.bad_attr(j, "name", "chain joints must be named".into()))?
                    .to_string();
                let anchor = match mjcf.attr(j, "pos") {
                    Some(t) => {
                        let p = mjcf.parse_array::<3>(j, "pos", t)?;
                        Vector3::new(p[0], p[1], p[2])
                    }
                    None => Vector3::zeros(),
                };
                let range = match mjcf.attr(j, "range") {
                    Some(t) => {
                        let r = mjcf.parse_array::<2>(j, "range", t)?;
                        if r[0] >= r[1] {
                            return Err(mjcf.bad_attr(
                                j,
                                "range",
                                format!("lower {} is not below upper {}", r[0], r[1]),
                            ));
                        }
                        (r[0], r[1])
                    }
                    None => {
                        return Err(mjcf.bad_attr(j, "range", "chain joints need a range".into()));
                    }
                };
                joint_names.push(name.clone());
                joints.push(ChainJoint {
                    name,
                    kind,
                    axis: mjcf.axis(j)?,
                    anchor,
                    range,
                });
            }
            links.push(ChainLink {
                body: Mjcf::name_of(body),
                offset,
                joints,
            });
        }
        Ok(KinematicChain {
            links,
            tip,
            tip_name: site.to_string(),
            joint_names,
        })
    }

    /// Number of joints (degrees of freedom) in the chain.
    pub fn dof(&self) -> usize {
        self.joint_names.len()
    }

    /// Joint names in chain order.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Name of the tip site.
    pub fn tip_name(&self) -> &str {
        &self.tip_name
    }

    /// Bodies on the path, root first.
    pub fn links(&self) -> &[ChainLink] {
        &self.links
    }

    /// Iterate over chain joints in order.
    pub fn joints(&self) -> impl Iterator<Item = &ChainJoint> {
        self.links.iter().flat_map(|l| l.joints.iter())
    }

    fn check(&self, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() != self.dof() {
            return Err(KinematicsError::WrongLength {
                expected: self.dof(),
                got: q.len(),
            });
        }
        if let Some((index, &value)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(KinematicsError::NotFinite {
                index,
                name: self.joint_names[index].clone(),
                value,
            });
        }
        Ok(())
    }

    /// Visit every joint with its world axis, world anchor and index; returns the tip pose.
    /// No heap allocation.
    fn walk(
        &self,
        q: &[f64],
        mut visit: impl FnMut(usize, JointKind, Vector3<f64>, Vector3<f64>),
    ) -> Isometry3<f64> {
        let mut frame = Isometry3::identity();
        let mut i = 0;
        for link in &self.links {
            frame *= link.offset;
            for j in &link.joints {
                let axis_w = frame.rotation * j.axis;
                let anchor_w = frame * nalgebra::Point3::from(j.anchor);
                visit(i, j.kind, axis_w, anchor_w.coords);
                frame *= joint_motion(j, q[i]);
                i += 1;
            }
        }
        frame * self.tip
    }

    /// World frame of every body on the path (root first, as [`Self::links`]) with its joints
    /// applied, written into `out` (cleared first).
    pub fn body_frames_into(
        &self,
        q: &[f64],
        out: &mut Vec<Isometry3<f64>>,
    ) -> Result<(), KinematicsError> {
        self.check(q)?;
        out.clear();
        let mut frame = Isometry3::identity();
        let mut i = 0;
        for link in &self.links {
            frame *= link.offset;
            for j in &link.joints {
                frame *= joint_motion(j, q[i]);
                i += 1;
            }
            out.push(frame);
        }
        Ok(())
    }

    /// Pose of the tip site in the world frame.
    pub fn forward(&self, q: &[f64]) -> Result<Isometry3<f64>, KinematicsError> {
        self.check(q)?;
        Ok(self.walk(q, |_, _, _, _| {}))
    }

    /// Geometric Jacobian of the tip site in the world frame: rows 0–2 linear velocity [m/s per
    /// unit joint rate], rows 3–5 angular velocity [rad/s per unit joint rate]. Writes into `out`
    /// (6 × dof) without allocating and returns the tip pose.
    pub fn jacobian_into(
        &self,
        q: &[f64],
        out: &mut Matrix6xX<f64>,
    ) -> Result<Isometry3<f64>, KinematicsError> {
        self.check(q)?;
        assert_eq!(
            out.ncols(),
            self.dof(),
            "jacobian_into: output has {} columns, chain has {} joints",
            out.ncols(),
            self.dof()
        );
        // One pass: each column holds the joint's world anchor (rows 0–2) and axis (rows 3–5)
        // until the tip is known; then the linear rows become axis × (tip − anchor).
        let tip = self.walk(q, |i, kind, axis, anchor| {
            let lin = match kind {
                JointKind::Revolute => anchor,
                JointKind::Prismatic => axis,
            };
            let ang = match kind {
                JointKind::Revolute => axis,
                JointKind::Prismatic => Vector3::zeros(),
            };
            for r in 0..3 {
                out[(r, i)] = lin[r];
                out[(r + 3, i)] = ang[r];
            }
        });
        let p_tip = tip.translation.vector;
        let mut i = 0;
        for link in &self.links {
            for j in &link.joints {
                if j.kind == JointKind::Revolute {
                    let anchor = Vector3::new(out[(0, i)], out[(1, i)], out[(2, i)]);
                    let axis = Vector3::new(out[(3, i)], out[(4, i)], out[(5, i)]);
                    let lin = axis.cross(&(p_tip - anchor));
                    for r in 0..3 {
                        out[(r, i)] = lin[r];
                    }
                }
                i += 1;
            }
        }
        Ok(tip)
    }

    /// Geometric Jacobian (allocating convenience form of [`Self::jacobian_into`]).
    pub fn jacobian(&self, q: &[f64]) -> Result<Matrix6xX<f64>, KinematicsError> {
        let mut j = Matrix6xX::zeros(self.dof());
        self.jacobian_into(q, &mut j)?;
        Ok(j)
    }
}
