//! Weights on disk: one safetensors file, tensors named by module path (`sa1.rel.weight`, …),
//! little-endian f32, with the model configuration as JSON in the metadata (`model_config`) and
//! optionally the parameter ids (`param_ids`, so a saved optimiser state still matches after a
//! reload).
//!
//! Reading checks the file before anything is allocated from it: the header's layout (every
//! tensor's dtype, shape and data offsets, by name), the metadata (only the keys above, `format`
//! equal to [`FORMAT`]), the configuration ([`ModelConfig::validate`] bounds every size) and every
//! tensor's shape against the network's.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param, ParamId};
use burn::tensor::{Device, Tensor, TensorData};
use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use serde::Deserialize;

use crate::config::ModelConfig;
use crate::model::FlowProjNet;

/// Metadata key of the format tag.
pub const FORMAT_KEY: &str = "format";
/// Format tag value; the only one this module reads.
pub const FORMAT: &str = "flowprojnet-v1";
/// Metadata key of the model configuration (JSON).
pub const CONFIG_KEY: &str = "model_config";
/// Metadata key of the parameter ids (JSON object: tensor name → id).
pub const PARAM_IDS_KEY: &str = "param_ids";

/// Why weights could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum WeightsError {
    /// File system error.
    #[error("weights {file}: {source}")]
    Io {
        /// The file.
        file: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// Not a readable safetensors file.
    #[error("weights {file}: corrupt safetensors file: {reason}")]
    Corrupt {
        /// The file.
        file: PathBuf,
        /// Parser message.
        reason: String,
    },
    /// The header describes a tensor's data inconsistently (offsets outside the data section,
    /// overlapping or leaving gaps, a byte count that does not match the shape).
    #[error("weights {file}: tensor {tensor}: {reason}")]
    Layout {
        /// The file.
        file: PathBuf,
        /// Tensor name.
        tensor: String,
        /// What is wrong, with the numbers.
        reason: String,
    },
    /// The metadata's `format` is not [`FORMAT`].
    #[error("weights {file}: metadata format is {found}, expected \"{expected}\"")]
    Format {
        /// The file.
        file: PathBuf,
        /// The value found (quoted), or "absent".
        found: String,
        /// The format this code reads ([`FORMAT`]).
        expected: &'static str,
    },
    /// A metadata entry is missing or unreadable.
    #[error("weights {file}: metadata {key}: {reason}")]
    Metadata {
        /// The file.
        file: PathBuf,
        /// Metadata key.
        key: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The network expects a tensor the file lacks.
    #[error("weights {file}: missing tensor {tensor}")]
    MissingTensor {
        /// The file.
        file: PathBuf,
        /// Tensor name.
        tensor: String,
    },
    /// The file has a tensor the network does not.
    #[error("weights {file}: unexpected tensor {tensor}")]
    UnexpectedTensor {
        /// The file.
        file: PathBuf,
        /// Tensor name.
        tensor: String,
    },
    /// The loaded network could not be copied for the plain forward pass.
    #[error("weights {file}: copying the network for the plain forward pass failed: {reason}")]
    Plain {
        /// The file.
        file: PathBuf,
        /// What failed.
        reason: String,
    },
    /// A tensor has the wrong shape.
    #[error("weights {file}: tensor {tensor} has shape {got:?}, the network expects {expected:?}")]
    Shape {
        /// The file.
        file: PathBuf,
        /// Tensor name.
        tensor: String,
        /// Shape in the file.
        got: Vec<usize>,
        /// Shape of the parameter.
        expected: Vec<usize>,
    },
    /// A tensor is not f32 (or its bytes do not match its shape).
    #[error("weights {file}: tensor {tensor}: {reason}")]
    Tensor {
        /// The file.
        file: PathBuf,
        /// Tensor name.
        tensor: String,
        /// What is wrong.
        reason: String,
    },
}

/// One parameter read out of a module.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedTensor {
    /// Module path, dot separated.
    pub name: String,
    /// Parameter id.
    pub id: u64,
    /// Shape.
    pub shape: Vec<usize>,
    /// Values, row-major.
    pub values: Vec<f32>,
}

#[derive(Default)]
struct Collector {
    path: Vec<String>,
    out: Vec<NamedTensor>,
    error: Option<String>,
}

impl ModuleVisitor for Collector {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.push(name.to_string());
    }
    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.pop();
    }
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let t = param.val();
        let shape = t.dims().to_vec();
        let name = self.path.join(".");
        match t.into_data().convert::<f32>().try_to_vec::<f32>() {
            Ok(values) => self.out.push(NamedTensor {
                name,
                id: param.id.val(),
                shape,
                values,
            }),
            Err(e) => {
                self.error.get_or_insert(format!("{name}: {e:?}"));
            }
        }
    }
}

