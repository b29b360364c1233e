//! The run sink that writes a run's files: frames, the metrics table, the series, the
//! checkpoints, the summary.

use crate::atomic::{remove_partials, write_bytes};
use crate::checkpoint::write_checkpoint;
use crate::csv::to_csv;
use crate::error::OutputError;
use crate::folder::OutputFolder;
use crate::frames::{write_ply, write_pvd, write_vtu, FrameData, ParticleKind};
use crate::surface::{fluid_surface, write_obj};
use springsph_scenes::{Frame, RunSink, RunState, RunView, Simulation, SinkError, Summary};
use std::path::{Path, PathBuf};

/// Writes a run into an [`OutputFolder`]: `walls.vtu` and a fluid (and body) frame per output
/// frame when `output.frames` is on (binary PLY beside them with `output.ply`), checkpoints,
/// the last good state after a blow-up, and at the end `metrics.csv`, `probes.csv` (with
/// probes), `frames.pvd`, `body.pvd` and `summary.json`.
#[derive(Debug)]
pub struct FolderSink {
    folder: OutputFolder,
    replace: bool,
}

impl FolderSink {
    /// A sink writing into `folder`; `replace` lets it replace a finished or interrupted run.
    pub fn new(folder: OutputFolder, replace: bool) -> Self {
        Self { folder, replace }
    }
    /// The folder.
    pub fn folder(&self) -> &OutputFolder {
        &self.folder
    }

    fn write_series(&self, run: &RunView<'_>) -> Result<(), OutputError> {
        let times = run.record.metrics.column("time_s").unwrap_or_default();
        let fluid: Vec<(f64, PathBuf)> = (0u64..)
            .zip(&times)
            .map(|(k, t)| (*t, OutputFolder::fluid_frame(k)))
            .collect();
        write_pvd(&self.folder.fluid_series(), &fluid)?;
        if !run.sim.bodies().is_empty() && !times.is_empty() {
            let body: Vec<(f64, PathBuf)> = (0u64..)
                .zip(&times)
                .map(|(k, t)| (*t, OutputFolder::body_frame(k)))
                .collect();
            write_pvd(&self.folder.body_series(), &body)?;
        }
        Ok(())
    }
}

/// Writes the fluid's particles as `.vtu` (and `.ply` with `ply`); `fields` adds density and
/// pressure (left out for a state whose last step failed).
pub fn write_fluid_frame(
    sim: &Simulation,
    path: &Path,
    ply: bool,
    fields: bool,
) -> Result<(), OutputError> {
    let s = sim.fluid().state();
    let data = FrameData {
        positions: s.positions(),
        velocities: Some(s.velocities()),
        densities: Some(s.densities()).filter(|_| fields),
        pressures: Some(s.pressures()).filter(|_| fields),
        ids: Some(s.ids()),
        kind: ParticleKind::Fluid,
        extras: &[],
    };
    write_vtu(path, &data)?;
    if ply {
        write_ply(&path.with_extension("ply"), &data)?;
    }
    Ok(())
}

/// Writes every body's particles, body after body, with `body` (the body's index in the
/// scene), `length_ratio_density` and `stretch`; `fields` adds the fluid's density and pressure
/// at them. Nothing without bodies.
pub fn write_body_frame(
    sim: &Simulation,
    path: &Path,
    ply: bool,
    fields: bool,
) -> Result<(), OutputError> {
    let bodies = sim.bodies();
    if bodies.is_empty() {
        return Ok(());
    }
    let (mut positions, mut velocities, mut ids, mut body_index) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (k, body) in bodies.iter().enumerate() {
        let st = body.state();
        positions.extend_from_slice(st.positions());
        velocities.extend_from_slice(st.velocities());
        ids.extend_from_slice(st.ids());
        body_index.extend(std::iter::repeat_n(k as f32, st.len()));
    }
    let n = positions.len();
    let stretch = sim.body_stretch();
    let fluid = sim.fluid();
    let data = FrameData {
        positions: &positions,
        velocities: Some(&velocities),
        // Empty before the first step.
        densities: Some(fluid.partner_densities()).filter(|d| fields && d.len() == n),
        pressures: Some(fluid.partner_pressures()).filter(|p| fields && p.len() == n),
        ids: Some(&ids),
        kind: ParticleKind::Body,
        extras: &[
            ("body", &body_index),
            (
                "length_ratio_density",
                sim.coupled().length_ratio_densities(),
            ),
            ("stretch", &stretch),
        ],
    };
    write_vtu(path, &data)?;
    if ply {
        write_ply(&path.with_extension("ply"), &data)?;
    }
    Ok(())
}

