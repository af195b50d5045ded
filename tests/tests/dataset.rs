//! FlowProjNet dataset generation through the real code path: a tiny dataset of benchmark
//! instances, read back and checked (shapes, masks, labels), resumed and regenerated.

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use flowbot_twin::dataset::format::{self, DatasetIndex, JOINT_PRISMATIC, Sample};
use flowbot_twin::dataset::view::{CameraPose, ViewJitter};
use flowbot_twin::dataset::{DatasetSplit, GeneratorSettings, generate};
use flowbot_twin::{SceneConfig, Twin};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn settings(threads: usize) -> GeneratorSettings {
    GeneratorSettings {
        samples_per_instance: 3,
        num_points: 400,
        seed: 11,
        splits: vec![DatasetSplit::Train],
        limit_instances: Some(2),
        threads,
        ..GeneratorSettings::default()
    }
}

/// Every file under `dir` (relative path → bytes).
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

fn v(a: [f32; 3]) -> Vector3<f64> {
    Vector3::new(a[0] as f64, a[1] as f64, a[2] as f64)
}

/// The labels agree with the stored articulation: feet of the projections lie on the axis, and
/// the axis recomputed from the labels alone (prismatic: the flow; revolute: Σ f_p × r_p, which
/// is ω‖r_p‖²/max‖ω × (p − v)‖ per point) is the stored one, opening sign included.
fn check_labels(s: &Sample) {
    let a = v(s.axis);
    let o = v(s.origin);
    let mut sum = Vector3::zeros();
    for i in 0..s.num_points() {
        if s.mask[i] == 0 {
            assert_eq!(s.flow[i], [0.0; 3], "flow off the part at point {i}");
            assert_eq!(s.projection[i], [0.0; 3], "projection off the part at {i}");
            continue;
        }
        let (p, f, r) = (v(s.points[i]), v(s.flow[i]), v(s.projection[i]));
        let off_axis = (p + r - o).cross(&a).norm();
        assert!(
            off_axis < 1e-4,
            "foot of point {i} is {off_axis:.2e} m off the axis"
        );
        if s.joint_type == JOINT_PRISMATIC {
            assert!((f - a).norm() < 1e-6, "prismatic flow {f:?} vs axis {a:?}");
        } else {
            assert!(
                f.dot(&a).abs() < 1e-4,
                "revolute flow along the axis at {i}"
            );
            assert!(f.norm() <= 1.0 + 1e-5, "flow longer than 1 at {i}");
            sum += f.cross(&r);
        }
    }
    if s.joint_type != JOINT_PRISMATIC {
        let angle = sum.normalize().dot(&a).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(angle < 0.1, "axis from the labels is {angle:.3}° off");
    }
}

