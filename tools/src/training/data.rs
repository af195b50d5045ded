//! Loading a dataset split into labelled clouds (rayon over shards).

use std::path::Path;

use anyhow::{Context, Result};
use flowbot_flowprojnet::LabelledCloud;
use flowbot_flowprojnet::dataset::{DatasetIndex, read_index, read_shard};
use rayon::prelude::*;
use serde::Serialize;

/// One split in memory.
pub struct Split {
    /// Clouds.
    pub clouds: Vec<LabelledCloud>,
    /// Position of each cloud's object in the index's instances.
    pub instances: Vec<u32>,
    /// Opening of each cloud's target joint: 0 closed … 1 open.
    pub joint_fractions: Vec<f32>,
}

impl Split {
    /// Keep only the clouds whose target joint is opened by at most `max_fraction`.
    pub fn keep_fraction_at_most(&mut self, max_fraction: f32) {
        let mut keep = self.joint_fractions.iter().map(|f| *f <= max_fraction);
        let kept: (Vec<_>, Vec<_>) = std::mem::take(&mut self.clouds)
            .into_iter()
            .zip(std::mem::take(&mut self.instances))
            .filter(|_| keep.next().unwrap_or(false))
            .unzip();
        (self.clouds, self.instances) = kept;
        self.joint_fractions.retain(|f| *f <= max_fraction);
    }
}

/// Read `dir/index.json`.
pub fn index(dir: &Path) -> Result<DatasetIndex> {
    read_index(dir).with_context(|| format!("dataset index in {}", dir.display()))
}

/// Every sample of `split`.
pub fn load_split(dir: &Path, index: &DatasetIndex, split: &str) -> Result<Split> {
    let shards: Vec<_> = index.shards_of(split).collect();
    let loaded: Vec<_> = shards
        .par_iter()
        .map(|s| {
            let path = DatasetIndex::shard_path(dir, s);
            read_shard(&path).with_context(|| format!("shard {}", path.display()))
        })
        .collect::<Result<_>>()?;
    let mut clouds = Vec::new();
    let mut instances = Vec::new();
    let mut joint_fractions = Vec::new();
    for samples in loaded {
        for s in &samples {
            clouds.push(LabelledCloud::from(s));
            instances.push(s.instance);
            joint_fractions.push(s.joint_fraction);
        }
    }
    Ok(Split {
        clouds,
        instances,
        joint_fractions,
    })
}

/// Category of an instance position ("unknown" when out of range).
pub fn category(index: &DatasetIndex, instance: u32) -> &str {
    index
        .instances
        .get(instance as usize)
        .map_or("unknown", |i| i.category.as_str())
}

/// What the training record keeps of the index.
#[derive(Debug, Clone, Serialize)]
pub struct IndexSummary {
    /// Points per sample.
    pub num_points: usize,
    /// Generator seed.
    pub seed: u64,
    /// Format version.
    pub version: u32,
    /// Instances per split.
    pub instances: std::collections::BTreeMap<String, usize>,
    /// Samples per split.
    pub samples: std::collections::BTreeMap<String, usize>,
    /// Categories per split.
    pub categories: std::collections::BTreeMap<String, Vec<String>>,
}

/// Summarise an index.
pub fn summary(index: &DatasetIndex) -> IndexSummary {
    let mut instances = std::collections::BTreeMap::new();
    let mut categories: std::collections::BTreeMap<String, Vec<String>> = Default::default();
    for i in &index.instances {
        *instances.entry(i.split.clone()).or_insert(0) += 1;
        let c = categories.entry(i.split.clone()).or_default();
        if !c.contains(&i.category) {
            c.push(i.category.clone());
        }
    }
    let mut samples = std::collections::BTreeMap::new();
    for s in &index.shards {
        *samples.entry(s.split.clone()).or_insert(0) += s.samples;
    }
    IndexSummary {
        num_points: index.num_points,
        seed: index.seed,
        version: index.version,
        instances,
        samples,
        categories,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use flowbot_flowprojnet::input::CloudInput;

    fn cloud(x: f32) -> LabelledCloud {
        LabelledCloud {
            input: CloudInput {
                points: vec![[x, 0.0, 0.0]],
                mask: vec![true],
                num_valid: 1,
            },
            flow: vec![[0.0, 0.0, 1.0]],
            projection: vec![[0.0; 3]],
            joint_type: 0,
            axis: [0.0, 1.0, 0.0],
            origin_m: [0.0; 3],
            camera_m: [2.0, 0.0, 1.0],
        }
    }

    #[test]
    fn when_clouds_are_kept_by_opening_expect_clouds_instances_and_fractions_to_stay_aligned() {
        let fractions = [0.0, 0.5, 0.1, 0.9, 0.05];
        let mut split = Split {
            clouds: (0..5).map(|i| cloud(i as f32)).collect(),
            instances: vec![10, 11, 12, 13, 14],
            joint_fractions: fractions.to_vec(),
        };
        split.keep_fraction_at_most(0.1);
        assert_eq!(split.instances, [10, 12, 14]);
        assert_eq!(split.joint_fractions, [0.0, 0.1, 0.05]);
        let xs: Vec<f32> = split.clouds.iter().map(|c| c.input.points[0][0]).collect();
        assert_eq!(xs, [0.0, 2.0, 4.0]);
        split.keep_fraction_at_most(0.0);
        assert_eq!(split.instances, [10]);
        assert_eq!(split.clouds.len(), 1);
    }
}
