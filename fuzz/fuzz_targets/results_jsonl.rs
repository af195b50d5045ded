//! The results log reader (`eval`'s resume) on arbitrary bytes, with the invariants of its tail
//! repair: a torn tail is cut at a line boundary, and what is kept reads back clean with the same
//! rows.

#![no_main]

use std::path::Path;

use flowbot_tools::results_log::{Tail, read_rows};
use libfuzzer_sys::fuzz_target;
use serde_json::Value;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("results.jsonl");
    let Ok((rows, tail)) = read_rows::<Value>(data, path) else {
        return;
    };
    match tail {
        Tail::Clean => {}
        Tail::MissingNewline => {
            assert!(!data.is_empty() && data.last() != Some(&b'\n'));
            let mut fixed = data.to_vec();
            fixed.push(b'\n');
            let (again, tail) = read_rows::<Value>(&fixed, path).expect("repaired log reads");
            assert_eq!(tail, Tail::Clean);
            assert_eq!(again, rows);
        }
        Tail::Torn { keep_bytes } => {
            assert!(keep_bytes < data.len());
            assert!(keep_bytes == 0 || data[keep_bytes - 1] == b'\n');
            let (again, tail) =
                read_rows::<Value>(&data[..keep_bytes], path).expect("repaired log reads");
            assert_eq!(tail, Tail::Clean);
            assert_eq!(again, rows);
        }
    }
});