#[test]
fn when_a_tiny_dataset_is_generated_expect_valid_labels_resume_without_writes_and_identical_reruns()
{
    let a = common::TempDir::new("dataset-a");
    let b = common::TempDir::new("dataset-b");
    let report = generate(&a.0, &settings(2), &|_| {}).unwrap();
    assert_eq!(report.instances.len(), 2);
    assert_eq!(report.failures().count(), 0);
    let ids: Vec<&str> = report
        .instances
        .iter()
        .map(|o| o.instance.id.as_str())
        .collect();
    // Round-robin over categories: the first instance of the first two training categories.
    assert_eq!(ids, ["stapler-0000", "trash_can-0000"]);

    let index = format::read_index(&a.0).unwrap();
    assert_eq!(index.num_points, 400);
    assert_eq!(index.seed, 11);
    assert_eq!(index.instances.len(), 552);
    assert_eq!(index.shards_of("train").count(), 2);
    assert_eq!(index.shards_of("val").count(), 0);
    let mut total = 0;
    for shard in &index.shards {
        let samples = format::read_shard(&DatasetIndex::shard_path(&a.0, shard)).unwrap();
        assert_eq!(samples.len(), shard.samples, "{}", shard.file);
        // Every attempted sample is either in the shard or counted as skipped.
        let outcome = report
            .instances
            .iter()
            .find(|o| {
                shard
                    .file
                    .ends_with(&format!("/{}.safetensors", o.instance.id))
            })
            .unwrap();
        assert_eq!(outcome.stats.samples, samples.len());
        assert_eq!(outcome.stats.failed, 0);
        assert_eq!(outcome.stats.samples + outcome.stats.skipped_few_points, 3);
        assert!(
            samples.len() >= 2,
            "{}: {} samples",
            shard.file,
            samples.len()
        );
        total += samples.len();
        for s in &samples {
            let info = &index.instances[s.instance as usize];
            assert_eq!(shard.file, format!("train/{}.safetensors", info.id));
            assert_eq!(s.joint_type, info.joint_type);
            assert_eq!(s.num_points(), 400);
            assert_eq!(s.mask.len(), 400);
            assert!(s.num_valid as usize <= 400 && s.num_valid > 0);
            assert!(s.part_points() >= 20, "{} part points", s.part_points());
            assert!(s.mask.contains(&0), "only part points in {}", info.id);
            assert!((0.0..=1.0).contains(&s.joint_fraction));
            s.validate().unwrap();
            check_labels(s);
        }
        // Openings and camera positions differ between the samples of an instance.
        assert_ne!(samples[0].joint_fraction, samples[1].joint_fraction);
        assert_ne!(samples[0].camera_position, samples[1].camera_position);
    }
    assert_eq!(total, index.samples_in("train"));
    assert!(total >= 4, "{total} samples");

    // The stored axis is the simulator's joint axis times the opening sign.
    let first = format::read_shard(&a.0.join("train/stapler-0000.safetensors")).unwrap();
    let twin = Twin::new(&SceneConfig::for_instance("stapler-0000").unwrap()).unwrap();
    let truth = twin.articulation_axis(twin.target_part());
    let expected = Vector3::from(truth.axis).normalize() * truth.opening_sign;
    assert!((v(first[0].axis) - expected).norm() < 1e-6);

    // Resuming writes nothing: every shard is kept, every file is the same.
    let before = files(&a.0);
    let stamp = |f: &str| std::fs::metadata(a.0.join(f)).unwrap().modified().unwrap();
    let t_shard = stamp("train/stapler-0000.safetensors");
    let again = generate(&a.0, &settings(2), &|_| {}).unwrap();
    assert!(again.instances.iter().all(|o| o.resumed));
    assert_eq!(again.fresh_samples().0, 0);
    assert_eq!(files(&a.0), before);
    assert_eq!(stamp("train/stapler-0000.safetensors"), t_shard);

    // The same seed on one thread gives the same bytes.
    generate(&b.0, &settings(1), &|_| {}).unwrap();
    assert_eq!(files(&b.0), before);

    // A truncated shard is regenerated, identically.
    let victim = a.0.join("train/trash_can-0000.safetensors");
    let bytes = std::fs::read(&victim).unwrap();
    std::fs::write(&victim, &bytes[..bytes.len() / 2]).unwrap();
    let repaired = generate(&a.0, &settings(2), &|_| {}).unwrap();
    assert_eq!(repaired.instances.iter().filter(|o| o.resumed).count(), 1);
    assert_eq!(files(&a.0), before);

    // Other settings in the same folder are refused.
    let mut other = settings(1);
    other.seed = 12;
    let e = generate(&a.0, &other, &|_| {}).unwrap_err();
    assert!(e.to_string().contains("seed"), "{e}");
}

#[test]
fn when_the_camera_is_moved_to_its_configured_pose_expect_the_same_camera_frame() {
    let mut twin = Twin::new(&SceneConfig::for_instance("microwave-0000").unwrap()).unwrap();
    twin.forward().unwrap();
    let (p0, r0) = twin.camera_pose();
    CameraPose::of(&twin.config().camera).apply(&mut twin);
    twin.forward().unwrap();
    let (p1, r1) = twin.camera_pose();
    assert!((p0 - p1).norm() < 1e-9);
    assert!((r0 - r1).norm() < 1e-6, "{r0} vs {r1}");
    // A drawn pose looks at the jittered point: the optical axis (−z) passes through it.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let base = CameraPose::of(&twin.config().camera);
    let pose = ViewJitter::default().draw(&base, &mut rng);
    assert_ne!(pose, base);
    pose.apply(&mut twin);
    twin.forward().unwrap();
    let (p, r) = twin.camera_pose();
    let to_target = (Vector3::from(pose.look_at_m) - p).normalize();
    let look = -r.column(2);
    assert!((look - to_target).norm() < 1e-6);
    assert!((p - Vector3::from(pose.position_m)).norm() < 1e-9);
}

#[test]
fn when_samples_are_drawn_with_the_arm_holding_the_handle_expect_it_to_hide_part_of_the_part() {
    let plan = |hold_probability: f64| GeneratorSettings {
        samples_per_instance: 6,
        num_points: 600,
        seed: 5,
        splits: vec![DatasetSplit::Train],
        hold_probability,
        ..GeneratorSettings::default()
    };
    let instance =
        flowbot_twin::dataset::plan(&plan(0.0), &flowbot_twin::dataset::instance_table())
            .into_iter()
            .find(|p| p.id == "microwave-0000")
            .unwrap();
    let free = flowbot_twin::dataset::instance_samples(&instance, &plan(0.0), &|| {}).unwrap();
    let held = flowbot_twin::dataset::instance_samples(&instance, &plan(1.0), &|| {}).unwrap();
    assert_eq!(free.held, 0);
    assert_eq!(held.held, 6, "every attempted sample is drawn held");
    assert_eq!(
        held.hold_failed, 0,
        "the microwave's handle is within reach"
    );
    // The same openings and camera poses; the arm at the handle hides some of the door.
    let points = |s: &flowbot_twin::dataset::InstanceSamples| -> usize {
        s.samples.iter().map(|x| x.part_points()).sum()
    };
    assert_eq!(free.samples.len(), held.samples.len());
    for (a, b) in free.samples.iter().zip(&held.samples) {
        assert_eq!(a.joint_fraction, b.joint_fraction);
        assert_eq!(a.camera_position, b.camera_position);
        check_labels(b);
    }
    assert!(
        points(&held) < points(&free),
        "door points: {} held, {} with the arm at its start pose",
        points(&held),
        points(&free)
    );
    // A probability outside [0, 1] is refused, naming the setting.
    let dir = common::TempDir::new("dataset-hold");
    let e = generate(&dir.0, &plan(1.5), &|_| {}).unwrap_err();
    assert!(e.to_string().contains("hold_probability"), "{e}");
}

