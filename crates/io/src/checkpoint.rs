//! Checkpoints: the whole state of a run ([`RunState`]: the scene, the simulation and the
//! runner's record), written atomically so that a killed process leaves either the previous
//! checkpoint or the new one, never a torn file.
//!
//! The file is a 16-byte magic with the format version, then the [`RunState`] in postcard
//! (serde, compact binary: every `f32` and `f64` bit for bit).

use crate::atomic::atomically;
use crate::error::OutputError;
use springsph_scenes::RunState;
use std::io::Write as _;
use std::path::Path;

/// File magic: name and format version (the last byte).
const MAGIC: &[u8; 16] = b"springsph-ckpt\x00\x02";

/// Writes `state` to `path`: into a temporary file, flushed to disk, then renamed over the
/// old one.
pub fn write_checkpoint(path: &Path, state: &RunState) -> Result<(), OutputError> {
    let mut bytes = MAGIC.to_vec();
    bytes.extend(postcard::to_stdvec(state).map_err(|e| OutputError::io(path, e))?);
    atomically(path, |tmp| {
        let mut file = std::fs::File::create(tmp).map_err(|e| OutputError::io(path, e))?;
        file.write_all(&bytes)
            .and_then(|()| file.sync_all())
            .map_err(|e| OutputError::io(path, e))
    })
}

/// Reads a checkpoint written by [`write_checkpoint`].
pub fn read_checkpoint(path: &Path) -> Result<RunState, OutputError> {
    let bytes = std::fs::read(path).map_err(|e| OutputError::io(path, e))?;
    let body = bytes
        .strip_prefix(MAGIC.as_slice())
        .ok_or_else(|| OutputError::io(path, "not a springsph checkpoint of this version"))?;
    postcard::from_bytes(body)
        .map_err(|e| OutputError::io(path, format!("corrupt checkpoint: {e}")))
}
