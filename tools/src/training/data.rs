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
    for samples in loaded {
        for s in &samples {
            clouds.push(LabelledCloud::from(s));
            instances.push(s.instance);
        }
    }
    Ok(Split { clouds, instances })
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