#[test]
fn when_training_variants_are_added_expect_earlier_shards_kept_and_variant_labels_exact() {
    use flowbot_twin::dataset::{instance_samples, instance_table_with, plan};
    // The variants come after the benchmark's 552 instances, in the training split, and the
    // benchmark's positions do not move.
    let table = instance_table_with(2);
    let variants = flowbot_objects::benchmark::VARIANTS.len();
    assert_eq!(table.len(), 552 + 2 * variants);
    assert_eq!(table[..552], flowbot_twin::dataset::instance_table()[..]);
    assert_eq!(table[552].id, "storage_furniture+flap-0000");
    assert_eq!(table[552].category, "storage_furniture");
    assert!(table[552..].iter().all(|i| i.split == "train"));
    assert_eq!(table[554].joint_type, JOINT_PRISMATIC, "{}", table[554].id);

    // A dataset that grows by variant instances keeps its shards; one that shrinks is refused.
    let a = common::TempDir::new("dataset-variants");
    generate(&a.0, &settings(2), &|_| {}).unwrap();
    let before = files(&a.0.join("train"));
    let mut grown = settings(2);
    grown.variant_instances = 1;
    let again = generate(&a.0, &grown, &|_| {}).unwrap();
    assert!(again.instances.iter().all(|o| o.resumed));
    assert_eq!(files(&a.0.join("train")), before);
    assert_eq!(
        format::read_index(&a.0).unwrap().instances.len(),
        552 + variants
    );
    let e = generate(&a.0, &settings(2), &|_| {}).unwrap_err();
    assert!(e.to_string().contains("instance table"), "{e}");
    let mut too_many = settings(2);
    too_many.variant_instances = 1000;
    let e = generate(&a.0, &too_many, &|_| {}).unwrap_err();
    assert!(e.to_string().contains("variant_instances"), "{e}");

    // A chosen subset keeps the order of the variants' list; an unknown or repeated name is
    // refused, naming the field.
    let chosen = flowbot_twin::dataset::instance_table_of(
        1,
        &["kettle+bail".into(), "storage_furniture+flap".into()],
    );
    assert_eq!(chosen.len(), 552 + 2);
    assert_eq!(chosen[552].id, "storage_furniture+flap-0000");
    assert_eq!(chosen[553].id, "kettle+bail-0000");
    for bad in [vec!["kettle+spout"], vec!["kettle+bail", "kettle+bail"]] {
        let mut s = settings(2);
        s.variant_instances = 1;
        s.variants = bad.iter().map(|v| v.to_string()).collect();
        let e = generate(&a.0, &s, &|_| {}).unwrap_err().to_string();
        assert!(e.contains("'variants'"), "{e}");
    }

    // The variants' samples carry their own motion: the flap, the bail and the compact lid turn
    // about horizontal axes, the kettle's and the bin's lids slide up.
    let mut s = settings(1);
    s.samples_per_instance = 2;
    s.limit_instances = None;
    s.variant_instances = 1;
    let planned = plan(&s, &instance_table_with(1));
    for (id, prismatic) in [
        ("storage_furniture+flap-0000", false),
        ("kettle+lift-0000", true),
        ("kettle+bail-0000", false),
        ("laptop+compact-0000", false),
        ("trash_can+lift-0000", true),
    ] {
        let p = planned.iter().find(|p| p.id == id).unwrap();
        assert_eq!(p.split, DatasetSplit::Train);
        let out = instance_samples(p, &s, &|| {}).unwrap();
        assert!(!out.samples.is_empty(), "{id}: no samples");
        for x in &out.samples {
            assert_eq!(x.joint_type == JOINT_PRISMATIC, prismatic, "{id}");
            x.validate().unwrap();
            check_labels(x);
            if prismatic {
                assert!(x.axis[2] > 0.99, "{id}: lift axis {:?}", x.axis);
            } else {
                assert!(x.axis[2].abs() < 0.01, "{id}: hinge axis {:?}", x.axis);
            }
        }
    }
}
