//! Atomic writes. Every file armo writes is filled in a hidden temporary sibling
//! (`.armo-<pid>-XXXXXX.tmp`), flushed and fsynced, then renamed over its target, so readers
//! never see a half-written file and a failed export leaves what was there before. A format of
//! several files ([`write_atomic_all`]) commits all or none of them.
//!
//! A process killed mid-write cannot remove its temporary file; the next write into the same
//! folder removes temporary files whose process is gone (on Linux, where that can be told), and
//! nothing armo reads looks at hidden `.tmp` files.

use std::collections::HashSet;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, SystemTime};

use tempfile::{NamedTempFile, TempPath};

use crate::IoError;

/// What fills one file: called with a buffered writer onto the temporary file.
pub type Fill<'a> = Box<dyn FnOnce(&mut (dyn Write + Send)) -> std::io::Result<()> + 'a>;

/// Writes `path` atomically with what `fill` writes.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut (dyn Write + Send)) -> std::io::Result<()>,
) -> Result<(), IoError> {
    write_atomic_all(vec![(path.to_owned(), Box::new(fill))])
}

/// Writes several files as one: each is filled and synced in a temporary sibling first; only
/// when all are ready are they renamed into place, and if a rename fails, the files already
/// renamed are put back as they were (the old file restored, or the new one removed).
pub fn write_atomic_all(files: Vec<(PathBuf, Fill<'_>)>) -> Result<(), IoError> {
    let mut ready = Vec::with_capacity(files.len());
    for (path, fill) in files {
        let tmp = fill_temporary(&path, fill)?;
        ready.push((path, tmp));
    }
    if ready.len() == 1 {
        let (path, tmp) = ready.pop().expect("one file");
        tmp.persist(&path).map_err(|e| IoError::io(&path, e.error))?;
        // Best effort: not every platform can open a folder.
        let _ = sync_folder(&path);
        return Ok(());
    }
    // Move each existing target aside first, so a failure part-way can restore it.
    let targets: Vec<PathBuf> = ready.iter().map(|(p, _)| p.clone()).collect();
    let mut backups: Vec<Option<TempPath>> = Vec::with_capacity(ready.len());
    for path in &targets {
        if !path.exists() {
            backups.push(None);
            continue;
        }
        match move_aside(path) {
            Ok(backup) => backups.push(Some(backup)),
            Err(e) => {
                undo(&targets, &mut backups, 0);
                return Err(e);
            }
        }
    }
    for (done, (path, tmp)) in ready.into_iter().enumerate() {
        if let Err(e) = tmp.persist(&path) {
            undo(&targets, &mut backups, done);
            return Err(IoError::io(&path, e.error));
        }
    }
    for path in &targets {
        let _ = sync_folder(path);
    }
    // Dropping the backups deletes the replaced files.
    Ok(())
}

/// Fills a fresh temporary sibling of `path`, gives it the permissions of the file it will
/// replace (or rw-r--r--), and syncs it.
fn fill_temporary(path: &Path, fill: Fill<'_>) -> Result<NamedTempFile, IoError> {
    let dir = folder_of(path);
    clean_stale_temporaries(dir);
    let err = |e| IoError::io(path, e);
    let tmp = temporary_in(dir).map_err(err)?;
    {
        let mut writer = BufWriter::new(tmp.as_file());
        fill(&mut writer).map_err(err)?;
        writer.flush().map_err(err)?;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let permissions = std::fs::metadata(path)
            .map(|m| m.permissions())
            .unwrap_or_else(|_| std::fs::Permissions::from_mode(0o644));
        tmp.as_file().set_permissions(permissions).map_err(err)?;
    }
    tmp.as_file().sync_all().map_err(err)?;
    Ok(tmp)
}

fn temporary_in(dir: &Path) -> std::io::Result<NamedTempFile> {
    tempfile::Builder::new().prefix(&format!(".armo-{}-", std::process::id())).suffix(".tmp").tempfile_in(dir)
}

/// Renames `path` to a reserved name beside it (`.armo-backup-<pid>-XXXXXX.tmp`, which the
/// stale-file cleaner never removes: after a kill mid-commit it may be the only copy); dropping
/// the result deletes it.
fn move_aside(path: &Path) -> Result<TempPath, IoError> {
    let reserved = tempfile::Builder::new()
        .prefix(&format!(".armo-backup-{}-", std::process::id()))
        .suffix(".tmp")
        .tempfile_in(folder_of(path))
        .map_err(|e| IoError::io(path, e))?
        .into_temp_path();
    std::fs::rename(path, &reserved).map_err(|e| IoError::io(path, e))?;
    Ok(reserved)
}

/// Rolls back a commit in which the first `renamed` targets already hold their new files.
fn undo(targets: &[PathBuf], backups: &mut [Option<TempPath>], renamed: usize) {
    for (k, path) in targets.iter().enumerate() {
        match backups.get_mut(k).and_then(Option::take) {
            // Renamed back, or (if that fails) left where it is: never deleted.
            Some(backup) => {
                let _ = std::fs::rename(&backup, path);
                let _ = backup.keep();
            }
            None if k < renamed => {
                let _ = std::fs::remove_file(path);
            }
            None => {}
        }
    }
}

/// The folder `path` lies in (`.` for a bare file name): where its siblings and the files it
/// names relatively are.
pub fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Makes renames in `path`'s folder durable.
pub fn sync_folder(path: &Path) -> std::io::Result<()> {
    std::fs::File::open(folder_of(path))?.sync_all()
}

/// Removes `.armo-<pid>-*.tmp` files in `dir` left by processes that no longer run, once per
/// folder and process. Files touched in the last minute are left alone: a process in another
/// PID namespace (a container sharing the folder) may still be writing them.
fn clean_stale_temporaries(dir: &Path) {
    static CLEANED: Mutex<Option<HashSet<PathBuf>>> = Mutex::new(None);
    {
        let mut cleaned = CLEANED.lock().unwrap_or_else(|e| e.into_inner());
        if !cleaned.get_or_insert_with(HashSet::new).insert(dir.to_owned()) {
            return;
        }
    }
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    let recent = SystemTime::now() - Duration::from_secs(60);
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(temporary_owner) else { continue };
        let old = entry.metadata().and_then(|m| m.modified()).is_ok_and(|t| t < recent);
        if old && !process_runs(pid) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// The process id in a temporary file name `.armo-<pid>-XXXXXX.tmp`.
fn temporary_owner(name: &str) -> Option<u32> {
    let rest = name.strip_prefix(".armo-")?.strip_suffix(".tmp")?;
    rest.split_once('-')?.0.parse().ok()
}

#[cfg(target_os = "linux")]
fn process_runs(pid: u32) -> bool {
    pid == std::process::id() || Path::new("/proc").join(pid.to_string()).exists()
}

/// Elsewhere there is no cheap, dependable test: keep every file (they are hidden and ignored).
#[cfg(not(target_os = "linux"))]
fn process_runs(_pid: u32) -> bool {
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporary_names_carry_the_process_id() {
        assert_eq!(temporary_owner(".armo-1234-AbC123.tmp"), Some(1234));
        assert_eq!(temporary_owner(".armo-AbC123.tmp"), None, "older names hold no pid");
        assert_eq!(temporary_owner("armo-1-x.tmp"), None);
    }
}
