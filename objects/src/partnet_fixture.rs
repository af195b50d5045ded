//! A PartNet-Mobility-style object folder written by the project itself (no downloaded data): a
//! small cabinet with one revolute door (with a vertical bar handle) and one prismatic drawer
//! (with a horizontal bar handle), for tests of the URDF loader ([`crate::urdf`]).
//!
//! The folder follows PartNet-Mobility's layout and conventions:
//!
//! ```text
//! mobility.urdf          links base, link_0 (door), link_1 (drawer), link_2 (carcass);
//!                        joints joint_0 (revolute), joint_1 (prismatic), joint_2 (fixed)
//! textured_objs/*.obj    one closed box mesh per panel, bar or post (original-1.obj …)
//! meta.json              model category and ids
//! semantics.txt          "link_k joint-kind label" per link
//! ```
//!
//! Meshes are written in the object's frame (y up, the front facing +z, the bounding box centred on
//! the origin); `joint_2` turns it z-up with PartNet's `rpy="π/2 0 −π/2"`, after which the front
//! faces −x like the built-in cabinet. Each moving link's frame sits on its joint axis (the joint
//! `origin`), and its visuals carry the opposite offset, so the meshes stay in the object frame.
//! Collision elements repeat the visual ones.

use std::f64::consts::FRAC_PI_2;
use std::fmt::Write as _;
use std::path::Path;

use crate::model::Pose;

/// The door's revolute joint.
pub const FIXTURE_DOOR_JOINT: &str = "joint_0";
/// The drawer's prismatic joint.
pub const FIXTURE_DRAWER_JOINT: &str = "joint_1";
/// The fixed joint between `base` and the carcass.
pub const FIXTURE_FIXED_JOINT: &str = "joint_2";
/// The door's child link.
pub const FIXTURE_DOOR_LINK: &str = "link_0";
/// The drawer's child link.
pub const FIXTURE_DRAWER_LINK: &str = "link_1";
/// Door opening range upper limit [rad] (lower is 0).
pub const FIXTURE_DOOR_RANGE_RAD: f64 = FRAC_PI_2;
/// Drawer travel upper limit [m] (lower is 0).
pub const FIXTURE_DRAWER_TRAVEL_M: f64 = 0.25;
/// Carcass width, height, depth [m].
pub const FIXTURE_SIZE_M: [f64; 3] = [0.50, 0.70, 0.40];

/// Where to put the fixture: the built-in cabinet's place in front of the robot, lifted so that the
/// carcass (centred on the URDF origin, like PartNet's normalised meshes) stands 1 mm above the
/// floor.
pub fn fixture_pose() -> Pose {
    let mut p = crate::CabinetParams::default().pose;
    p.position_m[2] = FIXTURE_SIZE_M[1] / 2.0 + 0.001;
    p
}

/// A closed box mesh (8 vertices, 12 outward-facing triangles) as OBJ text.
fn box_obj(lo: [f64; 3], hi: [f64; 3]) -> String {
    let mut s = String::from("# flowbot PartNet-style fixture: one closed box\n");
    for k in 0..8 {
        let c = |axis: usize| {
            if k & (1 << axis) != 0 {
                hi[axis]
            } else {
                lo[axis]
            }
        };
        let _ = writeln!(s, "v {} {} {}", c(0), c(1), c(2));
    }
    // Faces as corner-bit quads; each is wound so its normal points out of the box.
    let quads: [([usize; 4], usize, bool); 6] = [
        ([0, 2, 6, 4], 0, false),
        ([1, 5, 7, 3], 0, true),
        ([0, 4, 5, 1], 1, false),
        ([2, 3, 7, 6], 1, true),
        ([0, 1, 3, 2], 2, false),
        ([4, 6, 7, 5], 2, true),
    ];
    let corner = |k: usize| -> [f64; 3] {
        std::array::from_fn(|a| if k & (1 << a) != 0 { hi[a] } else { lo[a] })
    };
    for (q, axis, positive) in quads {
        let (a, b, c) = (corner(q[0]), corner(q[1]), corner(q[2]));
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let outward = (n[axis] > 0.0) == positive;
        let mut idx = q.map(|k| k + 1);
        if !outward {
            idx.reverse();
        }
        let _ = writeln!(s, "f {} {} {}", idx[0], idx[1], idx[2]);
        let _ = writeln!(s, "f {} {} {}", idx[0], idx[2], idx[3]);
    }
    s
}

