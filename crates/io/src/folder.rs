//! A run's output folder: the one place that knows its file names.

use crate::atomic::remove_partials;
use crate::error::OutputError;
use std::path::{Path, PathBuf};

/// A run's output folder and the names of everything in it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputFolder {
    root: PathBuf,
}

impl OutputFolder {
    /// The folder at `root` (created when a run starts).
    pub fn new(root: impl Into<PathBuf>) -> Self {
        Self { root: root.into() }
    }
    /// The folder itself.
    pub fn root(&self) -> &Path {
        &self.root
    }
    /// `summary.json`: counts, timings, metrics; written last, it marks a finished run.
    pub fn summary(&self) -> PathBuf {
        self.root.join("summary.json")
    }
    /// `metrics.csv`: a row per output frame.
    pub fn metrics(&self) -> PathBuf {
        self.root.join("metrics.csv")
    }
    /// `probes.csv`: a row per probe sample (`t_s`, then a column per probe).
    pub fn probes(&self) -> PathBuf {
        self.root.join("probes.csv")
    }
    /// `checkpoint.bin`: the latest checkpoint of an unfinished run.
    pub fn checkpoint(&self) -> PathBuf {
        self.root.join("checkpoint.bin")
    }
    /// `walls.vtu`: the tank's wall particles.
    pub fn walls(&self) -> PathBuf {
        self.root.join("walls.vtu")
    }
    /// `frames/`.
    pub fn frames_dir(&self) -> PathBuf {
        self.root.join("frames")
    }
    /// The fluid's frame `index`, relative to the folder (as the series lists it).
    pub fn fluid_frame(index: u64) -> PathBuf {
        PathBuf::from(format!("frames/frame_{index:05}.vtu"))
    }
    /// The body's frame `index`, relative to the folder.
    pub fn body_frame(index: u64) -> PathBuf {
        PathBuf::from(format!("frames/body_{index:05}.vtu"))
    }
    /// The fluid's surface mesh at frame `index`, relative to the folder.
    pub fn surface_frame(index: u64) -> PathBuf {
        PathBuf::from(format!("frames/surface_{index:05}.obj"))
    }
    /// `frames.pvd`: the fluid's frames as a ParaView series.
    pub fn fluid_series(&self) -> PathBuf {
        self.root.join("frames.pvd")
    }
    /// `body.pvd`: the body's frames as a ParaView series.
    pub fn body_series(&self) -> PathBuf {
        self.root.join("body.pvd")
    }
    /// The fluid's last good state after a blow-up.
    pub fn last_good_fluid(&self) -> PathBuf {
        self.frames_dir().join("last_good.vtu")
    }
    /// The body's last good state after a blow-up.
    pub fn last_good_body(&self) -> PathBuf {
        self.frames_dir().join("body_last_good.vtu")
    }
    /// `renders/`.
    pub fn renders_dir(&self) -> PathBuf {
        self.root.join("renders")
    }
    /// The picture of output frame `index`, relative to the folder.
    pub fn render(index: u64) -> PathBuf {
        PathBuf::from(format!("renders/render_{index:05}.png"))
    }
    /// `contact_sheet.png`: the run's pictures tiled.
    pub fn contact_sheet(&self) -> PathBuf {
        self.root.join("contact_sheet.png")
    }
    /// `plots/`.
    pub fn plots_dir(&self) -> PathBuf {
        self.root.join("plots")
    }
    /// True when the folder holds a finished run.
    pub fn holds_finished_run(&self) -> bool {
        self.summary().exists()
    }
    /// True when the folder holds an interrupted run.
    pub fn holds_interrupted_run(&self) -> bool {
        self.checkpoint().exists()
    }

    /// Refuses a folder holding a finished or an interrupted run unless `replace`.
    pub fn check_free(&self, replace: bool) -> Result<(), OutputError> {
        if replace {
            Ok(())
        } else if self.holds_finished_run() {
            Err(OutputError::FinishedRunExists(self.root.clone()))
        } else if self.holds_interrupted_run() {
            Err(OutputError::InterruptedRunExists(self.root.clone()))
        } else {
            Ok(())
        }
    }

    /// Makes the folder ready for a run: refuses a finished or an interrupted run unless
    /// `replace`, in which case their frames, pictures, plots and checkpoint go; a resumed
    /// run keeps everything but temporary files.
    pub fn prepare(&self, replace: bool, resuming: bool) -> Result<(), OutputError> {
        if !resuming {
            self.check_free(replace)?;
            if self.holds_finished_run() || self.holds_interrupted_run() {
                // Frames and pictures of the old run would otherwise mix with the new ones.
                for old in [self.frames_dir(), self.renders_dir(), self.plots_dir()] {
                    if old.exists() {
                        std::fs::remove_dir_all(&old).map_err(|e| OutputError::io(&old, e))?;
                    }
                }
                for old in [self.checkpoint(), self.summary(), self.probes()] {
                    if old.exists() {
                        std::fs::remove_file(&old).map_err(|e| OutputError::io(&old, e))?;
                    }
                }
            }
        }
        std::fs::create_dir_all(&self.root).map_err(|e| OutputError::io(&self.root, e))?;
        remove_partials(&self.root)
    }
}
