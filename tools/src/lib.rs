//! The library half of the `flowbot` command line: what its commands share and what the fuzz
//! targets and tests call directly.
//!
//! - [`output`]: output files written whole or not at all (a temporary name, then a rename),
//!   and standard output whose closed pipe ends the command quietly.
//! - [`results_log`]: the append-only JSONL log of finished episodes behind `eval`'s resume,
//!   with one write per row and a torn last line repaired on resume.
//! - [`settings_digest`]: the digest of everything that decides an episode's result, recorded
//!   with every row and checked before a resume reuses it.

pub mod output;
pub mod results_log;
pub mod settings_digest;
