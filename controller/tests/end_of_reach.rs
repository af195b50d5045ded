//! At the end of reach the controller creeps on with shorter steps (`reach_creep_segments`),
//! then grasps the part anew while attempts are left (`regrasp_at_reach_end`), and releases it
//! at the edge of reach at last: a part pushed straight away from the robot until the arm is
//! stretched out.

mod common;

use flowbot_controller::perception::PerceptionInput;
use flowbot_controller::runtime::{ControllerConfig, Phase, TickStatus};

/// What one run did.
struct Outcome {
    /// Furthest reference x while holding the part [m].
    furthest_x: f64,
    /// Articulation segments planned.
    segments: usize,
    /// Grasps made anew.
    regrasps: usize,
    /// The phases in the order they came.
    phases: Vec<Phase>,
    /// Joint positions at each observation for a grasp [rad].
    observed_at: Vec<[f64; 7]>,
}

/// Run with `creeps` creeping segments and without regrasps at the end of reach.
fn run(creeps: usize) -> (f64, usize) {
    let o = run_with(ControllerConfig {
        reach_creep_segments: creeps,
        regrasp_at_reach_end: false,
        ..Default::default()
    });
    assert_eq!(o.regrasps, 0);
    (o.furthest_x, o.segments)
}

/// Run until the controller finishes (perfect tracking; the static panel comes back to where
/// it started for every new grasp).
fn run_with(cfg: ControllerConfig) -> Outcome {
    let (mut ctrl, mut state) = common::started(cfg);
    let (pts, mask) = common::panel_with_handle();
    let mut perception = common::UniformSlide([1.0, 0.0, 0.0]);
    let mut furthest_x = f64::NEG_INFINITY;
    let mut phases: Vec<Phase> = Vec::new();
    let mut observed_at = Vec::new();
    for _ in 0..400_000 {
        let (cmd, status, phase) = common::tick_recording(&mut ctrl, &state, &mut phases);
        match status {
            TickStatus::Fault(r) => {
                panic!("fault {r:?}: {:?}", ctrl.fault().map(|f| f.detail.clone()))
            }
            TickStatus::Done => break,
            TickStatus::NeedsService => {
                if phase == Phase::Observe {
                    observed_at.push(state.position_rad);
                }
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
    assert_eq!(ctrl.phase(), Phase::Done, "the run did not finish");
    Outcome {
        furthest_x,
        segments: ctrl.replans.iter().filter(|r| r.estimate.is_some()).count(),
        regrasps: ctrl.regrasps_done(),
        phases,
        observed_at,
    }
}

/// Run with `cfg`, expecting every attempt spent on a new grasp at the edge of reach, each one
/// released, backed off (or taken back to the start), observed, approached and grasped.
fn run_with_new_grasps(cfg: &ControllerConfig) -> Outcome {
    let o = run_with(cfg.clone());
    println!("{} regrasps, phases {:?}", o.regrasps, o.phases);
    assert_eq!(
        o.regrasps, cfg.max_regrasps,
        "every attempt goes to a new grasp at the edge of reach"
    );
    assert_eq!(
        common::occurrences(&o.phases, &common::NEW_GRASP),
        cfg.max_regrasps,
        "phases {:?}",
        o.phases
    );
    o
}

/// Every grasp of `o` pushed the part to the edge of reach of one grasp without new grasps.
fn assert_same_edge_of_reach(o: &Outcome, cfg: &ControllerConfig) {
    let (x_without, _) = run(cfg.reach_creep_segments);
    assert!(
        (o.furthest_x - x_without).abs() < cfg.prismatic_step_m,
        "each grasp pushes to the same edge of reach: {:.4} against {x_without:.4} m",
        o.furthest_x
    );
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

#[test]
fn when_the_edge_of_reach_is_met_with_attempts_left_expect_a_new_grasp_then_release() {
    assert!(ControllerConfig::default().regrasp_at_reach_end);
    // A step budget for three grasps' worth of pushing (21 steps each, creeping included).
    let cfg = ControllerConfig {
        max_steps: 100,
        ..Default::default()
    };
    let o = run_with_new_grasps(&cfg);
    // The last grasp is released at the edge of reach, and the run ends without a fault.
    assert_eq!(
        &o.phases[o.phases.len() - 3..],
        &[Phase::Release, Phase::Retreat, Phase::Done]
    );
    assert_same_edge_of_reach(&o, &cfg);
}

#[test]
fn when_no_back_off_tracks_at_the_edge_of_reach_expect_the_new_grasp_observed_from_the_start() {
    // A back-off of 4 m (2 m and 1 m tried after it) leaves the arm's reach from every grasp:
    // rather than a free motion from beside the released part, the arm goes back to its
    // activation configuration and observes there.
    let cfg = ControllerConfig {
        max_steps: 100,
        retreat_distance_m: 4.0,
        ..Default::default()
    };
    let o = run_with_new_grasps(&cfg);
    // The last release finds no back-off either and ends there.
    assert_eq!(
        &o.phases[o.phases.len() - 2..],
        &[Phase::Release, Phase::Done]
    );
    assert_eq!(o.observed_at.len(), 1 + cfg.max_regrasps);
    let start = &o.observed_at[0];
    for (k, q) in o.observed_at.iter().enumerate().skip(1) {
        let gap = common::max_joint_gap(q, start);
        assert!(
            gap < 1e-3,
            "new grasp {k} was observed {gap:.4} rad from the start configuration"
        );
    }
    assert_same_edge_of_reach(&o, &cfg);
}
