//! At the end of reach the controller creeps on with shorter steps before it releases
//! (`reach_creep_segments`): a part pushed straight away from the robot until the arm is
//! stretched out.

mod common;

use flowbot_controller::perception::PerceptionInput;
use flowbot_controller::runtime::{ControllerConfig, TickStatus};

/// Run until the controller finishes (perfect tracking); returns the furthest reference x [m]
/// while holding the part and the number of articulation segments planned.
fn run(creeps: usize) -> (f64, usize) {
    let (mut ctrl, mut state) = common::started(ControllerConfig {
        reach_creep_segments: creeps,
        ..Default::default()
    });
    let (pts, mask) = common::panel_with_handle();
    let mut perception = common::UniformSlide([1.0, 0.0, 0.0]);
    let mut furthest_x = f64::NEG_INFINITY;
    for _ in 0..200_000 {
        let (cmd, status) = ctrl.tick(&state);
        match status {
            TickStatus::Fault(r) => {
                panic!("fault {r:?}: {:?}", ctrl.fault().map(|f| f.detail.clone()))
            }
            TickStatus::Done => break,
            TickStatus::NeedsService => {
                let input = PerceptionInput {
                    points: &pts,
                    mask: &mask,
                    camera_position: common::CAMERA_M,
                };
                ctrl.service(&state, &mut perception, Some(input)).unwrap();
            }
            TickStatus::Running => {}
        }
        if ctrl.steps_done() > 0 {
            furthest_x = furthest_x.max(ctrl.reference_pose().translation.x);
        }
        common::track_perfectly(&mut state, &cmd);
    }
    let segments = ctrl.replans.iter().filter(|r| r.estimate.is_some()).count();
    (furthest_x, segments)
}

#[test]
fn when_the_next_step_is_out_of_reach_expect_shorter_steps_up_to_the_edge_then_release() {
    let (x_without, segments_without) = run(0);
    let (x_with, segments_with) = run(3);
    let step_m = ControllerConfig::default().prismatic_step_m;
    println!(
        "furthest reference x: {x_without:.4} m in {segments_without} segments without creeping, \
         {x_with:.4} m in {segments_with} with"
    );
    assert!(
        x_with > x_without + 0.1 * step_m,
        "creeping reached x = {x_with:.4} m, without it {x_without:.4} m"
    );
    assert!(
        x_with < x_without + step_m,
        "the creep went a whole step further ({x_with:.4} against {x_without:.4} m): the full \
         step was reachable"
    );
    assert!(
        segments_with > segments_without && segments_with <= segments_without + 3,
        "{segments_with} segments with creeping, {segments_without} without"
    );
}
