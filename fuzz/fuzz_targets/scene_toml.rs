//! The scene configuration on arbitrary text: parse, validate, and a valid scene must survive its
//! own TOML round trip.

#![no_main]

use flowbot_twin::SceneConfig;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(cfg) = SceneConfig::from_toml_str(text, "fuzz") else {
        return;
    };
    cfg.validate().expect("from_toml_str validated it");
    let again = cfg.to_toml();
    if let Err(e) = SceneConfig::from_toml_str(&again, "fuzz (round trip)") {
        panic!("a valid scene does not read back from its own TOML: {e}\n{again}");
    }
});
