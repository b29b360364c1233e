//! Checkpoints: the whole state of a run (simulation and the runner's record of it, with the
//! scene it runs), written atomically so that a killed process leaves either the previous
//! checkpoint or the new one, never a torn file. `springsph resume DIR` continues from it.
//!
//! The file is `DIR/checkpoint.bin`: a 16-byte magic with the format version, then the
//! [`Checkpoint`] in postcard (serde, compact binary: every `f32` and `f64` bit for bit).

use crate::runner::RunRecord;
use crate::SceneError;
use serde::{Deserialize, Serialize};
use springsph_coupling::CoupledSnapshot;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The checkpoint's file name in a run folder.
pub const FILE: &str = "checkpoint.bin";

/// File magic: name and format version (the last byte).
const MAGIC: &[u8; 16] = b"springsph-ckpt\x00\x01";

/// Everything a resumed run needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Checkpoint {
    /// The scene, as TOML (the run's own, overrides applied).
    pub(crate) scene_toml: String,
    /// Worker threads of the run: a resume with the same count is bit-identical.
    pub(crate) threads: usize,
    /// Simulated seconds between checkpoints, if the run writes them.
    pub(crate) checkpoint_every: Option<f64>,
    /// The simulation's state.
    pub(crate) sim: CoupledSnapshot,
    /// The runner's accumulated metrics, frame lists and counters.
    pub(crate) record: RunRecord,
}

/// Writes `checkpoint` to `dir/checkpoint.bin`: into a temporary file, flushed to disk,
/// then renamed over the old one.
pub(crate) fn write(dir: &Path, checkpoint: &Checkpoint) -> Result<PathBuf, SceneError> {
    let path = dir.join(FILE);
    let mut bytes = MAGIC.to_vec();
    bytes.extend(postcard::to_stdvec(checkpoint).map_err(|e| SceneError::io(&path, e))?);
    crate::output::atomically(&path, |tmp| {
        let mut file = std::fs::File::create(tmp).map_err(|e| SceneError::io(&path, e))?;
        file.write_all(&bytes)
            .and_then(|()| file.sync_all())
            .map_err(|e| SceneError::io(&path, e))
    })?;
    Ok(path)
}

/// Reads `dir/checkpoint.bin`.
pub(crate) fn read(dir: &Path) -> Result<Checkpoint, SceneError> {
    let path = dir.join(FILE);
    let bytes = std::fs::read(&path).map_err(|e| SceneError::io(&path, e))?;
    let body = bytes
        .strip_prefix(MAGIC.as_slice())
        .ok_or_else(|| SceneError::io(&path, "not a springsph checkpoint of this version"))?;
    postcard::from_bytes(body)
        .map_err(|e| SceneError::io(&path, format!("corrupt checkpoint: {e}")))
}
