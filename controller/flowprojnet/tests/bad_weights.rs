//! Bad weights files and model configurations: every size bounded before anything is allocated,
//! unknown fields and formats refused, and every error naming the file, the field or the tensor.

use std::path::{Path, PathBuf};

use burn::tensor::Device;
use flowbot_flowprojnet::config::{
    ConfigError, MAX_ACTIVATIONS_PER_CLOUD, MAX_LAYERS, MAX_NEIGHBOURS, MAX_PARAMETERS, MAX_POINTS,
    MAX_WIDTH, ModelConfig,
};
use flowbot_flowprojnet::model::FlowProjNet;
use flowbot_flowprojnet::weights::{self, WeightsError, named_tensors};
use serde_json::{Value, json};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flowprojnet-bad-weights-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A valid weights file of a tiny network.
fn tiny_weights() -> Vec<u8> {
    let cfg = ModelConfig::tiny(32);
    let device = Device::flex();
    let file = tmp(&format!(
        "tiny-{:?}.safetensors",
        std::thread::current().id()
    ));
    weights::save(&file, &FlowProjNet::new(&cfg, &device).unwrap(), &cfg, true).unwrap();
    std::fs::read(&file).unwrap()
}

/// Split a safetensors file into its header (JSON) and data section.
fn split(bytes: &[u8]) -> (Value, Vec<u8>) {
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    (
        serde_json::from_slice(&bytes[8..8 + n]).unwrap(),
        bytes[8 + n..].to_vec(),
    )
}

/// A safetensors file from a header and a data section (no checks).
fn join(header: &Value, data: &[u8]) -> Vec<u8> {
    let head = serde_json::to_vec(header).unwrap();
    let mut out = (head.len() as u64).to_le_bytes().to_vec();
    out.extend_from_slice(&head);
    out.extend_from_slice(data);
    out
}

/// The tiny weights file with its header edited.
fn edited(edit: impl FnOnce(&mut Value)) -> Vec<u8> {
    let (mut header, data) = split(&tiny_weights());
    edit(&mut header);
    join(&header, &data)
}

/// The tiny weights file with its stored model configuration edited (as JSON).
fn with_config(edit: impl FnOnce(&mut Value)) -> Vec<u8> {
    edited(|h| {
        let text = h["__metadata__"][weights::CONFIG_KEY].as_str().unwrap();
        let mut cfg: Value = serde_json::from_str(text).unwrap();
        edit(&mut cfg);
        h["__metadata__"][weights::CONFIG_KEY] = Value::String(cfg.to_string());
    })
}

/// Write `bytes` to a file named `name` and load it; the error and its message.
fn load_err(name: &str, bytes: &[u8]) -> (WeightsError, String) {
    let file = tmp(name);
    std::fs::write(&file, bytes).unwrap();
    let err = weights::load(&file, &Device::flex()).expect_err("must fail");
    let msg = err.to_string();
    assert!(msg.contains(name), "error does not name the file: {msg}");
    // The configuration alone reads the same way.
    if let Err(e) = weights::read_config(&file) {
        assert!(e.to_string().contains(name), "{e}");
    }
    (err, msg)
}

fn assert_contains(msg: &str, words: &[&str]) {
    for w in words {
        assert!(msg.contains(w), "{w:?} not in: {msg}");
    }
}

#[test]
fn when_tiny_weights_are_loaded_expect_success() {
    let file = tmp("tiny-ok.safetensors");
    std::fs::write(&file, tiny_weights()).unwrap();
    let (_, cfg) = weights::load(&file, &Device::flex()).unwrap();
    assert_eq!(cfg, ModelConfig::tiny(32));
    assert_eq!(weights::read_config(&file).unwrap(), cfg);
    let embedded = weights::read_config_bytes(Path::new("embedded"), weights::EMBEDDED).unwrap();
    assert_eq!(embedded, ModelConfig::default());
}

