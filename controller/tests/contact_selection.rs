//! Contact selection on a handle whose predicted flow is not uniform along the bar, as a learned
//! flow often is: the jaws should still close on the middle of the bar, not near its end.

mod common;

use flowbot_controller::planning::contact::GraspFeature;
use flowbot_controller::planning::{ContactConfig, select_contact};
use nalgebra::{Rotation3, Vector3};

/// Bar of `common::panel_with_handle`: from y = −0.09 to y = 0.081 [m].
const BAR_Y_M: (f64, f64) = (-0.09, 0.081);

/// Flow towards the robot (−x); on the bar its magnitude falls by 10 % from one end to the
/// other, on the panel it is half that.
fn graded_flow(pts: &[[f64; 3]]) -> Vec<[f64; 3]> {
    pts.iter()
        .map(|p| {
            let on_bar = p[0] < 0.74;
            let m = if on_bar {
                1.0 - 0.1 * (p[1] - BAR_Y_M.0) / (BAR_Y_M.1 - BAR_Y_M.0)
            } else {
                0.5
            };
            [-m, 0.0, 0.0]
        })
        .collect()
}

fn contact_y(strong_flow_fraction: f64) -> f64 {
    let (pts, mask) = common::panel_with_handle();
    let flow = graded_flow(&pts);
    let cfg = ContactConfig {
        strong_flow_fraction,
        ..Default::default()
    };
    let g = select_contact(
        &pts,
        &flow,
        &mask,
        &Vector3::from(common::CAMERA_M),
        &Rotation3::identity(),
        &cfg,
    )
    .unwrap();
    assert_eq!(g.feature, GraspFeature::Handle);
    g.contact.y
}

#[test]
fn when_the_flow_falls_along_the_bar_and_the_band_is_wide_expect_the_contact_near_the_bars_middle()
{
    let middle = 0.5 * (BAR_Y_M.0 + BAR_Y_M.1);
    let y = contact_y(0.8);
    assert!(
        (y - middle).abs() < 0.01,
        "contact y {y}, bar middle {middle}"
    );
}

#[test]
fn when_only_the_top_five_percent_of_the_flow_counts_expect_the_contact_pulled_towards_the_end() {
    let middle = 0.5 * (BAR_Y_M.0 + BAR_Y_M.1);
    let y = contact_y(ContactConfig::default().strong_flow_fraction);
    assert!(
        y < middle - 0.03,
        "contact y {y}: expected towards the strong end"
    );
}

#[test]
fn when_an_edge_is_pinched_from_the_side_expect_an_in_plane_approach_and_jaws_along_the_normal() {
    // The panel without its bar, hinged at its y = −0.2 m side and pulled towards the camera
    // (−x), so the contact is on the far edge (y = 0.2 m) and is not a push.
    let (mut pts, _) = common::panel_with_handle();
    pts.retain(|p| p[0] > 0.74);
    let mask = vec![true; pts.len()];
    let flow: Vec<[f64; 3]> = pts
        .iter()
        .map(|p| [-(p[1] + 0.2) / 0.41, 0.0, 0.0])
        .collect();
    let camera = Vector3::from(common::CAMERA_M);
    let pick = |edge_from_side| {
        let cfg = ContactConfig {
            edge_from_side,
            ..Default::default()
        };
        select_contact(&pts, &flow, &mask, &camera, &Rotation3::identity(), &cfg).unwrap()
    };
    assert!(!ContactConfig::default().edge_from_side);
    let face = pick(false);
    assert_eq!(face.feature, GraspFeature::Edge);
    assert!(face.approach.x > 0.99, "approach {:?}", face.approach);
    let side = pick(true);
    assert_eq!(side.feature, GraspFeature::Edge);
    assert_eq!(side.contact, face.contact);
    assert!(side.contact.y > 0.15, "contact {:?}", side.contact);
    // From beyond the far edge towards the panel's middle (from the contact towards the
    // centroid, so a little downwards too), within its plane; the jaws close across the panel.
    assert!(side.approach.x.abs() < 1e-6, "approach {:?}", side.approach);
    assert!(side.approach.y < -0.9, "approach {:?}", side.approach);
    assert!(side.jaw.x.abs() > 0.99, "jaw {:?}", side.jaw);
    let overlap = ContactConfig::default().edge_overlap_m;
    assert!((side.grasp_point - (side.contact + side.approach * overlap)).norm() < 1e-9);
    // A right-handed gripper frame.
    let r = side.rotation();
    assert!((r.matrix().determinant() - 1.0).abs() < 1e-9);
}
