//! What a run accumulates besides the simulation, and the whole state a resumed run needs
//! (what a checkpoint holds).

use crate::mesh::TriangleMesh;
use crate::metrics::{MetricsTable, SceneMetrics};
use crate::simulation::SimulationSnapshot;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Everything the runner accumulates over a run besides the simulation itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// A row per output frame so far (`metrics.csv`).
    pub metrics: MetricsTable,
    /// The metrics' own state (extremes, tracks, crossings).
    pub scene_metrics: SceneMetrics,
    /// Output frames so far.
    pub frame_index: u64,
    /// The last step's length (s).
    pub last_dt: f32,
    /// Simulated time of the next output frame (s).
    pub next_frame: f64,
    /// Simulated time of the next checkpoint (s; infinite without checkpoints).
    pub next_checkpoint: f64,
    /// Wall-clock seconds spent before this process took over (resumed runs).
    pub wall_time_s: f64,
}

impl RunRecord {
    /// The record of a run not yet started.
    pub fn new(scene_metrics: SceneMetrics, checkpoint_every: Option<f64>) -> Self {
        Self {
            metrics: MetricsTable::default(),
            scene_metrics,
            frame_index: 0,
            last_dt: 0.0,
            next_frame: 0.0,
            next_checkpoint: checkpoint_every.unwrap_or(f64::INFINITY),
            wall_time_s: 0.0,
        }
    }
}

/// The whole state of a run at an output frame: enough to continue it bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    /// The scene, as TOML (the run's own, overrides applied).
    pub scene_toml: String,
    /// The meshes the scene's obstacles name (the TOML holds only their paths).
    pub meshes: BTreeMap<String, TriangleMesh>,
    /// Worker threads of the run: a resume with the same count is bit-identical.
    pub threads: usize,
    /// Simulated seconds between checkpoints, if the run takes them.
    pub checkpoint_every: Option<f64>,
    /// The simulation's state.
    pub sim: SimulationSnapshot,
    /// The runner's record.
    pub record: RunRecord,
}
