//! The weights loader on arbitrary bytes: the safetensors header's layout, the metadata (format,
//! model configuration, parameter ids) and, for small networks, the tensors into a network.

#![no_main]

use std::path::Path;

use flowbot_flowprojnet::burn::tensor::Device;
use flowbot_flowprojnet::weights;
use libfuzzer_sys::fuzz_target;

/// Networks up to this many parameters are built and loaded (a valid configuration may ask for
/// up to `config::MAX_PARAMETERS`, 256 MiB, which is allowed but too slow for a fuzz iteration).
const LOAD_MAX_PARAMETERS: usize = 1 << 20;

fuzz_target!(|data: &[u8]| {
    let file = Path::new("fuzz.safetensors");
    if let Ok(cfg) = weights::read_config_bytes(file, data)
        && cfg.parameter_count() <= LOAD_MAX_PARAMETERS
    {
        let _ = weights::load_bytes(file, data, &Device::flex());
    }
});
