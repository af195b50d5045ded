//! The results log: one JSON row per finished episode, appended as soon as it finishes, so an
//! interrupted evaluation resumes where it stopped.
//!
//! Each row is one `write_all` of the row and its newline on a file opened for appending. A
//! kill can still leave a torn last line; [`ResultsLog::open`] cuts it off (that episode runs
//! again) and says so. A line in the middle that is not a row, or not UTF-8, is an error that
//! names the file and the line: it is never skipped silently, and never glued onto.

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::Serialize;
use serde::de::DeserializeOwned;

/// The log could not be read, repaired or appended to.
#[derive(Debug, thiserror::Error)]
pub enum ResultsLogError {
    /// Reading, repairing or appending failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The log.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The path is a folder (or another non-file).
    #[error("{}: is not a regular file (the results log must be a file)", path.display())]
    NotAFile {
        /// The path.
        path: PathBuf,
    },
    /// A line before the last is not valid UTF-8.
    #[error(
        "{}:{line}: not UTF-8 text (byte {byte} of the line); remove the line or rerun with --fresh",
        path.display()
    )]
    NotUtf8 {
        /// The log.
        path: PathBuf,
        /// Line number, from 1.
        line: usize,
        /// Byte offset of the first invalid byte within the line.
        byte: usize,
    },
    /// A line before the last is not a result row.
    #[error(
        "{}:{line}: not a result row ({reason}); remove the line or rerun with --fresh",
        path.display()
    )]
    BadRow {
        /// The log.
        path: PathBuf,
        /// Line number, from 1.
        line: usize,
        /// What the JSON reader said.
        reason: String,
    },
    /// A row could not be serialised.
    #[error("serialising a result row: {0}")]
    Serialise(#[from] serde_json::Error),
}

/// What must be done to the end of the log before appending.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tail {
    /// The log ends with a newline (or is empty).
    Clean,
    /// The last line is a whole row without its newline: append one.
    MissingNewline,
    /// The last line is torn (cut off mid-row): truncate the log to `keep_bytes`.
    Torn {
        /// Length of the log up to and including the last newline.
        keep_bytes: usize,
    },
}

/// The rows of a log's bytes, and the state of its tail. `path` only names the log in errors.
pub fn read_rows<T: DeserializeOwned>(
    bytes: &[u8],
    path: &Path,
) -> Result<(Vec<T>, Tail), ResultsLogError> {
    let mut rows = Vec::new();
    let mut start = 0;
    let mut line_no = 0;
    while start < bytes.len() {
        line_no += 1;
        let (end, last_without_newline) = match bytes[start..].iter().position(|&b| b == b'\n') {
            Some(i) => (start + i, false),
            None => (bytes.len(), true),
        };
        let line = &bytes[start..end];
        let parsed = std::str::from_utf8(line)
            .map_err(|e| (true, e.valid_up_to(), e.to_string()))
            .and_then(|text| {
                if text.trim().is_empty() {
                    Ok(None)
                } else {
                    serde_json::from_str::<T>(text)
                        .map(Some)
                        .map_err(|e| (false, 0, e.to_string()))
                }
            });
        match parsed {
            Ok(row) => {
                rows.extend(row);
                if last_without_newline {
                    return Ok((rows, Tail::MissingNewline));
                }
            }
            Err(_) if last_without_newline => {
                return Ok((rows, Tail::Torn { keep_bytes: start }));
            }
            Err((true, byte, _)) => {
                return Err(ResultsLogError::NotUtf8 {
                    path: path.to_path_buf(),
                    line: line_no,
                    byte,
                });
            }
            Err((false, _, reason)) => {
                return Err(ResultsLogError::BadRow {
                    path: path.to_path_buf(),
                    line: line_no,
                    reason,
                });
            }
        }
        start = end + 1;
    }
    Ok((rows, Tail::Clean))
}

/// An open results log: rows are appended one `write_all` each, from any thread.
pub struct ResultsLog {
    path: PathBuf,
    file: Mutex<File>,
}