/// Every parameter of `model` by module path, in visiting order.
pub fn named_tensors(model: &FlowProjNet) -> Vec<NamedTensor> {
    let mut c = Collector::default();
    model.visit(&mut c);
    c.out
}

/// Write `model` and its configuration to `file` (via a temporary file and a rename).
pub fn save(
    file: &Path,
    model: &FlowProjNet,
    cfg: &ModelConfig,
    with_param_ids: bool,
) -> Result<(), WeightsError> {
    let tensors = named_tensors(model);
    let bytes: Vec<Vec<u8>> = tensors
        .iter()
        .map(|t| t.values.iter().flat_map(|v| v.to_le_bytes()).collect())
        .collect();
    let mut views = Vec::with_capacity(tensors.len());
    for (t, b) in tensors.iter().zip(&bytes) {
        let v =
            TensorView::new(Dtype::F32, t.shape.clone(), b).map_err(|e| WeightsError::Tensor {
                file: file.to_path_buf(),
                tensor: t.name.clone(),
                reason: e.to_string(),
            })?;
        views.push((t.name.clone(), v));
    }
    let mut meta = HashMap::new();
    meta.insert(FORMAT_KEY.to_string(), FORMAT.to_string());
    let config = serde_json::to_string(cfg).map_err(|e| WeightsError::Metadata {
        file: file.to_path_buf(),
        key: CONFIG_KEY,
        reason: e.to_string(),
    })?;
    meta.insert(CONFIG_KEY.to_string(), config);
    if with_param_ids {
        let ids: HashMap<&str, u64> = tensors.iter().map(|t| (t.name.as_str(), t.id)).collect();
        let ids = serde_json::to_string(&ids).map_err(|e| WeightsError::Metadata {
            file: file.to_path_buf(),
            key: PARAM_IDS_KEY,
            reason: e.to_string(),
        })?;
        meta.insert(PARAM_IDS_KEY.to_string(), ids);
    }
    let data = safetensors::serialize(views, Some(meta)).map_err(|e| WeightsError::Corrupt {
        file: file.to_path_buf(),
        reason: e.to_string(),
    })?;
    let io = |source| WeightsError::Io {
        file: file.to_path_buf(),
        source,
    };
    if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io)?;
    }
    let tmp = file.with_extension("safetensors.tmp");
    std::fs::write(&tmp, data).map_err(io)?;
    std::fs::rename(&tmp, file).map_err(io)
}

struct Loader<'a> {
    path: Vec<String>,
    st: &'a SafeTensors<'a>,
    ids: HashMap<String, u64>,
    file: &'a Path,
    used: HashSet<String>,
    error: Option<WeightsError>,
}

impl Loader<'_> {
    fn read(&self, name: &str, expected: &[usize]) -> Result<Vec<f32>, WeightsError> {
        let file = self.file.to_path_buf();
        let view = self
            .st
            .tensor(name)
            .map_err(|_| WeightsError::MissingTensor {
                file: file.clone(),
                tensor: name.to_string(),
            })?;
        if view.dtype() != Dtype::F32 {
            return Err(WeightsError::Tensor {
                file,
                tensor: name.to_string(),
                reason: format!("dtype {:?}, expected F32", view.dtype()),
            });
        }
        if view.shape() != expected {
            return Err(WeightsError::Shape {
                file,
                tensor: name.to_string(),
                got: view.shape().to_vec(),
                expected: expected.to_vec(),
            });
        }
        let data = view.data();
        let n: usize = expected.iter().product();
        if data.len() != 4 * n {
            return Err(WeightsError::Tensor {
                file,
                tensor: name.to_string(),
                reason: format!("{} bytes for {n} f32 values", data.len()),
            });
        }
        Ok(data
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }
}

impl ModuleMapper for Loader<'_> {
    fn enter_module(&mut self, name: &str, _container_type: &str) {
        self.path.push(name.to_string());
    }
    fn exit_module(&mut self, _name: &str, _container_type: &str) {
        self.path.pop();
    }
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        if self.error.is_some() {
            return param;
        }
        let name = self.path.join(".");
        let current = param.val();
        let expected = current.dims();
        let device = current.device();
        match self.read(&name, &expected) {
            Ok(values) => {
                let t = Tensor::<D>::from_data(TensorData::new(values, expected), &device);
                let mut p = Param::from_tensor(t);
                p.id = self
                    .ids
                    .get(&name)
                    .map(|&id| ParamId::from(id))
                    .unwrap_or(param.id);
                self.used.insert(name);
                p
            }
            Err(e) => {
                self.error = Some(e);
                param
            }
        }
    }
}

