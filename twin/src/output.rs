//! Writers for observation outputs: 16-bit depth PNG (millimetres, RealSense convention), an 8-bit
//! preview, a segmentation PNG, and an ASCII PLY with segmentation, mask, flow and projection.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use crate::error::{Result, TwinError};
use crate::observation::{DepthImage, Observation};

fn out_err(path: &Path, e: impl ToString) -> TwinError {
    TwinError::Output {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn write_png(
    path: &Path,
    w: usize,
    h: usize,
    color: png::ColorType,
    depth: png::BitDepth,
    bytes: &[u8],
) -> Result<()> {
    let file = File::create(path).map_err(|e| out_err(path, e))?;
    let mut enc = png::Encoder::new(BufWriter::new(file), w as u32, h as u32);
    enc.set_color(color);
    enc.set_depth(depth);
    let mut writer = enc.write_header().map_err(|e| out_err(path, e))?;
    writer
        .write_image_data(bytes)
        .map_err(|e| out_err(path, e))?;
    writer.finish().map_err(|e| out_err(path, e))
}

/// 16-bit grayscale depth in millimetres (0 = no return).
pub fn write_depth_png16(path: &Path, d: &DepthImage) -> Result<()> {
    let mut bytes = Vec::with_capacity(d.depth_m.len() * 2);
    for z in &d.depth_m {
        let mm = (z * 1000.0).round().clamp(0.0, 65535.0) as u16;
        bytes.extend_from_slice(&mm.to_be_bytes());
    }
    write_png(
        path,
        d.width,
        d.height,
        png::ColorType::Grayscale,
        png::BitDepth::Sixteen,
        &bytes,
    )
}

/// Segment colours: background, robot, object base, parts.
const PALETTE: [[u8; 3]; 8] = [
    [90, 90, 100],
    [200, 60, 50],
    [200, 170, 120],
    [60, 140, 220],
    [80, 200, 120],
    [220, 200, 60],
    [180, 90, 200],
    [80, 210, 210],
];

/// 8-bit RGB preview: segment colour shaded by depth (near = bright); black where no return.
pub fn write_depth_preview_png(path: &Path, d: &DepthImage) -> Result<()> {
    let valid: Vec<f64> = d.depth_m.iter().copied().filter(|z| *z > 0.0).collect();
    let (lo, hi) = valid
        .iter()
        .fold((f64::MAX, 0.0f64), |(a, b), z| (a.min(*z), b.max(*z)));
    let span = (hi - lo).max(1e-3);
    let mut bytes = Vec::with_capacity(d.depth_m.len() * 3);
    for (z, s) in d.depth_m.iter().zip(&d.segment) {
        if *z <= 0.0 {
            bytes.extend_from_slice(&[0, 0, 0]);
            continue;
        }
        let shade = 1.0 - 0.65 * ((z - lo) / span);
        let c = PALETTE[(*s as usize).min(PALETTE.len() - 1)];
        bytes.extend(c.iter().map(|v| (*v as f64 * shade) as u8));
    }
    write_png(
        path,
        d.width,
        d.height,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        &bytes,
    )
}

/// 8-bit segment-id image (255 = no return).
pub fn write_segmentation_png(path: &Path, d: &DepthImage) -> Result<()> {
    write_png(
        path,
        d.width,
        d.height,
        png::ColorType::Grayscale,
        png::BitDepth::Eight,
        &d.segment,
    )
}

/// ASCII PLY: x y z, segment id, mask, flow (fx fy fz), projection (rx ry rz).
pub fn write_ply(path: &Path, o: &Observation, segment_names: &[String]) -> Result<()> {
    let file = File::create(path).map_err(|e| out_err(path, e))?;
    let mut w = BufWriter::new(file);
    let io = |e: std::io::Error| out_err(path, e);
    writeln!(w, "ply\nformat ascii 1.0").map_err(io)?;
    writeln!(
        w,
        "comment flowbot observation at t = {} s, target part '{}'",
        o.time_s, o.target_part
    )
    .map_err(io)?;
    for (i, n) in segment_names.iter().enumerate() {
        writeln!(w, "comment segment {i} = {n}").map_err(io)?;
    }
    writeln!(w, "element vertex {}", o.points.len()).map_err(io)?;
    for p in ["x", "y", "z"] {
        writeln!(w, "property double {p}").map_err(io)?;
    }
    writeln!(w, "property uchar segment\nproperty uchar mask").map_err(io)?;
    for p in ["flow_x", "flow_y", "flow_z", "proj_x", "proj_y", "proj_z"] {
        writeln!(w, "property double {p}").map_err(io)?;
    }
    writeln!(w, "end_header").map_err(io)?;
    for i in 0..o.points.len() {
        let p = o.points[i];
        let f = o.labels.flow[i];
        let r = o.labels.projection[i];
        writeln!(
            w,
            "{} {} {} {} {} {} {} {} {} {} {}",
            p[0],
            p[1],
            p[2],
            o.segments[i].id(),
            o.mask[i] as u8,
            f[0],
            f[1],
            f[2],
            r[0],
            r[1],
            r[2]
        )
        .map_err(io)?;
    }
    w.flush().map_err(io)
}
