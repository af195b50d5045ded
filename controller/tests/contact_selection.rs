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