/// Read the model configuration stored in `file`.
pub fn read_config(file: &Path) -> Result<ModelConfig, WeightsError> {
    let bytes = read_bytes(file)?;
    read_config_bytes(file, &bytes)
}

fn read_bytes(file: &Path) -> Result<Vec<u8>, WeightsError> {
    std::fs::read(file).map_err(|source| WeightsError::Io {
        file: file.to_path_buf(),
        source,
    })
}

/// The metadata of a weights file (every value a string, as safetensors stores them). Keys other
/// than these are refused.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Metadata {
    format: Option<String>,
    model_config: Option<String>,
    param_ids: Option<String>,
}

/// One tensor entry of a safetensors header.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct HeaderTensor {
    dtype: String,
    shape: Vec<u64>,
    data_offsets: [u64; 2],
}

/// The checked header of a weights file.
struct Header {
    meta: Metadata,
}

/// Bytes of the length prefix of a safetensors file.
const LENGTH_BYTES: usize = 8;

/// Check the safetensors layout of `bytes` and read its metadata: every error names the file,
/// and the tensor where one is concerned. Nothing is allocated from a size in the file (the
/// header's length is checked against the file's).
fn read_header(file: &Path, bytes: &[u8]) -> Result<Header, WeightsError> {
    let corrupt = |reason: String| WeightsError::Corrupt {
        file: file.to_path_buf(),
        reason,
    };
    let Some((len, rest)) = bytes.split_first_chunk::<LENGTH_BYTES>() else {
        return Err(corrupt(format!(
            "{} bytes, shorter than the {LENGTH_BYTES}-byte header length",
            bytes.len()
        )));
    };
    let len = u64::from_le_bytes(*len);
    let Some(head) = usize::try_from(len).ok().and_then(|n| rest.get(..n)) else {
        return Err(corrupt(format!(
            "header length {len} is more than the {} bytes after it",
            rest.len()
        )));
    };
    let data_len = (rest.len() - head.len()) as u64;
    let text = std::str::from_utf8(head).map_err(|e| corrupt(format!("header: {e}")))?;
    let entries: serde_json::Map<String, serde_json::Value> =
        serde_json::from_str(text).map_err(|e| corrupt(format!("header: {e}")))?;
    let mut meta = None;
    let mut tensors = Vec::new();
    for (name, value) in entries {
        if name == "__metadata__" {
            let m: Metadata =
                serde_json::from_value(value).map_err(|e| WeightsError::Metadata {
                    file: file.to_path_buf(),
                    key: "__metadata__",
                    reason: e.to_string(),
                })?;
            meta = Some(m);
            continue;
        }
        let layout = |reason: String| WeightsError::Layout {
            file: file.to_path_buf(),
            tensor: name.clone(),
            reason,
        };
        let t: HeaderTensor =
            serde_json::from_value(value).map_err(|e| layout(format!("header entry: {e}")))?;
        if t.dtype != "F32" {
            return Err(WeightsError::Tensor {
                file: file.to_path_buf(),
                tensor: name,
                reason: format!("dtype {}, expected F32", t.dtype),
            });
        }
        let [start, end] = t.data_offsets;
        if start > end || end > data_len {
            return Err(layout(format!(
                "data offsets [{start}, {end}] are not within the {data_len}-byte data section"
            )));
        }
        let bytes_needed = t
            .shape
            .iter()
            .try_fold(4u64, |acc, &d| acc.checked_mul(d))
            .ok_or_else(|| layout(format!("shape {:?} overflows", t.shape)))?;
        if end - start != bytes_needed {
            return Err(layout(format!(
                "data offsets [{start}, {end}] hold {} bytes, shape {:?} of F32 needs {bytes_needed}",
                end - start,
                t.shape
            )));
        }
        tensors.push((start, end, name));
    }
    // The tensors must tile the data section in offset order, without gaps or overlaps.
    tensors.sort();
    let mut at = 0u64;
    for (start, end, name) in &tensors {
        if *start != at {
            return Err(WeightsError::Layout {
                file: file.to_path_buf(),
                tensor: name.clone(),
                reason: format!(
                    "data starts at byte {start}, expected {at} ({})",
                    if *start < at {
                        "overlaps the tensor before"
                    } else {
                        "leaves a gap"
                    }
                ),
            });
        }
        at = *end;
    }
    if at != data_len {
        return Err(corrupt(format!(
            "the tensors cover {at} bytes of the {data_len}-byte data section"
        )));
    }
    let meta = meta.unwrap_or(Metadata {
        format: None,
        model_config: None,
        param_ids: None,
    });
    match meta.format.as_deref() {
        Some(FORMAT) => {}
        other => {
            return Err(WeightsError::Format {
                file: file.to_path_buf(),
                found: other.map_or_else(|| "absent".to_string(), |f| format!("{f:?}")),
                expected: FORMAT,
            });
        }
    }
    Ok(Header { meta })
}

