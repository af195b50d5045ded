//! The URDF parser on arbitrary text, then the conversion to an MJCF object with every movable
//! joint as a part (mesh files resolve against a folder that does not exist).

#![no_main]

use std::path::Path;

use flowbot_objects::urdf::{UrdfOptions, UrdfPart, parse_urdf};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(urdf) = parse_urdf(text, Path::new("/nonexistent-flowbot-fuzz/mobility.urdf")) else {
        return;
    };
    let _ = urdf.link_names();
    let joints = urdf.movable_joints();
    let _ = joints.iter().map(|j| j.to_string()).count();
    let mut options = UrdfOptions::default();
    options.parts = joints
        .iter()
        .enumerate()
        .take(4)
        .map(|(i, j)| UrdfPart {
            name: format!("part{i}"),
            joint: j.name.clone(),
        })
        .collect();
    let _ = urdf.to_object(&options);
});
