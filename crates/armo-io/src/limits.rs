//! Caps on what one input may make armo read or build, so that a small hostile file cannot
//! exhaust memory: the bytes of each file read (the model and every resource it names) and the
//! vertices and triangles of the decoded mesh, counted over every instance of a mesh.

use std::io::Read;
use std::path::Path;
use std::sync::RwLock;

use crate::IoError;

/// Read limits; [`Limits::current`] is what [`crate::import`] uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Bytes of any one file read: the model itself and each buffer it names.
    pub max_file_bytes: u64,
    /// Vertices of the decoded mesh (all primitives and instances together).
    pub max_vertices: usize,
    /// Triangles of the decoded mesh (all primitives and instances together).
    pub max_triangles: usize,
}

impl Limits {
    /// 2 GiB per file, 10 million vertices, 20 million triangles: far above any asset a game or
    /// film artist rigs (a few hundred thousand triangles), and a decoded mesh of about 2 GB.
    pub const DEFAULT: Limits =
        Limits { max_file_bytes: 2 << 30, max_vertices: 10_000_000, max_triangles: 20_000_000 };

    /// The limits in force for this process: [`Limits::DEFAULT`] unless [`Limits::install`]
    /// changed them.
    pub fn current() -> Limits {
        *CURRENT.read().unwrap_or_else(|e| e.into_inner())
    }

    /// Makes `self` the limits of every later [`crate::import`] in this process (the CLI's
    /// `--max-vertices` and friends).
    pub fn install(self) {
        *CURRENT.write().unwrap_or_else(|e| e.into_inner()) = self;
    }

    /// An error unless a mesh of `vertices` and `triangles` fits.
    pub(crate) fn check_mesh(&self, vertices: usize, triangles: usize) -> Result<(), String> {
        if vertices > self.max_vertices {
            return Err(format!(
                "the mesh would have {vertices} vertices, more than the limit of {} (raise it with --max-vertices)",
                self.max_vertices
            ));
        }
        if triangles > self.max_triangles {
            return Err(format!(
                "the mesh would have {triangles} triangles, more than the limit of {} (raise it with --max-triangles)",
                self.max_triangles
            ));
        }
        Ok(())
    }
}

impl Default for Limits {
    fn default() -> Self {
        Self::DEFAULT
    }
}

static CURRENT: RwLock<Limits> = RwLock::new(Limits::DEFAULT);

/// Reads a regular file of at most `max_bytes`, the user's `--max-file-mb` (a device, a pipe or
/// a folder is refused, and a file that grows while it is read is cut at the limit and refused).
pub(crate) fn read_regular_file(path: &Path, max_bytes: u64) -> Result<Vec<u8>, IoError> {
    read_capped(path, max_bytes, " (raise it with --max-file-mb)")
}

/// [`read_regular_file`] with a cap of the caller's own; `hint` follows the message of a file
/// over it.
pub(crate) fn read_capped(path: &Path, max_bytes: u64, hint: &str) -> Result<Vec<u8>, IoError> {
    let refuse = |what: String| IoError::io(path, std::io::Error::other(what));
    let meta = std::fs::metadata(path).map_err(|e| IoError::io(path, e))?;
    if !meta.is_file() {
        return Err(refuse("not a regular file".into()));
    }
    if meta.len() > max_bytes {
        return Err(refuse(format!("{} bytes, more than the limit of {max_bytes}{hint}", meta.len())));
    }
    let file = std::fs::File::open(path).map_err(|e| IoError::io(path, e))?;
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    file.take(max_bytes.saturating_add(1)).read_to_end(&mut bytes).map_err(|e| IoError::io(path, e))?;
    if bytes.len() as u64 > max_bytes {
        return Err(refuse(format!("grew past the limit of {max_bytes} bytes while read")));
    }
    Ok(bytes)
}
