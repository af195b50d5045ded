//! The training-data format: safetensors shards of fixed-size point clouds with labels, and a JSON
//! index.