#[test]
fn when_metadata_claims_a_width_of_1e12_expect_error_naming_file_and_field() {
    let bytes = with_config(|c| c["sa1"]["widths"][0] = json!(1_000_000_000_000u64));
    let (err, msg) = load_err("width.safetensors", &bytes);
    assert!(
        matches!(
            err,
            WeightsError::Metadata {
                key: weights::CONFIG_KEY,
                ..
            }
        ),
        "{msg}"
    );
    assert_contains(
        &msg,
        &["model_config", "sa1.widths[0]", "1000000000000", "4096"],
    );
}

#[test]
fn when_metadata_claims_1e12_neighbours_or_points_expect_error_naming_the_field() {
    for (field, edit) in [
        (
            "sa2.neighbours",
            Box::new(|c: &mut Value| c["sa2"]["neighbours"] = json!(1_000_000_000_000u64))
                as Box<dyn Fn(&mut Value)>,
        ),
        (
            "num_points",
            Box::new(|c: &mut Value| c["num_points"] = json!(1_000_000_000_000u64)),
        ),
        (
            "fp1_widths[0]",
            Box::new(|c: &mut Value| c["fp1_widths"][0] = json!(u64::MAX)),
        ),
    ] {
        let (_, msg) = load_err("sizes.safetensors", &with_config(edit));
        assert_contains(&msg, &["model_config", field]);
    }
}

/// Re-runs one test of this binary in a child process whose address space is limited (`ulimit
/// -v`), so that an allocation the size the file claims aborts the child instead of passing.
#[cfg(unix)]
fn run_memory_limited(test: &str, limit_kib: u64) {
    let exe = std::env::current_exe().unwrap();
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {limit_kib} && exec \"$0\" {test} --exact --nocapture --test-threads=1"
        ))
        .arg(&exe)
        .env("FLOWPROJNET_MEMORY_LIMITED_CHILD", "1")
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.status.success() && text.contains("1 passed"),
        "memory-limited child failed ({:?}):\n{text}",
        out.status
    );
}

#[cfg(unix)]
#[test]
fn when_metadata_claims_a_width_of_1e12_under_a_1_gib_address_space_limit_expect_error_not_abort() {
    if std::env::var_os("FLOWPROJNET_MEMORY_LIMITED_CHILD").is_none() {
        run_memory_limited(
            "when_metadata_claims_a_width_of_1e12_under_a_1_gib_address_space_limit_expect_error_not_abort",
            1 << 20,
        );
        return;
    }
    // In the child: the limit is in force (2 GiB cannot be had) ...
    assert!(Vec::<u8>::new().try_reserve_exact(2 << 30).is_err());
    // ... and every claimed size is 10^12 (each alone would need terabytes).
    let bytes = with_config(|c| {
        for key in ["sa1", "sa2"] {
            c[key]["widths"] = json!(vec![1_000_000_000_000u64; 3]);
            c[key]["neighbours"] = json!(1_000_000_000_000u64);
        }
        for key in ["global_widths", "fp3_widths", "fp2_widths", "fp1_widths"] {
            c[key] = json!([1_000_000_000_000u64]);
        }
        c["num_points"] = json!(1_000_000_000_000u64);
    });
    let (err, msg) = load_err("huge-limited.safetensors", &bytes);
    assert!(matches!(err, WeightsError::Metadata { .. }), "{msg}");
    assert_contains(&msg, &["model_config", "num_points"]);
}

#[test]
fn when_model_config_json_has_an_unknown_field_expect_error_naming_file_and_field() {
    let mut v = serde_json::to_value(ModelConfig::default()).unwrap();
    v["num_pionts"] = json!(1200);
    let err = ModelConfig::from_json_str(&v.to_string(), "model.json").unwrap_err();
    assert!(matches!(err, ConfigError::Parse { .. }), "{err}");
    assert_contains(
        &err.to_string(),
        &["model.json", "unknown field", "num_pionts"],
    );
    // Nested: a set-abstraction level.
    let mut v = serde_json::to_value(ModelConfig::default()).unwrap();
    v["sa1"]["radius"] = json!(0.1);
    let err = ModelConfig::from_json_str(&v.to_string(), "model.json").unwrap_err();
    assert_contains(&err.to_string(), &["model.json", "unknown field", "radius"]);
}

