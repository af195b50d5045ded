//! The settings digest: a hash of everything that decides an episode's result (scene,
//! controller, episode options, perception weights), recorded with every result row.
//!
//! A resume reuses a row only when its digest equals the digest of the settings asked for
//! now; otherwise the evaluation refuses to mix the two experiments and names the parts of
//! the settings that differ (`--fresh` or another output folder starts a new one).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// Named parts of the settings (`scene`, `controller`, `episode`, `perception`), each the
/// JSON value it was hashed from.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Settings {
    /// Part name → its settings.
    pub parts: BTreeMap<String, serde_json::Value>,
}

/// The first 16 hex digits of the SHA-256 of `bytes`.
pub fn short_hash(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    d.iter().take(8).map(|b| format!("{b:02x}")).collect()
}

impl Settings {
    /// Add a named part.
    pub fn with(mut self, name: &str, value: serde_json::Value) -> Self {
        self.parts.insert(name.to_string(), value);
        self
    }

    /// The digest of one part (`None` if absent).
    pub fn part_digest(&self, name: &str) -> Option<String> {
        self.parts
            .get(name)
            .map(|v| short_hash(v.to_string().as_bytes()))
    }

    /// The digest of all parts together.
    pub fn digest(&self) -> String {
        let joined: String = self
            .parts
            .keys()
            .map(|k| format!("{k}={};", self.part_digest(k).unwrap_or_default()))
            .collect();
        short_hash(joined.as_bytes())
    }

    /// The names of the parts that differ between `self` and `other` (present in one only, or
    /// with different values), and within a differing object-valued part, its top-level fields
    /// that differ (`controller.horizon_steps`).
    pub fn differences(&self, other: &Settings) -> Vec<String> {
        let mut names: Vec<&String> = self.parts.keys().chain(other.parts.keys()).collect();
        names.sort();
        names.dedup();
        let mut out = Vec::new();
        for n in names {
            match (self.parts.get(n), other.parts.get(n)) {
                (Some(a), Some(b)) if a == b => {}
                (Some(serde_json::Value::Object(a)), Some(serde_json::Value::Object(b))) => {
                    let mut fields: Vec<&String> = a.keys().chain(b.keys()).collect();
                    fields.sort();
                    fields.dedup();
                    let diff: Vec<String> = fields
                        .into_iter()
                        .filter(|f| a.get(*f) != b.get(*f))
                        .map(|f| format!("{n}.{f}"))
                        .collect();
                    if diff.is_empty() {
                        out.push(n.clone());
                    } else {
                        out.extend(diff);
                    }
                }
                _ => out.push(n.clone()),
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn when_one_field_changes_expect_another_digest_and_the_field_named() {
        let a = Settings::default()
            .with("controller", json!({"horizon_steps": 4, "rate_hz": 1000}))
            .with("episode", json!({"latency_s": 0.1}));
        let mut b = a.clone();
        assert_eq!(a.digest(), b.digest());
        b = b.with("controller", json!({"horizon_steps": 8, "rate_hz": 1000}));
        assert_ne!(a.digest(), b.digest());
        assert_eq!(a.differences(&b), ["controller.horizon_steps"]);
        let c = a.clone().with("perception", json!("abc"));
        assert_eq!(a.differences(&c), ["perception"]);
        assert_eq!(a.digest().len(), 16);
    }
}
