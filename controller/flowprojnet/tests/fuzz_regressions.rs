//! The fuzzers' findings as stable tests: every file of `fuzz/regressions/weights_metadata/` (the
//! `weights_metadata` target's crashers and hand-made inputs with oversized or unknown metadata) must
//! give an error, never a panic or an abort; every seed of `fuzz/seeds/weights_metadata/` named
//! `tiny*` must still load (so the fuzzer starts from valid files).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use burn::tensor::Device;
use flowbot_flowprojnet::weights;

fn files(dir: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(dir);
    let mut out: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    out.sort();
    out
}

#[test]
fn when_each_weights_metadata_regression_is_read_expect_an_error_not_a_panic() {
    let cases = files("fuzz/regressions/weights_metadata");
    assert!(!cases.is_empty(), "no regression files");
    let device = Device::flex();
    for case in &cases {
        let bytes = std::fs::read(case).unwrap();
        let name = case.file_name().unwrap().to_string_lossy().into_owned();
        let result = catch_unwind(AssertUnwindSafe(|| {
            (
                weights::read_config_bytes(case, &bytes).map(|_| ()),
                weights::load_bytes(case, &bytes, &device).map(|_| ()),
            )
        }));
        let (config, load) = result.unwrap_or_else(|_| panic!("{name}: the loader panicked"));
        let err = load.expect_err(&name);
        assert!(
            err.to_string().contains(&name),
            "{name}: the error does not name the file: {err}"
        );
        if let Err(e) = config {
            assert_eq!(e.to_string(), err.to_string(), "{name}");
        }
    }
}

#[test]
fn when_the_tiny_fuzz_seeds_are_loaded_expect_success() {
    let seeds: Vec<_> = files("fuzz/seeds/weights_metadata")
        .into_iter()
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with("tiny"))
        .collect();
    assert!(!seeds.is_empty());
    for seed in seeds {
        let (_, cfg) = weights::load(&seed, &Device::flex())
            .unwrap_or_else(|e| panic!("seed {} no longer loads: {e}", seed.display()));
        assert_eq!(weights::read_config(&seed).unwrap(), cfg);
    }
}
