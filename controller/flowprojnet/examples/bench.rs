//! Timing of FlowProjNet: the neighbourhood geometry of one cloud, inference per observation
//! with 1 thread and all threads (the perception's plain forward pass, and burn's forward pass of
//! the same network beside it), one training step, peak memory. Prints figures; asserts nothing.
//!
//! `cargo run --release -p flowbot-flowprojnet --features train --example bench -- [BATCH] [STEPS] [CONFIG]`
//!
//! CONFIG: `default` (the shipped network's sizes), `flowbot3d` (FlowBot3D's published sizes,
//! `ModelConfig::flowbot3d_size`) or a model-configuration JSON file.

use std::time::Instant;

use burn::module::Module;
use burn::optim::AdamConfig;
use burn::tensor::Device;
use flowbot_controller::perception::{Perception, PerceptionInput};
use flowbot_flowprojnet::config::ModelConfig;
use flowbot_flowprojnet::geometry::{CloudGeometry, ball_query, sample_centroids, three_nn};
use flowbot_flowprojnet::inference::predict_batch;
use flowbot_flowprojnet::loss::LossConfig;
use flowbot_flowprojnet::model::FlowProjNet;
use flowbot_flowprojnet::synthetic::cabinet;
use flowbot_flowprojnet::trainer::Trainer;
use flowbot_flowprojnet::{FlowProjNetPerception, LabelledCloud};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The allocator of the `flowbot` binary, so that the figures are the binary's.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn peak_rss_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// CPU time of the whole process (user + system) [s], from /proc/self/stat (10 ms ticks).
fn cpu_time_s() -> f64 {
    let Ok(s) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    let Some(rest) = s.rsplit(')').next() else {
        return f64::NAN;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = |i: usize| {
        f.get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(f64::NAN)
    };
    // Fields after the command name: state is 0, utime 11, stime 12.
    (tick(11) + tick(12)) / 100.0
}

/// (mean, median, minimum).
fn stats(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(|a, b| a.total_cmp(b));
    (v.iter().sum::<f64>() / v.len() as f64, v[v.len() / 2], v[0])
}

/// Wall times [ms] of `runs` calls of `f` after 3 warm-up calls, and the CPU time per call [ms].
fn time_calls(runs: usize, mut f: impl FnMut()) -> ((f64, f64, f64), f64) {
    for _ in 0..3 {
        f();
    }
    let cpu0 = cpu_time_s();
    let times: Vec<f64> = (0..runs)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    let cpu = (cpu_time_s() - cpu0) * 1e3 / runs as f64;
    (stats(times), cpu)
}

/// ((mean, median, minimum) wall, CPU per run) [ms] of an ensemble of `networks` networks (1: one).
fn time_perception(
    threads: usize,
    networks: usize,
    cfg: &ModelConfig,
    cloud: &LabelledCloud,
    runs: usize,
) -> ((f64, f64, f64), f64) {
    let device = Device::flex();
    device.seed(1);
    let model = FlowProjNet::new(cfg, &device).expect("config");
    let mut p = FlowProjNetPerception::new(&model, cfg).expect("plain copy");
    for _ in 1..networks {
        let member = FlowProjNet::new(cfg, &device).expect("config");
        p = p
            .with_member(FlowProjNetPerception::new(&member, cfg).expect("plain copy"))
            .expect("member");
    }
    let mut p = p.with_threads(threads).expect("pool");
    let pts: Vec<[f64; 3]> = cloud
        .input
        .points
        .iter()
        .map(|p| [p[0] as f64, p[1] as f64, p[2] as f64])
        .collect();
    let input = PerceptionInput {
        points: &pts,
        mask: &cloud.input.mask,
        camera_position: [2.0, 0.0, 1.5],
    };
    time_calls(runs, || {
        p.predict(&input).expect("predict");
    })
}

/// The same for burn's forward pass of one network on one cloud (geometry and packing included).
fn time_burn_forward(
    threads: usize,
    cfg: &ModelConfig,
    cloud: &LabelledCloud,
    runs: usize,
) -> ((f64, f64, f64), f64) {
    let device = Device::flex();
    device.seed(1);
    let model = FlowProjNet::new(cfg, &device).expect("config");
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool");
    let one = [cloud.input.clone()];
    pool.install(|| {
        time_calls(runs, || {
            predict_batch(&model, cfg, &one, &device).expect("predict");
        })
    })
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let batch: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(16);
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5);
    let cfg = match args.get(3).map(String::as_str) {
        None | Some("default") => ModelConfig::default(),
        Some("flowbot3d") => ModelConfig::flowbot3d_size(),
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .unwrap_or_else(|e| panic!("model configuration {path}: {e}"));
            serde_json::from_str(&text)
                .unwrap_or_else(|e| panic!("model configuration {path}: {e}"))
        }
    };
    cfg.validate().expect("model configuration");
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let cloud = cabinet(&mut rng, cfg.num_points, false);
    let params = FlowProjNet::new(&cfg, &Device::flex())
        .expect("config")
        .num_params();
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "FlowProjNet: {params} parameters, {} points per cloud",
        cfg.num_points
    );

    // Geometry alone (one cloud, this thread): FPS, ball queries, 3-nearest-neighbour weights.
    let valid = cloud.input.num_valid;
    let ((g_mean, g_median, g_min), _) = time_calls(50, || {
        CloudGeometry::build(&cloud.input.points, valid, &cfg);
    });
    println!("geometry, 1 cloud: mean {g_mean:.2} ms, median {g_median:.2} ms, min {g_min:.2} ms");
    // Its parts, level 1 (the largest): FPS of the centroids, their ball query, the 3 nearest
    // centroids of every point.
    let pts = &cloud.input.points;
    let m1 = cfg.level1_points();
    let ((fps_ms, _, _), _) = time_calls(50, || {
        sample_centroids(pts, valid, m1);
    });
    let c1: Vec<[f32; 3]> = sample_centroids(pts, valid, m1)
        .iter()
        .map(|&i| pts[i])
        .collect();
    let ((ball_ms, _, _), _) = time_calls(50, || {
        ball_query(pts, valid, &c1, cfg.sa1.radius_m, cfg.sa1.neighbours);
    });
    let ((nn_ms, _, _), _) = time_calls(50, || {
        three_nn(pts, &c1);
    });
    println!(
        "  level 1, mean: FPS {fps_ms:.2} ms, ball query {ball_ms:.2} ms, 3 nearest centroids {nn_ms:.2} ms"
    );

    for networks in [1, 2] {
        for threads in [1, all] {
            let ((mean, median, min), cpu) = time_perception(threads, networks, &cfg, &cloud, 100);
            println!(
                "inference, {networks} network(s), {threads} thread(s): wall mean {mean:.2} ms, median {median:.2} ms, min {min:.2} ms; CPU {cpu:.2} ms per {}-point observation",
                cfg.num_points
            );
        }
    }
    for threads in [1, all] {
        let ((mean, median, min), cpu) = time_burn_forward(threads, &cfg, &cloud, 50);
        println!(
            "burn's forward pass of the same network (for comparison), 1 cloud, {threads} thread(s): wall mean {mean:.2} ms, median {median:.2} ms, min {min:.2} ms; CPU {cpu:.2} ms",
        );
    }

    rayon::ThreadPoolBuilder::new()
        .num_threads(all)
        .build_global()
        .ok();
    let data: Vec<LabelledCloud> = (0..batch)
        .map(|i| cabinet(&mut rng, cfg.num_points, i % 2 == 1))
        .collect();
    let refs: Vec<&LabelledCloud> = data.iter().collect();
    let device = Device::flex();
    device.seed(2);
    let model = FlowProjNet::new(&cfg, &device).expect("config");
    let mut trainer = Trainer::new(
        model,
        cfg.clone(),
        LossConfig::default(),
        &AdamConfig::new(),
    );
    trainer.step(&refs, 1e-3).expect("step");
    let mut times = Vec::new();
    let cpu0 = cpu_time_s();
    for _ in 0..steps {
        let t = Instant::now();
        trainer.step(&refs, 1e-3).expect("step");
        times.push(t.elapsed().as_secs_f64());
    }
    let cpu = (cpu_time_s() - cpu0) / steps as f64;
    let (mean, median, _) = stats(times);
    println!("training step CPU time (all threads): {cpu:.3} s");
    println!(
        "training step, batch {batch} x {} points, {all} thread(s): mean {:.3} s, median {:.3} s ({:.1} samples/s)",
        cfg.num_points,
        mean,
        median,
        batch as f64 / median
    );
    if let Some(m) = peak_rss_mib() {
        println!("peak RSS (VmHWM): {m:.0} MiB");
    }
}
