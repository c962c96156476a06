use std::io::{BufWriter, Write};
use std::path::Path;

use crate::IoError;

/// Writes a file through a temporary sibling that is renamed over `path` only once `fill`
/// succeeded and the data is flushed, so readers never see a half-written file and a failed
/// export leaves what was there before.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut (dyn Write + Send)) -> std::io::Result<()>,
) -> Result<(), IoError> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let err = |e| IoError::io(path, e);
    let tmp = tempfile::Builder::new().prefix(".armo-").suffix(".tmp").tempfile_in(dir).map_err(err)?;
    {
        let mut writer = BufWriter::new(tmp.as_file());
        fill(&mut writer).map_err(err)?;
        writer.flush().map_err(err)?;
    }
    // Temporary files are created private; give the result the permissions of the file it
    // replaces, or the usual rw-r--r--.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let permissions = std::fs::metadata(path)
            .map(|m| m.permissions())
            .unwrap_or_else(|_| std::fs::Permissions::from_mode(0o644));
        tmp.as_file().set_permissions(permissions).map_err(err)?;
    }
    tmp.as_file().sync_all().map_err(err)?;
    tmp.persist(path).map_err(|e| err(e.error))?;
    Ok(())
}
