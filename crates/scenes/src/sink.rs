//! Output sinks: what the run loop calls at its stages (start, each output frame, each
//! checkpoint, a blow-up, the end). Files, pictures and progress bars are sinks; the scene
//! library itself writes nothing.

use crate::model::Scene;
use crate::simulation::Simulation;
use crate::state::{RunRecord, RunState};
use crate::summary::{Progress, Summary};

/// The error a sink reports; the run stops with [`crate::SceneError::Sink`].
pub type SinkError = Box<dyn std::error::Error + Send + Sync>;

/// The run as a sink sees it at a stage.
#[derive(Debug, Clone, Copy)]
pub struct RunView<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// The simulation now.
    pub sim: &'a Simulation,
    /// What the run has accumulated.
    pub record: &'a RunRecord,
    /// True when this run continues from a checkpoint.
    pub resumed: bool,
    /// Wall-clock seconds so far, earlier legs of a resumed run included.
    pub wall_time_s: f64,
}

impl RunView<'_> {
    /// Output frames the whole run writes: one at the start and one every `1/fps`.
    pub fn total_frames(&self) -> u64 {
        (self.scene.duration * self.scene.output.fps).floor() as u64 + 1
    }

    /// How far the run is.
    pub fn progress(&self) -> Progress {
        let steps = self.sim.steps();
        Progress {
            time: self.sim.time(),
            duration: self.scene.duration,
            steps,
            wall_time_s: self.wall_time_s,
            particle_steps_per_s: self.sim.fluid().state().len() as f64 * steps as f64
                / self.wall_time_s.max(1e-9),
        }
    }
}

/// One output frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Its number, from 0.
    pub index: u64,
    /// Simulated time (s).
    pub time: f64,
    /// True for the run's last frame.
    pub last: bool,
}

/// Something the run loop feeds: every method has a default that does nothing.
pub trait RunSink: Send {
    /// Before the first step (or the first step after a resume).
    fn start(&mut self, _run: &RunView<'_>) -> Result<(), SinkError> {
        Ok(())
    }
    /// At an output frame, after the metrics' row for it is recorded.
    fn frame(&mut self, _run: &RunView<'_>, _frame: &Frame) -> Result<(), SinkError> {
        Ok(())
    }
    /// At a checkpoint: `state` continues the run bit for bit.
    fn checkpoint(&mut self, _state: &RunState) -> Result<(), SinkError> {
        Ok(())
    }
    /// After a failed step, with the last good state back in place: keep it; returns where
    /// it went, if anywhere.
    fn save_last_good(
        &mut self,
        _run: &RunView<'_>,
        _state: &RunState,
    ) -> Result<Option<String>, SinkError> {
        Ok(None)
    }
    /// At the end of the run.
    fn finish(&mut self, _run: &RunView<'_>, _summary: &Summary) -> Result<(), SinkError> {
        Ok(())
    }
}
