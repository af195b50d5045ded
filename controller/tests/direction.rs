//! `keep_opening_direction`: once the held part has moved, a prediction that turns round (a
//! flow predicted the wrong way on an opened part) does not close it again.

mod common;

use flowbot_controller::articulation::ArticulationType;
use flowbot_controller::perception::{Perception, PerceptionError, PerceptionInput, Prediction};
use flowbot_controller::runtime::{ControllerConfig, Phase, TickStatus};
use nalgebra::Vector3;

/// A pull along −x for the first `pulls` observations (the grasp's and the first segment's),
/// along +x after them; revolute about a vertical hinge 0.3 m to the +y side of each point
/// (so the hinge axis turns round with the flow), or prismatic.
struct TurnsRound {
    calls: usize,
    pulls: usize,
    kind: ArticulationType,
}

impl Perception for TurnsRound {
    fn predict(&mut self, input: &PerceptionInput<'_>) -> Result<Prediction, PerceptionError> {
        self.calls += 1;
        let sign = if self.calls <= self.pulls { -1.0 } else { 1.0 };
        let r = match self.kind {
            ArticulationType::Revolute => [0.0, 0.3, 0.0],
            ArticulationType::Prismatic => [0.0; 3],
        };
        Ok(Prediction {
            flow: vec![[sign, 0.0, 0.0]; input.points.len()],
            projection: vec![r; input.points.len()],
            kind: Some(self.kind),
        })
    }
    fn name(&self) -> &str {
        "turns_round"
    }
}

/// The reference position where each articulation segment of the first grasp was planned, and
/// where the run ended [m], for the controller `cfg` with perfect tracking of every command.
fn segment_starts(
    cfg: ControllerConfig,
    perception: &mut dyn Perception,
) -> (Vec<Vector3<f64>>, Vector3<f64>) {
    let (mut ctrl, mut state) = common::started(cfg);
    let (pts, mask) = common::panel_with_handle();
    let mut starts = Vec::new();
    for _ in 0..200_000 {
        let (cmd, status) = ctrl.tick(&state);
        match status {
            TickStatus::Fault(_) | TickStatus::Done => break,
            TickStatus::NeedsService => {
                let before = ctrl.replans.len();
                common::serve(&mut ctrl, &state, perception, &pts, &mask);
                if ctrl
                    .replans
                    .get(before)
                    .is_some_and(|r| r.phase == Phase::Replan)
                    && ctrl.regrasps_done() == 0
                {
                    starts.push(ctrl.reference_pose().translation.vector);
                }
            }
            TickStatus::Running => {}
        }
        common::track_perfectly(&mut state, &cmd);
    }
    (starts, ctrl.reference_pose().translation.vector)
}

/// Cosines between each segment's displacement and the next one's.
fn turns(starts: &[Vector3<f64>]) -> Vec<f64> {
    let d: Vec<Vector3<f64>> = starts.windows(2).map(|w| w[1] - w[0]).collect();
    d.windows(2)
        .map(|w| w[0].normalize().dot(&w[1].normalize()))
        .collect()
}

#[test]
fn when_the_prediction_turns_round_after_the_part_moved_expect_the_part_kept_opening() {
    assert!(ControllerConfig::default().keep_opening_direction);
    for kind in [ArticulationType::Prismatic, ArticulationType::Revolute] {
        // Pulled along −x by the first segment, then predicted along +x: with the option every
        // later segment goes on the way the first went (a pull, or the same sense of the arc).
        let mut p = TurnsRound {
            calls: 0,
            pulls: 2,
            kind,
        };
        let (starts, _) = segment_starts(ControllerConfig::default(), &mut p);
        assert!(starts.len() >= 3, "{kind:?}: segments from {starts:?}");
        assert!(starts[1].x < starts[0].x - 0.01, "{kind:?}: {starts:?}");
        let t = turns(&starts);
        assert!(t.iter().all(|c| *c > 0.5), "{kind:?}: turns {t:?}");
        // Off: the second segment pushes the part back along +x.
        let mut p = TurnsRound {
            calls: 0,
            pulls: 2,
            kind,
        };
        let off = ControllerConfig {
            keep_opening_direction: false,
            ..Default::default()
        };
        let (starts, _) = segment_starts(off, &mut p);
        assert!(starts.len() >= 3, "{kind:?}: segments from {starts:?}");
        let t = turns(&starts);
        assert!(t[0] < -0.5, "{kind:?}: turns {t:?}");
    }
}

#[test]
fn when_the_part_has_not_moved_yet_expect_the_first_prediction_followed() {
    // Predicted along +x from the start (no pull first): nothing has moved, so the first
    // segment follows the prediction, away from the robot.
    let mut p = TurnsRound {
        calls: 0,
        pulls: 0,
        kind: ArticulationType::Prismatic,
    };
    let (starts, end) = segment_starts(ControllerConfig::default(), &mut p);
    assert!(!starts.is_empty());
    assert!(
        end.x > starts[0].x + 0.01,
        "from {:?} to {end:?}",
        starts[0]
    );
}
