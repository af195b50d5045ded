//! `flowbot objects`: the procedural benchmark — list, show, manifest.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use flowbot_objects::benchmark::{Category, Split, ids_in, instance, manifest, split_of};
use flowbot_tools::output::write_atomic;
use flowbot_tools::{out, outln};
use flowbot_twin::output::write_depth_preview_png;
use flowbot_twin::{SceneConfig, Twin};
use serde_json::json;

/// Browse the 21-category object benchmark.
#[derive(Debug, Args)]
pub struct ObjectsCmd {
    #[command(subcommand)]
    command: ObjectsSub,
}

#[derive(Debug, Subcommand)]
enum ObjectsSub {
    /// List instance ids by category and split (counts per category, or every id with --ids).
    List {
        /// Only this split: train, test_instance, test_category.
        #[arg(long)]
        split: Option<String>,
        /// Only this category.
        #[arg(long)]
        category: Option<String>,
        /// Print every id instead of the counts.
        #[arg(long)]
        ids: bool,
    },
    /// Write one instance: its standalone MJCF, the scene MJCF, a rendered PNG (segment colours
    /// shaded by depth, the part half open beside the closed view) and its parameters.
    Show {
        /// Instance id, e.g. microwave-0007.
        id: String,
        /// Output folder.
        #[arg(long, short, default_value = "out/objects")]
        out: PathBuf,
    },
    /// Write the manifest (every instance, its split, target part and joint, start and goal
    /// values) as JSON and CSV, and print the counts per category and split.
    Manifest {
        /// Output folder.
        #[arg(long, short, default_value = "out/objects")]
        out: PathBuf,
    },
}

fn parse_filters(
    split: &Option<String>,
    category: &Option<String>,
) -> Result<(Option<Split>, Option<Category>)> {
    let s = match split.as_deref() {
        None | Some("all") => None,
        Some(s) => Some(Split::from_name(s).with_context(|| {
            format!("--split {s}: expected train, test_instance, test_category or all")
        })?),
    };
    let c = match category.as_deref() {
        None => None,
        Some(c) => Some(Category::from_name(c).with_context(|| {
            format!(
                "--category {c}: unknown; known: {}",
                Category::ALL.map(|c| c.name()).join(", ")
            )
        })?),
    };
    Ok((s, c))
}

fn counts_table() -> String {
    let mut t = String::from(
        "| category | group | train | test_instance | test_category | joint |\n|---|---|---|---|---|---|\n",
    );
    for c in Category::ALL {
        let n = |s: Split| (0..c.count()).filter(|i| split_of(c, *i) == s).count();
        let e = instance(&format!("{}-0000", c.name()))
            .expect("first instance")
            .entry;
        t += &format!(
            "| {} | {} | {} | {} | {} | {:?} |\n",
            c.name(),
            if c.is_training() {
                "training"
            } else {
                "held out"
            },
            n(Split::Train),
            n(Split::TestInstance),
            n(Split::TestCategory),
            e.joint_type
        );
    }
    t
}

impl ObjectsCmd {
    /// Run the command.
    pub fn run(self) -> Result<()> {
        match self.command {
            ObjectsSub::List {
                split,
                category,
                ids,
            } => {
                let (s, c) = parse_filters(&split, &category)?;
                if ids {
                    for id in ids_in(s, c) {
                        outln!("{id}")?;
                    }
                } else {
                    for cat in Category::ALL.iter().filter(|k| c.is_none_or(|c| c == **k)) {
                        let n = ids_in(s, Some(*cat)).len();
                        if n > 0 {
                            outln!(
                                "{:<18} {:<9} {n:>3} instances ({}-0000 …)",
                                cat.name(),
                                if cat.is_training() {
                                    "training"
                                } else {
                                    "held out"
                                },
                                cat.name()
                            )?;
                        }
                    }
                    outln!("{} instances", ids_in(s, c).len())?;
                }
                Ok(())
            }
            ObjectsSub::Show { id, out } => {
                let inst = instance(&id)?;
                std::fs::create_dir_all(&out)
                    .with_context(|| format!("creating {}", out.display()))?;
                let object_xml = out.join(format!("{id}.xml"));
                write_atomic(&object_xml, inst.model.to_mjcf().as_bytes())?;
                let mut cfg = SceneConfig::for_instance(&id)?;
                cfg.observation.crop_to_object = false;
                let mut twin = Twin::new(&cfg)?;
                write_atomic(
                    &out.join(format!("{id}_scene.xml")),
                    twin.scene_xml().as_bytes(),
                )?;
                let closed = twin.observe()?;
                write_depth_preview_png(&out.join(format!("{id}.png")), &closed.depth)?;
                twin.set_part_opening(twin.target_part(), 0.5)?;
                let half = twin.observe()?;
                write_depth_preview_png(&out.join(format!("{id}_half_open.png")), &half.depth)?;
                let masked = closed.mask.iter().filter(|m| **m).count();
                let summary = json!({
                    "entry": inst.entry,
                    "params": inst.params.iter().map(|(k, v)| json!({"name": k, "value": v})).collect::<Vec<_>>(),
                    "pose": {"position_m": inst.pose.position_m, "yaw_rad": inst.pose.yaw_rad},
                    "stand_m": inst.stand_m,
                    "handle_world_m": inst.handle_world_m,
                    "points_on_target_part": masked,
                    "points": closed.points.len(),
                });
                write_atomic(
                    &out.join(format!("{id}.json")),
                    &serde_json::to_vec_pretty(&summary)?,
                )?;
                outln!("{}", serde_json::to_string_pretty(&summary)?)?;
                outln!(
                    "wrote {}/{{{id}.xml, {id}_scene.xml, {id}.png, {id}_half_open.png, {id}.json}}",
                    out.display()
                )?;
                Ok(())
            }
            ObjectsSub::Manifest { out } => {
                std::fs::create_dir_all(&out)
                    .with_context(|| format!("creating {}", out.display()))?;
                let m = manifest();
                write_atomic(&out.join("manifest.json"), &serde_json::to_vec_pretty(&m)?)?;
                let mut csv = String::from(
                    "id,category,split,seed,part,joint,joint_type,closed,open,motion,handle_height_m\n",
                );
                for e in &m {
                    csv += &format!(
                        "{},{},{},{},{},{},{:?},{:.6},{:.6},{:?},{:.4}\n",
                        e.id,
                        e.category.name(),
                        e.split.name(),
                        e.seed,
                        e.part,
                        e.joint,
                        e.joint_type,
                        e.closed,
                        e.open,
                        e.motion,
                        e.handle_height_m
                    );
                }
                write_atomic(&out.join("manifest.csv"), csv.as_bytes())?;
                out!("{}", counts_table())?;
                outln!(
                    "{} instances; wrote {}/{{manifest.json, manifest.csv}}",
                    m.len(),
                    out.display()
                )?;
                Ok(())
            }
        }
    }
}
