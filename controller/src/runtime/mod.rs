//! The fixed-rate runtime: lifecycle, state machine, command validation, reflexes and the
//! allocation-free tick.

pub mod config;
pub mod controller;
pub mod history;
pub mod reflex;
pub mod rest_move;
pub mod validation;

pub use config::{ControllerConfig, ImpedanceConfig, Policy};
pub use controller::{
    Controller, FaultReport, Lifecycle, Pending, Phase, ReplanRecord, TickStatus,
};
pub use history::{CycleRecord, History};
pub use reflex::Reflex;
pub use rest_move::RestMove;
pub use validation::CommandValidator;
