//! FlowProjNet: a PointNet++ over xyz plus the part-mask channel that predicts per point the
//! Articulation Flow f_p and the Articulation Projection r_p, with a classification head for the
//! articulation type (revolute or prismatic).

pub mod dataset;