#[test]
fn when_weights_model_config_has_an_unknown_field_expect_error_naming_file_and_field() {
    let bytes = with_config(|c| c["sa2"]["dropout"] = json!(0.5));
    let (_, msg) = load_err("unknown-field.safetensors", &bytes);
    assert_contains(&msg, &["model_config", "unknown field", "dropout"]);
}

#[test]
fn when_weights_metadata_has_an_unknown_key_expect_error_naming_it() {
    let bytes = edited(|h| h["__metadata__"]["optimiser"] = json!("adam"));
    let (err, msg) = load_err("unknown-key.safetensors", &bytes);
    assert!(matches!(err, WeightsError::Metadata { .. }), "{msg}");
    assert_contains(
        &msg,
        &["unknown field", "optimiser", "format", "model_config"],
    );
}

#[test]
fn when_weights_format_is_unknown_expect_error_naming_the_value_and_the_expected_one() {
    let bytes = edited(|h| h["__metadata__"][weights::FORMAT_KEY] = json!("flowprojnet-v2"));
    let (err, msg) = load_err("format.safetensors", &bytes);
    assert!(matches!(err, WeightsError::Format { .. }), "{msg}");
    assert_contains(&msg, &["format", "\"flowprojnet-v2\"", weights::FORMAT]);
    // Absent.
    let bytes = edited(|h| {
        h["__metadata__"]
            .as_object_mut()
            .unwrap()
            .remove(weights::FORMAT_KEY);
    });
    let (err, msg) = load_err("no-format.safetensors", &bytes);
    assert!(matches!(err, WeightsError::Format { .. }), "{msg}");
    assert_contains(&msg, &["format", "absent", weights::FORMAT]);
    // No metadata at all.
    let bytes = edited(|h| {
        h.as_object_mut().unwrap().remove("__metadata__");
    });
    let (_, msg) = load_err("no-metadata.safetensors", &bytes);
    assert_contains(&msg, &["format", "absent"]);
}

#[test]
fn when_tensor_offsets_are_bad_expect_error_naming_file_and_tensor() {
    const T: &str = "sa1.rel.weight";
    let offsets = |h: &Value| {
        let o = &h[T]["data_offsets"];
        (o[0].as_u64().unwrap(), o[1].as_u64().unwrap())
    };
    // End beyond the data section.
    let bytes = edited(|h| {
        let (s, _) = offsets(h);
        h[T]["data_offsets"] = json!([s, 1u64 << 40]);
    });
    let (err, msg) = load_err("offsets-beyond.safetensors", &bytes);
    assert!(matches!(err, WeightsError::Layout { .. }), "{msg}");
    assert_contains(&msg, &[T, "data offsets", "data section"]);
    // Start after end.
    let bytes = edited(|h| {
        let (s, e) = offsets(h);
        h[T]["data_offsets"] = json!([e, s]);
    });
    let (_, msg) = load_err("offsets-reversed.safetensors", &bytes);
    assert_contains(&msg, &[T, "data offsets"]);
    // A byte count that does not match the shape.
    let bytes = edited(|h| {
        let (s, e) = offsets(h);
        h[T]["data_offsets"] = json!([s, e - 4]);
    });
    let (_, msg) = load_err("offsets-short.safetensors", &bytes);
    assert_contains(&msg, &[T, "bytes", "needs"]);
    // Overlap / gap: shift one tensor's data by 4 bytes without changing its length.
    let bytes = edited(|h| {
        let (s, e) = offsets(h);
        let shift = if s >= 4 { s - 4 } else { s + 4 };
        h[T]["data_offsets"] = json!([shift, shift + (e - s)]);
    });
    let (err, msg) = load_err("offsets-overlap.safetensors", &bytes);
    assert!(matches!(err, WeightsError::Layout { .. }), "{msg}");
    assert!(msg.contains("data starts at byte"), "{msg}");
    // Not even a pair of numbers.
    let bytes = edited(|h| h[T]["data_offsets"] = json!("zero"));
    let (_, msg) = load_err("offsets-type.safetensors", &bytes);
    assert_contains(&msg, &[T, "header entry"]);
}

