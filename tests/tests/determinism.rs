//! Same seed, two runs: bit-identical physics state and observations.

mod common;

use flowbot_controller::JointCommand;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn run(seed: u64) -> (Vec<u64>, Vec<u64>) {
    let mut twin = common::twin_with_part("door");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let q0 = twin.arm_qpos();
    for step in 0..1000 {
        if step % 100 == 0 {
            let q: [f64; 7] = std::array::from_fn(|i| q0[i] + rng.random_range(-0.15..0.15));
            twin.set_command(&JointCommand::hold(q, rng.random_range(0.0..0.02)))
                .unwrap();
        }
        twin.step().unwrap();
    }
    let qpos = twin.data().qpos().iter().map(|v| v.to_bits()).collect();
    let obs = twin.observe().unwrap();
    let cloud = obs
        .points
        .iter()
        .flatten()
        .chain(obs.labels.flow.iter().flatten())
        .map(|v| v.to_bits())
        .collect();
    (qpos, cloud)
}

#[test]
fn when_the_same_seeded_run_is_repeated_expect_bit_identical_qpos_after_1000_steps() {
    let (qa, ca) = run(11);
    let (qb, cb) = run(11);
    assert_eq!(qa, qb, "qpos differs between identical runs");
    assert_eq!(ca, cb, "observation differs between identical runs");
    let (qc, _) = run(12);
    assert_ne!(
        qa, qc,
        "a different seed should give a different trajectory"
    );
}