/// Read the model configuration of weights held in memory (the header, the metadata and the
/// configuration checked as [`load_bytes`] does, no tensor read, no network built); `file` names
/// them in errors.
pub fn read_config_bytes(file: &Path, bytes: &[u8]) -> Result<ModelConfig, WeightsError> {
    let header = read_header(file, bytes)?;
    config_from(file, &header.meta)
}

fn config_from(file: &Path, meta: &Metadata) -> Result<ModelConfig, WeightsError> {
    let m = |reason: String| WeightsError::Metadata {
        file: file.to_path_buf(),
        key: CONFIG_KEY,
        reason,
    };
    let text = meta
        .model_config
        .as_deref()
        .ok_or_else(|| m("absent".to_string()))?;
    let cfg: ModelConfig = serde_json::from_str(text).map_err(|e| m(e.to_string()))?;
    cfg.validate().map_err(|e| m(e.to_string()))?;
    Ok(cfg)
}

/// The trained weights that ship with the project (`controller/flowprojnet/weights/`), built into
/// the library so that every binary has them.
pub const EMBEDDED: &[u8] = include_bytes!("../weights/flowprojnet.safetensors");

/// Where [`EMBEDDED`] came from, for messages.
pub const EMBEDDED_NAME: &str = "controller/flowprojnet/weights/flowprojnet.safetensors (embedded)";

/// Load the embedded weights ([`EMBEDDED`]) into a new network on `device`.
pub fn load_embedded(device: &Device) -> Result<(FlowProjNet, ModelConfig), WeightsError> {
    load_bytes(Path::new(EMBEDDED_NAME), EMBEDDED, device)
}

/// Load `file` into a new network on `device` (its configuration from the metadata).
pub fn load(file: &Path, device: &Device) -> Result<(FlowProjNet, ModelConfig), WeightsError> {
    let bytes = read_bytes(file)?;
    load_bytes(file, &bytes, device)
}

/// Load weights held in memory; `file` names them in errors.
pub fn load_bytes(
    file: &Path,
    bytes: &[u8],
    device: &Device,
) -> Result<(FlowProjNet, ModelConfig), WeightsError> {
    let cfg = read_config_bytes(file, bytes)?;
    let model = FlowProjNet::new(&cfg, device).map_err(|e| WeightsError::Metadata {
        file: file.to_path_buf(),
        key: CONFIG_KEY,
        reason: e.to_string(),
    })?;
    let model = load_into(file, bytes, model)?;
    Ok((model, cfg))
}

/// Load the tensors of `file` into an existing network of the same configuration.
pub fn load_into_model(file: &Path, model: FlowProjNet) -> Result<FlowProjNet, WeightsError> {
    let bytes = read_bytes(file)?;
    load_into(file, &bytes, model)
}

fn load_into(file: &Path, bytes: &[u8], model: FlowProjNet) -> Result<FlowProjNet, WeightsError> {
    let corrupt = |e: safetensors::SafeTensorError| WeightsError::Corrupt {
        file: file.to_path_buf(),
        reason: e.to_string(),
    };
    let header = read_header(file, bytes)?;
    let st = SafeTensors::deserialize(bytes).map_err(corrupt)?;
    let ids: HashMap<String, u64> = match &header.meta.param_ids {
        Some(text) => serde_json::from_str(text).map_err(|e| WeightsError::Metadata {
            file: file.to_path_buf(),
            key: PARAM_IDS_KEY,
            reason: e.to_string(),
        })?,
        None => HashMap::new(),
    };
    let mut loader = Loader {
        path: Vec::new(),
        st: &st,
        ids,
        file,
        used: HashSet::new(),
        error: None,
    };
    let model = model.map(&mut loader);
    if let Some(e) = loader.error {
        return Err(e);
    }
    let mut names = st.names();
    names.sort();
    if let Some(extra) = names.into_iter().find(|n| !loader.used.contains(*n)) {
        return Err(WeightsError::UnexpectedTensor {
            file: file.to_path_buf(),
            tensor: extra.to_string(),
        });
    }
    Ok(model)
}
