//! `flowbot observe`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use flowbot_tools::outln;
use flowbot_tools::output::{check_folder, prepare_folder, write_atomic};
use flowbot_twin::output::{
    write_depth_png16, write_depth_preview_png, write_ply, write_segmentation_png,
};
use flowbot_twin::{Segment, Twin};
use nalgebra::Vector3;
use serde_json::json;

use crate::SceneArgs;

/// Render one observation of the scene and write it.
///
/// Writes into OUT: depth.png (16-bit, millimetres), depth_preview.png (segment colours shaded by
/// depth), segmentation.png (segment id per pixel), cloud.ply (sampled points with segment, mask,
/// flow and projection), scene.xml, summary.json; prints the summary.
#[derive(Debug, Args)]
pub struct ObserveCmd {
    #[command(flatten)]
    scene: SceneArgs,
    /// Output folder.
    #[arg(long, short, default_value = "out/observe")]
    out: PathBuf,
    /// Number of points after farthest point sampling (overrides observation.num_points).
    #[arg(long)]
    points: Option<usize>,
    /// Seed for sampling and noise (overrides observation.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Turn the depth noise and dropout model on.
    #[arg(long)]
    noise: bool,
    /// Keep robot points in the cloud.
    #[arg(long)]
    include_robot: bool,
    /// Opening of the target part as a fraction of its range (0 closed … 1 open).
    #[arg(long)]
    opening: Option<f64>,
}

impl ObserveCmd {
    /// Run the command.
    pub fn run(self) -> Result<()> {
        let mut cfg = super::load_config(&self.scene)?;
        if let Some(n) = self.points {
            cfg.observation.num_points = n;
        }
        if let Some(s) = self.seed {
            cfg.observation.seed = s;
        }
        cfg.observation.noise.enabled |= self.noise;
        cfg.observation.include_robot |= self.include_robot;
        // The images are the product here: cast every pixel.
        cfg.observation.crop_to_object = false;
        cfg.validate()?;
        check_folder(&self.out)?;
        let mut twin = Twin::new(&cfg)?;
        if let Some(f) = self.opening {
            anyhow::ensure!(
                (0.0..=1.0).contains(&f),
                "--opening {f}: must be within 0 … 1"
            );
            twin.set_part_opening(twin.target_part(), f)?;
        }
        let obs = twin.observe()?;
        prepare_folder(&self.out)?;
        let file = |n: &str| self.out.join(n);
        let mut segment_names = vec![
            "background".to_string(),
            "robot".into(),
            "object_base".into(),
        ];
        segment_names.extend(twin.parts().iter().map(|p| format!("part:{}", p.name)));
        write_depth_png16(&file("depth.png"), &obs.depth)?;
        write_depth_preview_png(&file("depth_preview.png"), &obs.depth)?;
        write_segmentation_png(&file("segmentation.png"), &obs.depth)?;
        write_ply(&file("cloud.ply"), &obs, &segment_names)?;
        write_atomic(&file("scene.xml"), twin.scene_xml().as_bytes())?;

        let mut pixel_counts: BTreeMap<String, usize> = BTreeMap::new();
        for s in &obs.depth.segment {
            let name = if *s == 255 {
                "no_return".to_string()
            } else {
                segment_names
                    .get(*s as usize)
                    .cloned()
                    .unwrap_or_else(|| s.to_string())
            };
            *pixel_counts.entry(name).or_default() += 1;
        }
        let mut point_counts: BTreeMap<String, usize> = BTreeMap::new();
        for s in &obs.segments {
            *point_counts
                .entry(segment_names[s.id() as usize].clone())
                .or_default() += 1;
        }
        // Label self-checks: p + r on the axis, r ⟂ ω.
        let w = Vector3::from(obs.axis.axis);
        let v = Vector3::from(obs.axis.origin);
        let (mut on_axis, mut perp, mut max_flow) = (0.0f64, 0.0f64, 0.0f64);
        for i in (0..obs.points.len()).filter(|i| obs.mask[*i]) {
            let foot = Vector3::from(obs.points[i]) + Vector3::from(obs.labels.projection[i]);
            on_axis = on_axis.max((foot - v).cross(&w).norm());
            perp = perp.max(Vector3::from(obs.labels.projection[i]).dot(&w).abs());
            max_flow = max_flow.max(Vector3::from(obs.labels.flow[i]).norm());
        }
        let target = &twin.parts()[twin.target_part()];
        let summary = json!({
            "time_s": obs.time_s,
            "camera": {
                "name": cfg.camera.name, "width_px": cfg.camera.width_px, "height_px": cfg.camera.height_px,
                "fx_px": cfg.camera.fx_px, "fy_px": cfg.camera.fy_px, "position_m": obs.camera_position, "look_at_m": cfg.camera.look_at_m,
            },
            "pixels": pixel_counts,
            "points_before_sampling": obs.candidates,
            "points": obs.points.len(),
            "points_by_segment": point_counts,
            "target": {
                "part": target.name, "joint_type": target.joint_type, "joint_value": twin.part_qpos(twin.target_part()),
                "closed": target.closed, "open": target.open, "axis": obs.axis.axis, "origin_m": obs.axis.origin,
                "masked_points": obs.mask.iter().filter(|m| **m).count(),
            },
            "label_checks": { "max_flow_norm": max_flow, "max_foot_distance_from_axis_m": on_axis, "max_abs_r_dot_axis_m": perp },
            "robot_occludes_object_pixels": obs.depth.segment.iter().filter(|s| **s == Segment::Robot.id()).count(),
            "timings_s": obs.timings,
            "files": ["depth.png", "depth_preview.png", "segmentation.png", "cloud.ply", "scene.xml", "summary.json"],
        });
        let text = serde_json::to_string_pretty(&summary)?;
        write_atomic(&file("summary.json"), text.as_bytes())?;
        outln!("{text}")?;
        outln!(
            "wrote {}/{{depth.png, depth_preview.png, segmentation.png, cloud.ply, scene.xml, summary.json}}",
            self.out.display()
        )?;
        // Segments 0 and 1 are the floor and the robot; the object is 2 and up.
        let object_points = obs.segments.iter().filter(|s| s.id() >= 2).count();
        anyhow::ensure!(
            object_points > 0,
            "the object is out of the camera's view: 0 of the {} points are on it (camera at \
             {:?} m looking at {:?} m); check the object's placement and the camera (the \
             images in {} show what the camera sees)",
            obs.points.len(),
            obs.camera_position,
            cfg.camera.look_at_m,
            self.out.display()
        );
        if obs.mask.iter().all(|m| !m) {
            eprintln!(
                "warning: the target part '{}' shows no points in this view",
                target.name
            );
        }
        Ok(())
    }
}