impl RunSink for FolderSink {
    fn start(&mut self, run: &RunView<'_>) -> Result<(), SinkError> {
        self.folder.prepare(self.replace, run.resumed)?;
        if run.scene.output.frames {
            let frames = self.folder.frames_dir();
            std::fs::create_dir_all(&frames).map_err(|e| OutputError::io(&frames, e))?;
            remove_partials(&frames)?;
            let b = run.sim.fluid().boundary();
            write_vtu(
                &self.folder.walls(),
                &FrameData {
                    positions: b.positions(),
                    velocities: None,
                    densities: None,
                    pressures: None,
                    ids: None,
                    kind: ParticleKind::Wall,
                    extras: &[],
                },
            )?;
        }
        log::info!("output in {}", self.folder.root().display());
        Ok(())
    }

    fn frame(&mut self, run: &RunView<'_>, frame: &Frame) -> Result<(), SinkError> {
        if !run.scene.output.frames {
            return Ok(());
        }
        let ply = run.scene.output.ply;
        let name = OutputFolder::fluid_frame(frame.index);
        write_fluid_frame(run.sim, &self.folder.root().join(&name), ply, true)?;
        log::debug!("t = {:.4} s: wrote {}", frame.time, name.display());
        if !run.sim.bodies().is_empty() {
            let name = OutputFolder::body_frame(frame.index);
            write_body_frame(run.sim, &self.folder.root().join(name), ply, true)?;
        }
        if run.scene.output.surface {
            let setup = run.sim.setup();
            let positions = run.sim.fluid().state().positions();
            if let Some(mesh) = fluid_surface(positions, setup.fluid_spacing, setup.rest_density)? {
                let name = OutputFolder::surface_frame(frame.index);
                write_obj(&self.folder.root().join(name), &mesh)?;
            }
        }
        Ok(())
    }

    fn checkpoint(&mut self, state: &RunState) -> Result<(), SinkError> {
        let path = self.folder.checkpoint();
        write_checkpoint(&path, state)?;
        log::debug!("wrote {}", path.display());
        Ok(())
    }

    fn save_last_good(
        &mut self,
        run: &RunView<'_>,
        state: &RunState,
    ) -> Result<Option<String>, SinkError> {
        let frames = self.folder.frames_dir();
        std::fs::create_dir_all(&frames).map_err(|e| OutputError::io(&frames, e))?;
        let ply = run.scene.output.ply;
        let frame = self.folder.last_good_fluid();
        write_fluid_frame(run.sim, &frame, ply, false)?;
        write_body_frame(run.sim, &self.folder.last_good_body(), ply, false)?;
        write_bytes(
            &self.folder.metrics(),
            to_csv(&run.record.metrics).as_bytes(),
        )?;
        let checkpoint = self.folder.checkpoint();
        write_checkpoint(&checkpoint, state)?;
        Ok(Some(format!(
            "{} and {}",
            frame.display(),
            checkpoint.display()
        )))
    }

    fn finish(&mut self, run: &RunView<'_>, summary: &Summary) -> Result<(), SinkError> {
        write_bytes(
            &self.folder.metrics(),
            to_csv(&run.record.metrics).as_bytes(),
        )?;
        if let Some(probes) = run.record.scene_metrics.probes() {
            write_bytes(&self.folder.probes(), to_csv(&probes.table()).as_bytes())?;
        }
        if run.scene.output.frames {
            self.write_series(run)?;
        }
        let path = self.folder.summary();
        let text = serde_json::to_string_pretty(summary).map_err(|e| OutputError::io(&path, e))?;
        write_bytes(&path, (text + "\n").as_bytes())?;
        // A finished run needs no checkpoint; a resume refuses a finished run anyway.
        let stale = self.folder.checkpoint();
        if stale.exists() {
            std::fs::remove_file(&stale).map_err(|e| OutputError::io(&stale, e))?;
        }
        Ok(())
    }
}
