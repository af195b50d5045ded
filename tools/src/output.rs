//! Output files and standard output.
//!
//! Every output file is written under a temporary name in its own folder and renamed over the
//! final name once complete, so a kill mid-write leaves either the previous file or the new
//! one, never a mix of two runs. Standard output is written with errors returned, not panics:
//! a closed pipe (`flowbot objects list --ids | head -1`) ends the command quietly and a full
//! disk (`> /dev/full`) is an error naming standard output.

use std::fmt;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// An output file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Creating, writing or renaming the file failed.
    #[error("writing {}: {source}", path.display())]
    Write {
        /// The file (its final name).
        path: PathBuf,
        /// What the system said.
        source: io::Error,
    },
    /// The output folder cannot be used.
    #[error("output folder {}: {reason}", path.display())]
    Folder {
        /// The folder.
        path: PathBuf,
        /// Why it cannot be used.
        reason: String,
    },
}

/// Standard output could not be written (a closed pipe, a full disk).
#[derive(Debug, thiserror::Error)]
#[error("writing to standard output: {0}")]
pub struct StdoutError(pub io::Error);

impl StdoutError {
    /// The reader closed the pipe: the command ends quietly.
    pub fn is_broken_pipe(&self) -> bool {
        self.0.kind() == io::ErrorKind::BrokenPipe
    }
}

/// Print to standard output (and a newline when `newline`), returning the error instead of
/// panicking.
pub fn print(args: fmt::Arguments<'_>, newline: bool) -> Result<(), StdoutError> {
    let mut out = io::stdout().lock();
    out.write_fmt(args)
        .and_then(|()| {
            if newline {
                out.write_all(b"\n")
            } else {
                Ok(())
            }
        })
        .and_then(|()| out.flush())
        .map_err(StdoutError)
}

/// `println!` that returns a [`StdoutError`] instead of panicking on a closed or full stdout.
#[macro_export]
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::output::print(format_args!($($arg)*), true)
    };
}

/// `print!` that returns a [`StdoutError`] instead of panicking on a closed or full stdout.
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::output::print(format_args!($($arg)*), false)
    };
}

/// The temporary name beside `path` that [`AtomicFile`] writes before the rename.
fn temporary_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// A file written under a temporary name and renamed over its final name by [`commit`]
/// (dropped without a commit, the temporary file is removed and the final name untouched).
///
/// [`commit`]: AtomicFile::commit
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Start writing `path`.
    pub fn create(path: &Path) -> Result<Self, OutputError> {
        let tmp = temporary_name(path);
        let file = File::create(&tmp).map_err(|source| OutputError::Write {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(AtomicFile {
            path: path.to_path_buf(),
            tmp,
            writer: Some(BufWriter::new(file)),
        })
    }

    /// Flush, then rename over the final name.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let path = self.path.clone();
        let err = |source| OutputError::Write {
            path: path.clone(),
            source,
        };
        let writer = self.writer.take().expect("writer present until commit");
        let file = writer.into_inner().map_err(|e| err(e.into_error()))?;
        drop(file);
        std::fs::rename(&self.tmp, &self.path).map_err(err)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.writer
            .as_mut()
            .expect("writer present until commit")
            .write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.writer
            .as_mut()
            .expect("writer present until commit")
            .flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Write `bytes` to `path` whole or not at all (a temporary file, then a rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let mut f = AtomicFile::create(path)?;
    f.write_all(bytes).map_err(|source| OutputError::Write {
        path: path.to_path_buf(),
        source,
    })?;
    f.commit()
}

/// Remove `path` if it is there (a file an earlier run left that this run does not write).
pub fn remove_stale(path: &Path) -> Result<(), OutputError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => Err(OutputError::Write {
            path: path.to_path_buf(),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// Check, without creating anything, that `dir` can take output files: it is a writable
/// folder, or does not exist yet and its nearest existing ancestor is a writable folder. Run
/// before any work starts, so that nothing computed is lost to an unusable output folder.
pub fn check_folder(dir: &Path) -> Result<(), OutputError> {
    let folder = |reason: String| OutputError::Folder {
        path: dir.to_path_buf(),
        reason,
    };
    let mut existing = dir;
    while !existing.as_os_str().is_empty() && !existing.exists() {
        existing = existing.parent().unwrap_or(Path::new(""));
    }
    if existing.as_os_str().is_empty() {
        existing = Path::new(".");
    }
    if !existing.is_dir() {
        return Err(folder(if existing == dir {
            "exists and is not a folder".into()
        } else {
            format!("{} is not a folder", existing.display())
        }));
    }
    let probe = existing.join(format!(".flowbot-write-test-{}", std::process::id()));
    File::create(&probe)
        .map_err(|e| folder(format!("{} is not writable ({e})", existing.display())))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// [`check_folder`], then create `dir` (and its parents).
pub fn prepare_folder(dir: &Path) -> Result<(), OutputError> {
    check_folder(dir)?;
    std::fs::create_dir_all(dir).map_err(|e| OutputError::Folder {
        path: dir.to_path_buf(),
        reason: format!("cannot be created ({e})"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("flowbot-output-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn when_an_atomic_file_is_dropped_before_commit_expect_the_old_file_unchanged() {
        let d = tmp("drop");
        let p = d.join("summary.json");
        std::fs::write(&p, b"old").unwrap();
        {
            let mut f = AtomicFile::create(&p).unwrap();
            f.write_all(b"half of a new").unwrap();
        }
        assert_eq!(std::fs::read(&p).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1, "temporary left");
        write_atomic(&p, b"new").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn when_the_output_folder_is_a_file_expect_an_error_naming_it() {
        let d = tmp("folder");
        let f = d.join("not-a-dir");
        std::fs::write(&f, b"x").unwrap();
        let e = prepare_folder(&f).unwrap_err().to_string();
        assert!(e.contains("not-a-dir") && e.contains("not a folder"), "{e}");
        let e = check_folder(&f.join("below")).unwrap_err().to_string();
        assert!(e.contains("not-a-dir is not a folder"), "{e}");
        check_folder(&d.join("x/y")).unwrap();
        assert!(!d.join("x").exists(), "a check creates nothing");
        prepare_folder(&d.join("a/b")).unwrap();
        assert!(d.join("a/b").is_dir());
        let _ = std::fs::remove_dir_all(&d);
    }
}
