//! Atomic file writes: write to a temporary file beside the target, then rename, so a
//! failed or interrupted write never leaves a half-written output behind.
//!
//! Folders (projects, mask exports) are built the same way: completely, as a hidden
//! sibling, then swapped in. POSIX `rename(2)` cannot replace a non-empty folder, so an
//! existing target is first renamed aside, the new folder renamed into place, and the old
//! one deleted last; if the second rename fails the old folder is renamed back. A crash
//! between the two renames leaves the complete old folder under its aside name
//! (`.NAME.old-<pid>`), never a half-written one.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use super::FormatError;

/// Writes `path` through `write`, replacing it only once everything was written and synced.
pub fn write_atomically<F>(path: &Path, write: F) -> Result<(), FormatError>
where
    F: FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
{
    let temp = temp_path(path);
    let result = (|| {
        let mut out = BufWriter::with_capacity(1 << 20, File::create(&temp)?);
        write(&mut out)?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&temp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&temp);
        FormatError::io(path, &e)
    })
}

/// Builds the folder `target` through `build` (which fills the empty folder it is given)
/// and swaps it into place only once `build` succeeded and everything is synced. On
/// failure the temporary folder is removed and `target` is left as it was.
pub fn write_dir_atomically<F>(target: &Path, build: F) -> Result<(), FormatError>
where
    F: FnOnce(&Path) -> Result<(), FormatError>,
{
    let temp = sibling(target, "tmp");
    if temp.exists() {
        std::fs::remove_dir_all(&temp).map_err(io_error(&temp))?;
    }
    std::fs::create_dir_all(&temp).map_err(io_error(&temp))?;
    let built = build(&temp).and_then(|()| sync_tree(&temp));
    if let Err(error) = built {
        let _ = std::fs::remove_dir_all(&temp);
        return Err(error);
    }
    let swapped = if target.exists() {
        let old = sibling(target, "old");
        let _ = std::fs::remove_dir_all(&old);
        std::fs::rename(target, &old).map_err(io_error(target))?;
        match std::fs::rename(&temp, target) {
            Ok(()) => std::fs::remove_dir_all(&old).map_err(io_error(&old)),
            Err(e) => {
                let _ = std::fs::rename(&old, target);
                Err(FormatError::io(target, &e))
            }
        }
    } else {
        std::fs::rename(&temp, target).map_err(io_error(target))
    };
    if swapped.is_err() {
        let _ = std::fs::remove_dir_all(&temp);
    }
    swapped?;
    if let Some(parent) = target.parent().filter(|p| !p.as_os_str().is_empty()) {
        sync_dir(parent);
    }
    Ok(())
}

/// Maps an OS error on `path` to a [`FormatError`].
fn io_error(path: &Path) -> impl Fn(std::io::Error) -> FormatError + '_ {
    move |e| FormatError::io(path, &e)
}

/// Flushes every file and folder under `dir` to disk (files written through
/// [`write_atomically`] are already synced; this also covers the folder entries).
fn sync_tree(dir: &Path) -> Result<(), FormatError> {
    let entries = std::fs::read_dir(dir).map_err(|e| FormatError::io(dir, &e))?;
    for entry in entries {
        let path = entry.map_err(|e| FormatError::io(dir, &e))?.path();
        if path.is_dir() {
            sync_tree(&path)?;
        } else {
            File::open(&path)
                .and_then(|f| f.sync_all())
                .map_err(|e| FormatError::io(&path, &e))?;
        }
    }
    sync_dir(dir);
    Ok(())
}

/// Syncs a folder's entries where the platform allows opening folders (Unix); elsewhere
/// a no-op.
fn sync_dir(dir: &Path) {
    if let Ok(handle) = File::open(dir) {
        let _ = handle.sync_all();
    }
}

/// A hidden sibling of `path` that is unique to this process.
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// The hidden sibling folder `.NAME.KIND-<pid>` of `path`.
fn sibling(path: &Path, kind: &str) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{kind}-{}", std::process::id()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn failed_write_leaves_previous_file_and_no_temp() {
        let dir = std::env::temp_dir().join(format!("ashlar-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("out.txt");
        std::fs::write(&target, "old").unwrap();
        let err = write_atomically(&target, |w| {
            w.write_all(b"partial")?;
            Err(std::io::Error::other("disk on fire"))
        });
        assert!(err.is_err());
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "temp file left behind"
        );
        write_atomically(&target, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn failed_folder_build_keeps_the_old_folder_and_success_replaces_it() {
        let dir = std::env::temp_dir().join(format!("ashlar-atomic-dir-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("out.d");
        write_dir_atomically(&target, |d| {
            std::fs::write(d.join("a.txt"), "old").map_err(|e| FormatError::io(d, &e))
        })
        .unwrap();
        let err = write_dir_atomically(&target, |d| {
            std::fs::write(d.join("a.txt"), "half").map_err(|e| FormatError::io(d, &e))?;
            Err(FormatError::file(d, "disk on fire"))
        });
        assert!(err.unwrap_err().to_string().contains("disk on fire"));
        assert_eq!(
            std::fs::read_to_string(target.join("a.txt")).unwrap(),
            "old"
        );
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(
            names,
            vec![std::ffi::OsString::from("out.d")],
            "temp folder left behind"
        );
        write_dir_atomically(&target, |d| {
            std::fs::write(d.join("b.txt"), "new").map_err(|e| FormatError::io(d, &e))
        })
        .unwrap();
        assert!(!target.join("a.txt").exists());
        assert_eq!(
            std::fs::read_to_string(target.join("b.txt")).unwrap(),
            "new"
        );
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            1,
            "old folder left behind"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
