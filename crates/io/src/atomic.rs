//! Atomic writes: a file is written under a temporary name and renamed, so that a killed run
//! leaves no torn file.

use crate::error::OutputError;
use std::path::Path;

/// Writes a file so that it is never seen half-written: `write` fills a hidden temporary
/// `.NAME.partial.EXT` beside `path` (same extension, since some writers pick the format by
/// it), which is then renamed over `path` in one step. A process killed mid-write leaves at
/// most the temporary file, which the next run into the folder removes.
pub fn atomically(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), OutputError>,
) -> Result<(), OutputError> {
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .ok_or_else(|| OutputError::io(path, "not a file name"))?;
    let temporary = path.with_file_name(partial_name(name));
    write(&temporary)?;
    std::fs::rename(&temporary, path).map_err(|e| OutputError::io(path, e))
}

/// The temporary name [`atomically`] writes `name` under.
fn partial_name(name: &str) -> String {
    match name.rsplit_once('.') {
        Some((stem, ext)) => format!(".{stem}.partial.{ext}"),
        None => format!(".{name}.partial"),
    }
}

/// True for a temporary file [`atomically`] left behind.
pub fn is_partial(name: &str) -> bool {
    name.starts_with('.') && name.contains(".partial")
}

/// Removes temporary files a killed run left in `dir` (not recursive).
pub fn remove_partials(dir: &Path) -> Result<(), OutputError> {
    if !dir.exists() {
        return Ok(());
    }
    for entry in std::fs::read_dir(dir).map_err(|e| OutputError::io(dir, e))? {
        let path = entry.map_err(|e| OutputError::io(dir, e))?.path();
        if path
            .file_name()
            .and_then(|n| n.to_str())
            .is_some_and(is_partial)
        {
            std::fs::remove_file(&path).map_err(|e| OutputError::io(&path, e))?;
        }
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    atomically(path, |tmp| {
        std::fs::write(tmp, bytes).map_err(|e| OutputError::io(path, e))
    })
}
