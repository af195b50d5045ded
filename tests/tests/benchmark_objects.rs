//! Checks on generated benchmark instances, a property test over seeds per category: every
//! instance compiles in MuJoCo with the robot, rests stably, its target joint travels its range
//! under an applied force, and its part is visible from the default camera.
//!
//! `FLOWBOT_OBJECT_CASES` sets the instances per category (default 4; every instance with
//! `FLOWBOT_OBJECT_CASES=all`). Two instances of every training variant (training data only) go
//! through the same checks.

use flowbot_controller::JointCommand;
use flowbot_objects::JointType;
use flowbot_objects::benchmark::{Category, instance, variant_ids};
use flowbot_twin::{SceneConfig, Twin};

fn cases(c: Category) -> Vec<String> {
    let n = match std::env::var("FLOWBOT_OBJECT_CASES").as_deref() {
        Ok("all") => c.count(),
        Ok(s) => s.parse().unwrap_or(4).min(c.count()),
        Err(_) => 4.min(c.count()),
    };
    // Spread over the index range so both splits of a training category are covered.
    (0..n)
        .map(|k| k * (c.count() - 1) / (n.max(2) - 1))
        .map(|i| format!("{}-{i:04}", c.name()))
        .collect()
}

fn twin_for(id: &str) -> Twin {
    let mut cfg = SceneConfig::for_instance(id).unwrap_or_else(|e| panic!("{id}: {e}"));
    cfg.observation.crop_to_object = false;
    Twin::new(&cfg).unwrap_or_else(|e| panic!("{id} does not compile: {e}"))
}

/// Push the target joint with a constant generalised force toward its goal (or back to its start)
/// until it gets there or `seconds` pass; returns the fraction of the way from closed to open it
/// ends at.
fn push(twin: &mut Twin, k: usize, toward_open: bool, seconds: f64) -> f64 {
    let p = twin.parts()[k].clone();
    let dof = twin.model().jnt_dofadr()[p.joint_id] as usize;
    let dir = if p.open > p.closed { 1.0 } else { -1.0 };
    let sign = if toward_open { dir } else { -dir };
    let force = match p.joint_type {
        JointType::Revolute => 20.0,  // [N·m]
        JointType::Prismatic => 60.0, // [N]
    };
    let frac = |t: &Twin| (t.part_qpos(k) - p.closed) / (p.open - p.closed);
    let steps = (seconds / twin.timestep_s()) as usize;
    for _ in 0..steps {
        let f = frac(twin);
        if (toward_open && f >= 1.0) || (!toward_open && f <= 0.0) {
            break;
        }
        twin.data_mut().qfrc_applied_mut()[dof] = sign * force;
        twin.step().unwrap_or_else(|e| panic!("{}: {e}", p.name));
    }
    twin.data_mut().qfrc_applied_mut()[dof] = 0.0;
    frac(twin)
}

#[test]
fn when_instances_are_generated_expect_them_to_compile_rest_travel_and_be_seen() {
    let mut checked = 0;
    let variants = variant_ids(2);
    for ids in Category::ALL
        .into_iter()
        .map(cases)
        .chain(std::iter::once(variants))
    {
        for id in ids {
            let inst = instance(&id).unwrap();
            let mut twin = twin_for(&id);
            let k = twin.target_part();
            assert_eq!(twin.parts()[k].name, inst.entry.part, "{id}");
            // Visible: points on the target part from the default camera, closed.
            let obs = twin.observe().unwrap();
            let seen = obs.mask.iter().filter(|m| **m).count();
            assert!(
                seen >= 20,
                "{id}: only {seen} of {} points on the target part",
                obs.points.len()
            );
            // Rests: 5 s with the arm holding its start pose; nothing of the object moves.
            let base = twin.object_root_body();
            let b0 = twin.data().xpos()[base];
            let q0: Vec<f64> = (0..twin.parts().len()).map(|j| twin.part_qpos(j)).collect();
            twin.step_n(5000).unwrap_or_else(|e| panic!("{id}: {e}"));
            let b1 = twin.data().xpos()[base];
            let drift =
                ((b1[0] - b0[0]).powi(2) + (b1[1] - b0[1]).powi(2) + (b1[2] - b0[2]).powi(2))
                    .sqrt();
            assert!(drift < 1e-3, "{id}: base drifted {drift:.2e} m in 5 s");
            for (j, q) in q0.iter().enumerate() {
                let dq = (twin.part_qpos(j) - q).abs();
                assert!(
                    dq < 5e-3,
                    "{id}: part {} moved {dq:.2e} at rest",
                    twin.parts()[j].name
                );
            }
            // Travels: pushed open it reaches the goal; pushed closed it returns. The arm turns
            // away first (the part's sweep is the object's property, not the arm's pose).
            let mut q = twin.arm_qpos();
            q[0] = (q[0] + 1.6).min(3.0);
            twin.set_arm_qpos(&q).unwrap();
            twin.set_command(&JointCommand::hold(q, 0.02)).unwrap();
            let frac = push(&mut twin, k, true, 4.0);
            assert!(
                frac >= 0.98,
                "{id}: pushed open, the joint reached {:.0} % of the goal",
                100.0 * frac
            );
            let frac = push(&mut twin, k, false, 4.0);
            assert!(
                frac <= 0.02,
                "{id}: pushed closed, the joint stayed at {:.0} %",
                100.0 * frac
            );
            checked += 1;
        }
    }
    assert!(checked >= 21, "{checked} instances checked");
}