#[test]
fn when_a_tensor_shape_claims_1e12_squared_elements_expect_error_naming_the_tensor() {
    const T: &str = "head.0.weight";
    let bytes = edited(|h| h[T]["shape"] = json!([1_000_000_000_000u64, 1_000_000_000_000u64]));
    let (err, msg) = load_err("shape-overflow.safetensors", &bytes);
    assert!(matches!(err, WeightsError::Layout { .. }), "{msg}");
    assert_contains(&msg, &[T, "overflows"]);
    let bytes = edited(|h| h[T]["shape"] = json!([1_000_000_000u64, 1_000u64]));
    let (_, msg) = load_err("shape-huge.safetensors", &bytes);
    assert_contains(&msg, &[T, "needs 4000000000000"]);
}

#[test]
fn when_a_tensor_is_not_f32_expect_error_naming_the_tensor_and_dtype() {
    const T: &str = "fp3.skip.weight";
    let bytes = edited(|h| h[T]["dtype"] = json!("F16"));
    let (err, msg) = load_err("dtype.safetensors", &bytes);
    assert!(matches!(err, WeightsError::Tensor { .. }), "{msg}");
    assert_contains(&msg, &[T, "F16", "F32"]);
}

#[test]
fn when_the_header_length_is_beyond_the_file_expect_corrupt_error_naming_the_file() {
    let mut bytes = tiny_weights();
    bytes[..8].copy_from_slice(&u64::MAX.to_le_bytes());
    let (err, msg) = load_err("header-length.safetensors", &bytes);
    assert!(matches!(err, WeightsError::Corrupt { .. }), "{msg}");
    assert_contains(&msg, &["header length", "18446744073709551615"]);
    for cut in [0usize, 7] {
        let (err, msg) = load_err("short.safetensors", &bytes[..cut]);
        assert!(matches!(err, WeightsError::Corrupt { .. }), "{msg}");
    }
    // Data left over after the last tensor.
    let mut long = tiny_weights();
    long.extend_from_slice(&[0; 8]);
    let (err, msg) = load_err("trailing.safetensors", &long);
    assert!(matches!(err, WeightsError::Corrupt { .. }), "{msg}");
    assert_contains(&msg, &["data section"]);
}

#[test]
fn when_param_ids_are_not_a_map_of_ids_expect_error_naming_the_key() {
    let bytes = edited(|h| h["__metadata__"][weights::PARAM_IDS_KEY] = json!("[1, 2"));
    let (err, msg) = load_err("param-ids.safetensors", &bytes);
    assert!(
        matches!(
            err,
            WeightsError::Metadata {
                key: weights::PARAM_IDS_KEY,
                ..
            }
        ),
        "{msg}"
    );
}