impl ResultsLog {
    /// Open (or create) the log at `path`, repair a torn tail, and return the rows already in
    /// it with a note on the repair (`None` when nothing was repaired).
    pub fn open<T: DeserializeOwned>(
        path: &Path,
    ) -> Result<(Self, Vec<T>, Option<String>), ResultsLogError> {
        let io = |source| ResultsLogError::Io {
            path: path.to_path_buf(),
            source,
        };
        if path.exists() && !path.is_file() {
            return Err(ResultsLogError::NotAFile {
                path: path.to_path_buf(),
            });
        }
        let mut file = OpenOptions::new()
            .create(true)
            .read(true)
            .append(true)
            .open(path)
            .map_err(io)?;
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).map_err(io)?;
        let (rows, tail) = read_rows::<T>(&bytes, path)?;
        let note = match tail {
            Tail::Clean => None,
            Tail::MissingNewline => {
                file.write_all(b"\n").map_err(io)?;
                None
            }
            Tail::Torn { keep_bytes } => {
                file.set_len(keep_bytes as u64).map_err(io)?;
                Some(format!(
                    "{}: removed a torn last line ({} bytes, an episode cut off while it was written); it runs again",
                    path.display(),
                    bytes.len() - keep_bytes
                ))
            }
        };
        Ok((
            ResultsLog {
                path: path.to_path_buf(),
                file: Mutex::new(file),
            },
            rows,
            note,
        ))
    }

    /// Append one row: its JSON and the newline in one `write_all`.
    pub fn append<T: Serialize>(&self, row: &T) -> Result<(), ResultsLogError> {
        let mut line = serde_json::to_vec(row)?;
        line.push(b'\n');
        let mut f = self.file.lock().unwrap_or_else(|e| e.into_inner());
        f.write_all(&line).map_err(|source| ResultsLogError::Io {
            path: self.path.clone(),
            source,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct R {
        a: u32,
    }

    fn read(bytes: &[u8]) -> Result<(Vec<R>, Tail), ResultsLogError> {
        read_rows(bytes, Path::new("results.jsonl"))
    }

    #[test]
    fn when_the_last_line_is_torn_expect_the_rows_before_it_and_a_cut() {
        let (rows, tail) = read(b"{\"a\":1}\n{\"a\":2}\n{\"a\"").unwrap();
        assert_eq!(rows, [R { a: 1 }, R { a: 2 }]);
        assert_eq!(tail, Tail::Torn { keep_bytes: 16 });
        let (rows, tail) = read(b"{\"a\":1}").unwrap();
        assert_eq!((rows.len(), tail), (1, Tail::MissingNewline));
        assert_eq!(read(b"").unwrap().1, Tail::Clean);
    }

    #[test]
    fn when_a_middle_line_is_not_utf8_expect_an_error_naming_file_and_line() {
        let e = read(b"{\"a\":1}\n{\"a\":\xff}\n{\"a\":3}\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("results.jsonl:2") && e.contains("UTF-8") && e.contains("--fresh"),
            "{e}"
        );
        let e = read(b"{\"a\":1}{\"a\":2}\n").unwrap_err().to_string();
        assert!(
            e.contains("results.jsonl:1") && e.contains("not a result row"),
            "{e}"
        );
    }

    #[test]
    fn when_a_torn_log_is_reopened_expect_it_cut_and_the_next_row_on_its_own_line() {
        let d = std::env::temp_dir().join(format!("flowbot-log-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("results.jsonl");
        std::fs::write(&p, b"{\"a\":1}\n{\"a\":").unwrap();
        let (log, rows, note) = ResultsLog::open::<R>(&p).unwrap();
        assert_eq!(rows, [R { a: 1 }]);
        assert!(note.unwrap().contains("torn"));
        log.append(&R { a: 2 }).unwrap();
        drop(log);
        assert_eq!(std::fs::read(&p).unwrap(), b"{\"a\":1}\n{\"a\":2}\n");
        let e = ResultsLog::open::<R>(&d).err().unwrap().to_string();
        assert!(e.contains("not a regular file"), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }
}