struct Part {
    label: &'static str,
    lo: [f64; 3],
    hi: [f64; 3],
}

fn part(label: &'static str, lo: [f64; 3], hi: [f64; 3]) -> Part {
    Part { label, lo, hi }
}

/// Write the fixture folder into `dir` (created if needed): `mobility.urdf`,
/// `textured_objs/original-*.obj`, `meta.json`, `semantics.txt`.
pub fn write_partnet_fixture(dir: &Path) -> std::io::Result<()> {
    let [w, h, d] = FIXTURE_SIZE_M;
    let t = 0.018;
    let (hw, hh, hd) = (w / 2.0, h / 2.0, d / 2.0);
    let y_div = hh - 2.0 * t - 0.16; // bottom of the divider panel
    // Carcass (link_2).
    let carcass = vec![
        part("back", [-hw, -hh, -hd], [hw, hh, -hd + t]),
        part("side_left", [-hw, -hh, -hd + t], [-hw + t, hh, hd]),
        part("side_right", [hw - t, -hh, -hd + t], [hw, hh, hd]),
        part("top", [-hw + t, hh - t, -hd + t], [hw - t, hh, hd]),
        part("bottom", [-hw + t, -hh, -hd + t], [hw - t, -hh + t, hd]),
        part(
            "divider",
            [-hw + t, y_div, -hd + t],
            [hw - t, y_div + t, hd],
        ),
    ];
    // Fronts stand 1 mm proud of the carcass (full overlay, 4 mm reveal at the divider).
    let (zf0, zf1) = (hd + 0.001, hd + 0.001 + t);
    let (so, bar) = (0.035, 0.01); // handle stand-off (bar axis to front), bar half-width
    let door_y = [-hh + 0.004, y_div + t / 2.0 - 0.002];
    let hinge = [hw - 0.002, (door_y[0] + door_y[1]) / 2.0, zf0];
    let (xh, yh) = (-hw + 0.052, door_y[1] - 0.09);
    let door = vec![
        part(
            "door_panel",
            [-hw + 0.002, door_y[0], zf0],
            [hw - 0.002, door_y[1], zf1],
        ),
        part(
            "door_handle_bar",
            [xh - bar, yh - 0.07, zf1 + so - bar],
            [xh + bar, yh + 0.07, zf1 + so + bar],
        ),
        part(
            "door_handle_post",
            [xh - 0.006, yh - 0.066, zf1],
            [xh + 0.006, yh - 0.054, zf1 + so - bar],
        ),
        part(
            "door_handle_post",
            [xh - 0.006, yh + 0.054, zf1],
            [xh + 0.006, yh + 0.066, zf1 + so - bar],
        ),
    ];
    let front_y = [y_div + t / 2.0 + 0.002, hh - 0.002];
    let yd = (front_y[0] + front_y[1]) / 2.0;
    let (bx, t2) = (hw - t - 0.005, t / 2.0);
    let (by0, by1) = (y_div + t + 0.002, y_div + t + 0.142);
    let (bz0, bz1) = (-hd + t + 0.01, zf0);
    let drawer = vec![
        part(
            "drawer_front",
            [-hw + 0.002, front_y[0], zf0],
            [hw - 0.002, front_y[1], zf1],
        ),
        part("drawer_bottom", [-bx, by0, bz0], [bx, by0 + t2, bz1]),
        part("drawer_side", [-bx, by0 + t2, bz0], [-bx + t2, by1, bz1]),
        part("drawer_side", [bx - t2, by0 + t2, bz0], [bx, by1, bz1]),
        part(
            "drawer_back",
            [-bx + t2, by0 + t2, bz0],
            [bx - t2, by1, bz0 + t2],
        ),
        part(
            "drawer_handle_bar",
            [-0.09, yd - bar, zf1 + so - bar],
            [0.09, yd + bar, zf1 + so + bar],
        ),
        part(
            "drawer_handle_post",
            [-0.086, yd - 0.006, zf1],
            [-0.074, yd + 0.006, zf1 + so - bar],
        ),
        part(
            "drawer_handle_post",
            [0.074, yd - 0.006, zf1],
            [0.086, yd + 0.006, zf1 + so - bar],
        ),
    ];

    let objs = dir.join("textured_objs");
    std::fs::create_dir_all(&objs)?;
    let mut k = 0;
    let mut link_xml = |name: &str, parts: &[Part], offset: [f64; 3]| -> std::io::Result<String> {
        let mut x = format!("\t<link name=\"{name}\">\n");
        for p in parts {
            k += 1;
            let file = format!("original-{k}.obj");
            std::fs::write(objs.join(&file), box_obj(p.lo, p.hi))?;
            let origin = format!(
                "<origin xyz=\"{} {} {}\"/>",
                offset[0], offset[1], offset[2]
            );
            let geometry = format!(
                "<geometry>\n\t\t\t\t<mesh filename=\"textured_objs/{file}\"/>\n\t\t\t</geometry>"
            );
            let _ = write!(
                x,
                "\t\t<visual name=\"{}-{k}\">\n\t\t\t{origin}\n\t\t\t{geometry}\n\t\t</visual>\n",
                p.label
            );
            let _ = write!(
                x,
                "\t\t<collision>\n\t\t\t{origin}\n\t\t\t{geometry}\n\t\t</collision>\n"
            );
        }
        x += "\t</link>\n";
        Ok(x)
    };
    let neg = hinge.map(|v| -v);
    let link_0 = link_xml("link_0", &door, neg)?;
    let link_1 = link_xml("link_1", &drawer, [0.0; 3])?;
    let link_2 = link_xml("link_2", &carcass, [0.0; 3])?;
    let urdf = format!(
        r#"<?xml version="1.0" ?>
<robot name="partnet_flowbot_fixture">
	<link name="base"/>
{link_0}	<joint name="joint_0" type="revolute">
		<origin xyz="{} {} {}"/>
		<axis xyz="0 1 0"/>
		<child link="link_0"/>
		<parent link="link_2"/>
		<limit lower="0" upper="{}"/>
	</joint>
{link_1}	<joint name="joint_1" type="prismatic">
		<origin xyz="0 0 0"/>
		<axis xyz="0 0 1"/>
		<child link="link_1"/>
		<parent link="link_2"/>
		<limit lower="0" upper="{}"/>
	</joint>
{link_2}	<joint name="joint_2" type="fixed">
		<origin rpy="1.570796326794897 0 -1.570796326794897" xyz="0 0 0"/>
		<child link="link_2"/>
		<parent link="base"/>
	</joint>
</robot>
"#,
        hinge[0], hinge[1], hinge[2], FIXTURE_DOOR_RANGE_RAD, FIXTURE_DRAWER_TRAVEL_M
    );
    std::fs::write(dir.join("mobility.urdf"), urdf)?;
    std::fs::write(
        dir.join("meta.json"),
        "{\"model_cat\": \"StorageFurniture\", \"model_id\": \"flowbot-fixture\", \"anno_id\": \"0\", \"version\": \"1\", \"source\": \"written by flowbot_objects::partnet_fixture\"}\n",
    )?;
    std::fs::write(
        dir.join("semantics.txt"),
        "link_0 hinge door\nlink_1 slider drawer\nlink_2 static frame\n",
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn when_a_box_mesh_is_written_expect_outward_faces() {
        let text = box_obj([0.0, 0.0, 0.0], [1.0, 2.0, 3.0]);
        let v: Vec<[f64; 3]> = text
            .lines()
            .filter_map(|l| l.strip_prefix("v "))
            .map(|l| {
                let n: Vec<f64> = l.split(' ').map(|x| x.parse().unwrap()).collect();
                [n[0], n[1], n[2]]
            })
            .collect();
        // Signed volume of the closed surface: positive when every face points outward.
        let mut vol = 0.0;
        for f in text.lines().filter_map(|l| l.strip_prefix("f ")) {
            let i: Vec<usize> = f
                .split(' ')
                .map(|x| x.parse::<usize>().unwrap() - 1)
                .collect();
            let (a, b, c) = (v[i[0]], v[i[1]], v[i[2]]);
            vol += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                + a[2] * (b[0] * c[1] - b[1] * c[0]))
                / 6.0;
        }
        assert!((vol - 6.0).abs() < 1e-12, "signed volume {vol}");
    }
}
