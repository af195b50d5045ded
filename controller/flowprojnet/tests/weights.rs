//! Weights file round trip and error reporting.

use std::path::PathBuf;

use burn::tensor::Device;
use flowbot_flowprojnet::config::ModelConfig;
use flowbot_flowprojnet::model::FlowProjNet;
use flowbot_flowprojnet::weights::{self, WeightsError, named_tensors};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flowprojnet-weights-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn when_saved_and_loaded_expect_bit_exact_tensors_and_config() {
    let device = Device::flex();
    let cfg = ModelConfig::default();
    device.seed(7);
    let model = FlowProjNet::new(&cfg, &device).unwrap();
    let file = tmp("roundtrip.safetensors");
    weights::save(&file, &model, &cfg, true).unwrap();
    let (loaded, cfg2) = weights::load(&file, &device).unwrap();
    assert_eq!(cfg, cfg2);
    let (a, b) = (named_tensors(&model), named_tensors(&loaded));
    assert_eq!(a.len(), b.len());
    assert!(
        a.iter().any(|t| t.name == "sa1.rel.weight"),
        "{:?}",
        a.iter().map(|t| &t.name).collect::<Vec<_>>()
    );
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.name, y.name);
        assert_eq!(x.id, y.id, "{}: parameter id", x.name);
        assert_eq!(x.shape, y.shape);
        let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&x.values), bits(&y.values), "{}", x.name);
    }
}

#[test]
fn when_file_is_corrupt_expect_error_naming_file() {
    let file = tmp("corrupt.safetensors");
    std::fs::write(&file, b"\x10\x00\x00\x00\x00\x00\x00\x00{not json").unwrap();
    let err = weights::load(&file, &Device::flex()).unwrap_err();
    assert!(matches!(err, WeightsError::Corrupt { .. }), "{err}");
    assert!(err.to_string().contains("corrupt.safetensors"), "{err}");
}

#[test]
fn when_file_is_missing_expect_io_error_naming_file() {
    let err = weights::load(&tmp("absent.safetensors"), &Device::flex()).unwrap_err();
    assert!(matches!(err, WeightsError::Io { .. }));
    assert!(err.to_string().contains("absent.safetensors"));
}

/// Write `model`'s tensors except `drop`, plus `extra`, with `cfg` in the metadata.
fn write_custom(
    file: &std::path::Path,
    model: &FlowProjNet,
    cfg: &ModelConfig,
    drop: &str,
    extra: Option<&str>,
) {
    use safetensors::tensor::{Dtype, TensorView};
    let tensors: Vec<_> = named_tensors(model)
        .into_iter()
        .filter(|t| t.name != drop)
        .collect();
    let bytes: Vec<Vec<u8>> = tensors
        .iter()
        .map(|t| t.values.iter().flat_map(|v| v.to_le_bytes()).collect())
        .collect();
    let zeros = vec![0u8; 8];
    let mut views: Vec<(String, TensorView<'_>)> = tensors
        .iter()
        .zip(&bytes)
        .map(|(t, b)| {
            (
                t.name.clone(),
                TensorView::new(Dtype::F32, t.shape.clone(), b).unwrap(),
            )
        })
        .collect();
    if let Some(name) = extra {
        views.push((
            name.to_string(),
            TensorView::new(Dtype::F32, vec![2], &zeros).unwrap(),
        ));
    }
    let meta = std::collections::HashMap::from([
        (
            weights::CONFIG_KEY.to_string(),
            serde_json::to_string(cfg).unwrap(),
        ),
        (weights::FORMAT_KEY.to_string(), weights::FORMAT.to_string()),
    ]);
    std::fs::write(file, safetensors::serialize(views, Some(meta)).unwrap()).unwrap();
}

#[test]
fn when_tensor_missing_expect_error_naming_file_and_tensor() {
    let device = Device::flex();
    let cfg = ModelConfig::tiny(32);
    let file = tmp("missing.safetensors");
    write_custom(
        &file,
        &FlowProjNet::new(&cfg, &device).unwrap(),
        &cfg,
        "fp2.skip.weight",
        None,
    );
    let err = weights::load(&file, &device).unwrap_err();
    match &err {
        WeightsError::MissingTensor { file: f, tensor } => {
            assert_eq!(f, &file);
            assert_eq!(tensor, "fp2.skip.weight");
        }
        other => panic!("{other}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("missing.safetensors") && msg.contains("fp2.skip.weight"),
        "{msg}"
    );
}

#[test]
fn when_shape_mismatch_expect_error_naming_file_and_tensor() {
    let device = Device::flex();
    let a = ModelConfig::tiny(32);
    let mut b = a.clone();
    b.sa1.widths[0] = 12;
    let file = tmp("shape.safetensors");
    weights::save(&file, &FlowProjNet::new(&a, &device).unwrap(), &a, false).unwrap();
    let err = weights::load_into_model(&file, FlowProjNet::new(&b, &device).unwrap()).unwrap_err();
    match &err {
        WeightsError::Shape {
            tensor,
            got,
            expected,
            ..
        } => {
            assert_eq!(tensor, "sa1.rel.weight");
            assert_eq!(got, &vec![3, 8]);
            assert_eq!(expected, &vec![3, 12]);
        }
        other => panic!("{other}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("shape.safetensors") && msg.contains("sa1.rel.weight"),
        "{msg}"
    );
}

#[test]
fn when_file_has_extra_tensor_expect_unexpected_tensor_error() {
    let device = Device::flex();
    let cfg = ModelConfig::tiny(32);
    let file = tmp("extra.safetensors");
    write_custom(
        &file,
        &FlowProjNet::new(&cfg, &device).unwrap(),
        &cfg,
        "",
        Some("zz_extra"),
    );
    match weights::load(&file, &device).unwrap_err() {
        WeightsError::UnexpectedTensor { tensor, .. } => assert_eq!(tensor, "zz_extra"),
        other => panic!("{other}"),
    }
}
