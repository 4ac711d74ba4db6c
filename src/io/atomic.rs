//! Atomic file writes: the bytes go to a temporary name in the target's folder, are flushed
//! to disk, and the file is renamed over the target (a rename within one file system is
//! atomic), so a reader or an interrupted run never finds a half-written file under the
//! target's name. A temporary left by a crash is named `.<name>.tmp<pid>` and a later run of
//! the same process id overwrites it.

use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The temporary name `write` uses for `path`.
pub fn temp_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp{}", std::process::id()))
}

/// Writes `bytes` to `path` atomically (temporary file, flush, rename).
pub fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_name(path);
    let r = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_data()?;
        drop(f);
        std::fs::rename(&tmp, path)
    })();
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    r.with_context(|| format!("{}: cannot write", path.display()))
}

/// Writes what `fill` produces at a temporary path to `path` atomically: for writers that
/// want a path of their own (vtkio's export); the temporary keeps `path`'s extension, which
/// such writers may read.
pub fn write_with(path: &Path, fill: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".tmp{}.{name}", std::process::id()));
    let r = fill(&tmp).and_then(|()| {
        std::fs::File::open(&tmp)
            .and_then(|f| f.sync_data())
            .and_then(|()| std::fs::rename(&tmp, path))
            .with_context(|| format!("{}: cannot write", path.display()))
    });
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    r
}

/// A text file written a line at a time (CSV logs): each line goes to the file in one
/// unbuffered write, so a run stopped at any moment leaves only whole lines.
pub struct LineLog {
    file: std::fs::File,
    path: PathBuf,
}

impl LineLog {
    /// Creates (or replaces) `path` holding `header`, written atomically; its folder is
    /// created if needed.
    pub fn create(path: &Path, header: &str) -> Result<LineLog> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("{}: cannot create", dir.display()))?;
        }
        write(path, header.as_bytes())?;
        Self::append(path)
    }

    /// Continues `path` for a resumed run: keeps its lines that `keep` accepts (after the
    /// header, which must be `header`, else the file starts again from `header`), rewritten
    /// atomically, and appends from there. Returns the log and the lines dropped.
    pub fn resume(
        path: &Path,
        header: &str,
        keep: impl Fn(&str) -> bool,
    ) -> Result<(LineLog, usize)> {
        let old = std::fs::read_to_string(path).unwrap_or_default();
        let mut text = String::from(header);
        let mut dropped = 0;
        if let Some(rest) = old.strip_prefix(header) {
            for line in rest.split_inclusive('\n') {
                if line.ends_with('\n') && keep(line) {
                    text += line;
                } else {
                    dropped += 1;
                }
            }
        }
        Ok((Self::create(path, &text)?, dropped))
    }

    /// Opens `path` to append lines to it.
    pub fn append(path: &Path) -> Result<LineLog> {
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .with_context(|| format!("{}: cannot open to append", path.display()))?;
        Ok(LineLog {
            file,
            path: path.to_path_buf(),
        })
    }

    /// Appends one line (`line` ends with a line break).
    pub fn line(&mut self, line: &str) -> Result<()> {
        self.file
            .write_all(line.as_bytes())
            .with_context(|| format!("{}: cannot write", self.path.display()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_replace_the_target_and_leave_no_temporary() {
        let dir = std::env::temp_dir().join(format!("foamdem-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("a.txt");
        write(&f, b"one").unwrap();
        write(&f, b"two").unwrap();
        write_with(&dir.join("b.vtu"), |p| {
            assert!(p.to_string_lossy().ends_with(".vtu"));
            Ok(std::fs::write(p, b"three")?)
        })
        .unwrap();
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        let a = std::fs::read(&f).unwrap();
        std::fs::remove_dir_all(&dir).ok();
        assert_eq!(a, b"two");
        assert_eq!(names, ["a.txt", "b.vtu"]);
    }
}
