//! A contact without a handle whose flow runs into the observed surface (a door opened so far
//! that the camera sees its face moving away): when the last pinch there closes on nothing, the
//! closed fingertips go on pushing the face along its flow (`contact.push_into_surface`).

mod common;

use flowbot_controller::planning::{
    ContactConfig, FINGERTIP_BEYOND_SITE_M, GraspFeature, as_push, select_contact,
};
use flowbot_controller::runtime::{ControllerConfig, Phase, Reflex, TickStatus};
use nalgebra::{Rotation3, Vector3};

/// The panel of `common::panel_with_handle` without its handle bar (the plane x = 0.75 m).
fn bare_panel() -> (Vec<[f64; 3]>, Vec<bool>) {
    let (mut pts, _) = common::panel_with_handle();
    pts.retain(|p| p[0] > 0.74);
    let mask = vec![true; pts.len()];
    (pts, mask)
}

/// A door hinged about the vertical line x = 0.75, y = −0.2 whose points move along `sign`·x,
/// faster the further they are from the hinge.
fn door_flow(pts: &[[f64; 3]], sign: f64) -> Vec<[f64; 3]> {
    pts.iter()
        .map(|p| [sign * (p[1] + 0.2) / 0.41, 0.0, 0.0])
        .collect()
}

fn contact(sign: f64, cfg: &ContactConfig) -> flowbot_controller::planning::GraspCandidate {
    let (pts, mask) = bare_panel();
    select_contact(
        &pts,
        &door_flow(&pts, sign),
        &mask,
        &Vector3::from(common::CAMERA_M),
        &Rotation3::identity(),
        cfg,
    )
    .unwrap()
}

#[test]
fn when_an_edges_flow_runs_into_the_surface_expect_a_push_with_the_fingertips_at_the_contact() {
    let cfg = ContactConfig::default();
    assert!(cfg.push_into_surface);
    // The camera is on the −x side of the panel: a flow along +x runs into the seen face.
    let g = contact(1.0, &cfg);
    assert_eq!(g.feature, GraspFeature::Edge);
    assert!(g.approach.x > 0.9, "approach {:?}", g.approach);
    let p = as_push(&g, &cfg);
    assert_eq!(p.feature, GraspFeature::Push);
    let want = g.contact - g.approach * FINGERTIP_BEYOND_SITE_M;
    assert!((p.grasp_point - want).norm() < 1e-12, "{:?}", p.grasp_point);
    assert_eq!(
        (p.contact, p.approach, p.jaw),
        (g.contact, g.approach, g.jaw)
    );
    // Out of the surface (towards the camera): still an edge to pinch.
    let g = contact(-1.0, &cfg);
    assert_eq!(as_push(&g, &cfg).feature, GraspFeature::Edge);
    // The option off: an edge whatever the flow.
    let off = ContactConfig {
        push_into_surface: false,
        ..Default::default()
    };
    let g = contact(1.0, &off);
    assert_eq!(as_push(&g, &off), g);
    // A handle is pinched whatever the flow.
    let (pts, mask) = common::panel_with_handle();
    let h = select_contact(
        &pts,
        &door_flow(&pts, 1.0),
        &mask,
        &Vector3::from(common::CAMERA_M),
        &Rotation3::identity(),
        &cfg,
    )
    .unwrap();
    assert_eq!(h.feature, GraspFeature::Handle);
    assert_eq!(as_push(&h, &cfg), h);
}

struct Outcome {
    status: TickStatus,
    regrasps: usize,
    /// The feature of every grasp planned.
    features: Vec<GraspFeature>,
    /// Jaw command at the last tick of the first approach [m].
    jaw_at_approach_end_m: f64,
    /// Reference x at the start and at the end of the articulation [m].
    articulated_x_m: Option<(f64, f64)>,
}

/// Run on the bare panel moving along +x (a slide into the seen face). The jaws meet nothing:
/// the measured opening is the commanded one.
fn run(cfg: ControllerConfig) -> Outcome {
    let (mut ctrl, mut state) = common::started(cfg);
    let (pts, mask) = bare_panel();
    let mut perception = common::UniformSlide([1.0, 0.0, 0.0]);
    let mut out = Outcome {
        status: TickStatus::Running,
        regrasps: 0,
        features: Vec::new(),
        jaw_at_approach_end_m: f64::NAN,
        articulated_x_m: None,
    };
    for _ in 0..200_000 {
        let (cmd, status) = ctrl.tick(&state);
        out.status = status;
        match status {
            TickStatus::Fault(_) | TickStatus::Done => break,
            TickStatus::NeedsService => {
                common::serve(&mut ctrl, &state, &mut perception, &pts, &mask)
            }
            TickStatus::Running => {}
        }
        let x = ctrl.reference_pose().translation.x;
        match ctrl.phase() {
            Phase::Approach if ctrl.regrasps_done() == 0 => {
                out.jaw_at_approach_end_m = cmd.gripper_opening_m
            }
            Phase::Articulate => {
                let (x0, _) = out.articulated_x_m.unwrap_or((x, x));
                out.articulated_x_m = Some((x0, x));
            }
            _ => {}
        }
        state.time_s += 1e-3;
        state.position_rad = cmd.position_rad;
        state.velocity_rad_s = cmd.velocity_rad_s;
        state.gripper_opening_m = cmd.gripper_opening_m;
    }
    out.regrasps = ctrl.regrasps_done();
    out.features = ctrl
        .replans
        .iter()
        .filter_map(|r| r.grasp.map(|g| g.feature))
        .collect();
    out
}

#[test]
fn when_the_last_edge_pinch_closes_on_nothing_expect_the_surface_pushed_along_its_flow() {
    let cfg = ControllerConfig::default();
    let o = run(cfg.clone());
    assert_eq!(o.status, TickStatus::Done);
    // Every contact is the panel's edge, pinched with open jaws; the jaws close on nothing,
    // the new grasps are spent, and the last pinch goes on as a push (its record says so).
    let (last, earlier) = o.features.split_last().expect("grasps");
    assert_eq!(*last, GraspFeature::Push, "{:?}", o.features);
    assert!(
        earlier.iter().all(|f| *f == GraspFeature::Edge),
        "{:?}",
        o.features
    );
    assert_eq!(o.regrasps, cfg.max_regrasps);
    assert_eq!(o.features.len(), cfg.max_regrasps + 1);
    assert!(
        o.jaw_at_approach_end_m > 0.02,
        "jaw {} m",
        o.jaw_at_approach_end_m
    );
    let (x0, x1) = o.articulated_x_m.expect("the part was pushed");
    assert!(x1 > x0 + 0.1, "pushed from x {x0} to {x1} m");
    // Without pushing the last pinch ends in the `grasp_lost` reflex.
    let o = run(ControllerConfig {
        contact: ContactConfig {
            push_into_surface: false,
            ..Default::default()
        },
        ..Default::default()
    });
    assert!(
        matches!(o.status, TickStatus::Fault(Reflex::GraspLost { .. })),
        "status {:?}",
        o.status
    );
    assert_eq!(o.regrasps, cfg.max_regrasps);
    assert!(o.articulated_x_m.is_none());
}