#[test]
fn when_each_size_is_beyond_its_bound_expect_validate_to_name_the_field() {
    type Edit = fn(&mut ModelConfig);
    let cases: [(&str, Edit); 17] = [
        ("num_points", |c| c.num_points = MAX_POINTS + 1),
        ("num_points", |c| c.num_points = 3),
        ("sa1.ratio", |c| c.sa1.ratio = f32::NAN),
        ("sa2.ratio", |c| c.sa2.ratio = 1.5),
        ("sa1.radius_m", |c| c.sa1.radius_m = f32::INFINITY),
        ("sa1.radius_m", |c| c.sa1.radius_m = 0.0),
        ("sa2.radius_m", |c| c.sa2.radius_m = 1e6),
        ("sa1.neighbours", |c| c.sa1.neighbours = MAX_NEIGHBOURS + 1),
        ("sa2.neighbours", |c| c.sa2.neighbours = 0),
        ("sa2.widths[2]", |c| c.sa2.widths[2] = MAX_WIDTH + 1),
        ("sa1.widths", |c| c.sa1.widths.clear()),
        ("global_widths", |c| {
            c.global_widths = vec![8; MAX_LAYERS + 1]
        }),
        ("fp2_widths[0]", |c| c.fp2_widths[0] = 0),
        ("head_widths[0]", |c| c.head_widths = vec![usize::MAX]),
        ("class_widths[1]", |c| c.class_widths = vec![4, 0]),
        // Every width at its bound: each layer allowed, the network too large.
        ("widths", |c| c.fp1_widths = vec![MAX_WIDTH; MAX_LAYERS]),
        // A set abstraction whose grouped layer would not fit.
        ("sa1", |c| {
            c.num_points = MAX_POINTS;
            c.sa1.ratio = 1.0;
            c.sa1.neighbours = MAX_NEIGHBOURS;
        }),
    ];
    for (field, edit) in cases {
        let mut cfg = ModelConfig::default();
        edit(&mut cfg);
        match cfg.validate() {
            Err(ConfigError::Invalid { field: f, reason }) => {
                assert_eq!(f, field, "{reason}");
            }
            other => panic!("{field}: {other:?}"),
        }
        assert!(FlowProjNet::new(&cfg, &Device::flex()).is_err(), "{field}");
    }
    for cfg in [
        ModelConfig::default(),
        ModelConfig::tiny(4),
        ModelConfig::flowbot3d_size(),
    ] {
        cfg.validate().unwrap();
    }
}

#[test]
fn when_parameters_are_counted_expect_the_network_s_count_within_the_bounds() {
    let device = Device::flex();
    for cfg in [
        ModelConfig::default(),
        ModelConfig::tiny(32),
        ModelConfig::flowbot3d_size(),
    ] {
        let model = FlowProjNet::new(&cfg, &device).unwrap();
        let n: usize = named_tensors(&model).iter().map(|t| t.values.len()).sum();
        assert_eq!(cfg.parameter_count(), n);
        assert!(n < MAX_PARAMETERS / 16, "{n}");
    }
    // The default's largest per-cloud layer output is well inside the bound.
    let d = ModelConfig::default();
    assert!(d.level1_points() * d.sa1.neighbours * 64 < MAX_ACTIVATIONS_PER_CLOUD / 64);
}

#[test]
fn when_a_model_config_file_is_read_expect_it_checked_and_errors_naming_the_file() {
    let file = tmp("model-config.json");
    std::fs::write(
        &file,
        serde_json::to_string(&ModelConfig::flowbot3d_size()).unwrap(),
    )
    .unwrap();
    assert_eq!(
        ModelConfig::from_json_file(&file).unwrap(),
        ModelConfig::flowbot3d_size()
    );
    let mut v = serde_json::to_value(ModelConfig::default()).unwrap();
    v["sa1"]["neighbours"] = json!(1_000_000_000_000u64);
    std::fs::write(&file, v.to_string()).unwrap();
    let err = ModelConfig::from_json_file(&file).unwrap_err();
    assert!(matches!(err, ConfigError::InFile { .. }), "{err}");
    assert_contains(
        &err.to_string(),
        &["model-config.json", "sa1.neighbours", "256"],
    );
    let err = ModelConfig::from_json_file(&tmp("absent.json")).unwrap_err();
    assert!(matches!(err, ConfigError::Read { .. }), "{err}");
    assert_contains(&err.to_string(), &["absent.json"]);
    let err = ModelConfig::from_json_str("{\"num_points\": 12", "model.json").unwrap_err();
    assert_contains(&err.to_string(), &["model.json", "line 1"]);
}
