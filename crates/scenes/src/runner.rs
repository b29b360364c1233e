//! The run loop: build, then for every output frame record the metrics and feed the sinks,
//! take checkpoints, step, watch for blow-ups; at the end report.

use crate::build::build;
use crate::error::SceneError;
use crate::metrics::{MetricsTable, SceneMetrics};
use crate::model::Scene;
use crate::simulation::{Simulation, SimulationSnapshot};
use crate::sink::{Frame, RunSink, RunView};
use crate::state::{RunRecord, RunState};
use crate::summary::{phase_ms_per_step, Summary};
use glam::Vec3;
use springsph_coupling::CouplingError;
use std::time::Instant;

/// How to run a scene.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RunOptions {
    /// Worker threads (`None`: rayon's default, one per core).
    pub threads: Option<usize>,
    /// Take a checkpoint every this many simulated seconds (`None`: none); the sinks get it.
    pub checkpoint_every: Option<f64>,
}

/// A finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct Finished {
    /// Counts, timings and metrics.
    pub summary: Summary,
    /// Every output frame's metrics.
    pub metrics: MetricsTable,
}

/// Runs `scene` to its duration, feeding `sinks` in order at every stage.
pub fn run(
    scene: &Scene,
    options: &RunOptions,
    sinks: &mut [&mut dyn RunSink],
) -> Result<Finished, SceneError> {
    if let Some(every) = options.checkpoint_every {
        if !(every.is_finite() && every > 0.0) {
            return Err(SceneError::InvalidOption {
                option: "checkpoint_every",
                value: every.to_string(),
                rule: "must be finite and > 0 s",
            });
        }
    }
    in_pool(options.threads, || {
        let sim = build(scene)?;
        let record = RunRecord::new(SceneMetrics::new(scene, &sim), options.checkpoint_every);
        Runner::new(scene, sim, record, *options, false, sinks).run()
    })
}

/// Continues the run whose state a checkpoint holds, on `threads` worker threads (`None`: as
/// many as the interrupted run had, which makes the result bit-identical to an uninterrupted
/// run).
pub fn resume(
    state: RunState,
    threads: Option<usize>,
    sinks: &mut [&mut dyn RunSink],
) -> Result<Finished, SceneError> {
    let mut scene = Scene::from_toml(&state.scene_toml, "the checkpoint's scene")?;
    scene.meshes = state.meshes.clone();
    let options = RunOptions {
        threads: Some(threads.unwrap_or(state.threads)),
        checkpoint_every: state.checkpoint_every,
    };
    in_pool(options.threads, || {
        let mut sim = build(&scene)?;
        sim.restore(&state.sim)?;
        Runner::new(&scene, sim, state.record, options, true, sinks).run()
    })
}

/// Runs `f` on a pool of `threads` workers.
fn in_pool<T: Send>(
    threads: Option<usize>,
    f: impl FnOnce() -> Result<T, SceneError> + Send,
) -> Result<T, SceneError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            return Err(SceneError::InvalidOption {
                option: "threads",
                value: "0".into(),
                rule: "must be at least 1",
            });
        }
        builder = builder.num_threads(n);
    }
    builder.build().map_err(SceneError::ThreadPool)?.install(f)
}

/// One run in progress.
struct Runner<'s, 'k> {
    scene: &'s Scene,
    sim: Simulation,
    record: RunRecord,
    options: RunOptions,
    sinks: &'s mut [&'k mut dyn RunSink],
    started: Instant,
    resumed: bool,
    /// True until the first loop pass of a resumed run, which re-enters after the
    /// checkpoint's frame and checkpoint.
    just_resumed: bool,
    last_good: SimulationSnapshot,
}

impl<'s, 'k> Runner<'s, 'k> {
    fn new(
        scene: &'s Scene,
        sim: Simulation,
        record: RunRecord,
        options: RunOptions,
        resumed: bool,
        sinks: &'s mut [&'k mut dyn RunSink],
    ) -> Self {
        let last_good = sim.snapshot();
        Self {
            scene,
            sim,
            record,
            options,
            sinks,
            started: Instant::now(),
            resumed,
            just_resumed: resumed,
            last_good,
        }
    }

    /// The stages: start, then frames, checkpoints and steps until the duration, then finish.
    fn run(mut self) -> Result<Finished, SceneError> {
        self.start()?;
        loop {
            let time = self.sim.time();
            if !self.just_resumed {
                if time + 1e-12 >= self.record.next_frame || time >= self.scene.duration {
                    self.output_frame(time)?;
                }
                if time >= self.record.next_checkpoint && time < self.scene.duration {
                    self.checkpoint(time)?;
                }
            }
            self.just_resumed = false;
            if time >= self.scene.duration {
                break;
            }
            self.advance()?;
        }
        self.finish()
    }

    fn wall_time_s(&self) -> f64 {
        self.record.wall_time_s + self.started.elapsed().as_secs_f64()
    }

    /// Every sink in order, stopping at the first failure.
    fn each_sink(
        &mut self,
        mut call: impl FnMut(&mut dyn RunSink, &RunView<'_>) -> Result<(), crate::sink::SinkError>,
    ) -> Result<(), SceneError> {
        let view = view(
            self.scene,
            &self.sim,
            &self.record,
            self.resumed,
            self.started,
        );
        for sink in self.sinks.iter_mut() {
            call(&mut **sink, &view).map_err(SceneError::Sink)?;
        }
        Ok(())
    }

    fn start(&mut self) -> Result<(), SceneError> {
        log::info!(
            "{}: {} fluid, {} body, {} wall particles, {} s{}",
            self.scene.name,
            self.sim.fluid().state().len(),
            self.sim.body_particle_count(),
            self.sim.fluid().boundary().len(),
            self.scene.duration,
            if self.resumed {
                format!(", resumed at t = {:.4} s", self.sim.time())
            } else {
                String::new()
            }
        );
        self.each_sink(|sink, view| sink.start(view))
    }

    /// Records the metrics' row of this frame and hands the frame to the sinks.
    fn output_frame(&mut self, time: f64) -> Result<(), SceneError> {
        let mut row = vec![
            ("time_s", time),
            ("steps", self.sim.steps() as f64),
            ("dt_s", f64::from(self.record.last_dt)),
        ];
        self.record
            .scene_metrics
            .at_frame(&self.sim, time, &mut row);
        self.record.metrics.push(&row);
        let frame = Frame {
            index: self.record.frame_index,
            time,
            last: time >= self.scene.duration,
        };
        self.each_sink(|sink, view| sink.frame(view, &frame))?;
        self.record.frame_index += 1;
        self.record.next_frame += 1.0 / self.scene.output.fps;
        Ok(())
    }

    fn state(&self) -> Result<RunState, SceneError> {
        let mut record = self.record.clone();
        record.wall_time_s = self.wall_time_s();
        Ok(RunState {
            scene_toml: self.scene.to_toml()?,
            meshes: self.scene.meshes.clone(),
            threads: rayon::current_num_threads(),
            checkpoint_every: self.options.checkpoint_every,
            sim: self.sim.snapshot(),
            record,
        })
    }

    fn checkpoint(&mut self, time: f64) -> Result<(), SceneError> {
        let every = self.options.checkpoint_every.unwrap_or(f64::INFINITY);
        while self.record.next_checkpoint <= time {
            self.record.next_checkpoint += every;
        }
        let state = self.state()?;
        // A run resumed from this checkpoint starts with a new neighbour search, which scans
        // the grid at its first step: so does this run (see `restart_neighbor_search`).
        self.sim.restart_neighbor_search();
        self.each_sink(|sink, _| sink.checkpoint(&state))
    }

    /// One step, with the state before it kept to fall back on if it fails.
    fn advance(&mut self) -> Result<(), SceneError> {
        self.sim.snapshot_into(&mut self.last_good);
        // A speed no particle of a sound run reaches: the weakly compressible fluid assumes
        // flow far below its sound speed, and a body faster than it has left the fluid.
        let failure = match self.sim.step() {
            Ok(dt) => {
                self.record.last_dt = dt;
                too_fast(&self.sim, self.scene.fluid.sound_speed)
            }
            Err(e) => Some(Failure::from_error(e)?),
        };
        if let Some(failure) = failure {
            self.sim.restore(&self.last_good)?;
            return Err(self.blow_up(failure));
        }
        self.record
            .scene_metrics
            .after_step(&self.sim, self.record.last_dt);
        Ok(())
    }

    /// Lets the sinks keep the last good state and returns the error that reports the
    /// blow-up.
    fn blow_up(&mut self, failure: Failure) -> SceneError {
        let saved = match self.state() {
            Ok(state) => {
                let view = view(
                    self.scene,
                    &self.sim,
                    &self.record,
                    self.resumed,
                    self.started,
                );
                let mut places = Vec::new();
                let mut failed = None;
                for sink in self.sinks.iter_mut() {
                    match sink.save_last_good(&view, &state) {
                        Ok(Some(place)) => places.push(place),
                        Ok(None) => {}
                        Err(e) => failed = Some(e.to_string()),
                    }
                }
                match (failed, places.is_empty()) {
                    (Some(e), _) => format!("writing the last good state failed too: {e}"),
                    (None, true) => "no output sink kept the last good state".to_string(),
                    (None, false) => format!("the last good state is in {}", places.join(" and ")),
                }
            }
            Err(e) => format!("the last good state could not be taken: {e}"),
        };
        SceneError::BlowUp {
            step: self.sim.steps() + 1,
            time: self.sim.time(),
            kind: failure.kind,
            id: failure.id,
            what: failure.what,
            saved,
        }
    }

    fn finish(mut self) -> Result<Finished, SceneError> {
        let wall_time_s = self.wall_time_s();
        let fluid = self.sim.fluid();
        let steps = fluid.steps();
        let summary = Summary {
            scene: self.scene.name.clone(),
            fluid_particles: fluid.state().len(),
            body_particles: self.sim.body_particle_count(),
            wall_particles: fluid.boundary().len(),
            steps,
            simulated_time_s: fluid.time(),
            wall_time_s,
            particle_steps_per_s: fluid.state().len() as f64 * steps as f64 / wall_time_s.max(1e-9),
            threads: rayon::current_num_threads(),
            fluid_phase_ms_per_step: phase_ms_per_step(fluid.phase_times()),
            metrics: self
                .record
                .scene_metrics
                .report(self.scene, &self.sim, &self.record.metrics),
        };
        self.each_sink(|sink, view| sink.finish(view, &summary))?;
        Ok(Finished {
            summary,
            metrics: self.record.metrics,
        })
    }
}

/// The run as the sinks see it (from the runner's fields, so that the sinks can be borrowed
/// beside it).
fn view<'a>(
    scene: &'a Scene,
    sim: &'a Simulation,
    record: &'a RunRecord,
    resumed: bool,
    started: Instant,
) -> RunView<'a> {
    RunView {
        scene,
        sim,
        record,
        resumed,
        wall_time_s: record.wall_time_s + started.elapsed().as_secs_f64(),
    }
}

/// What went wrong in a step that blew up.
#[derive(Debug, Clone)]
struct Failure {
    kind: &'static str,
    id: u32,
    what: String,
}

impl Failure {
    /// The failure a solver reported, or the error itself if it is not a blow-up.
    fn from_error(e: CouplingError) -> Result<Self, SceneError> {
        match e {
            CouplingError::Fluid(springsph_fluid::FluidError::Diverged {
                quantity, id, ..
            }) => Ok(Self {
                kind: "fluid",
                id,
                what: format!("a non-finite {quantity}"),
            }),
            CouplingError::Body(springsph_softbody::BodyError::Diverged {
                quantity, id, ..
            }) => Ok(Self {
                kind: "body",
                id,
                what: format!("a non-finite {quantity}"),
            }),
            other => Err(other.into()),
        }
    }
}

/// The fastest particle, if it is above `limit` (m/s). Runs every step: no allocation.
fn too_fast(sim: &Simulation, limit: f32) -> Option<Failure> {
    let fastest = |velocities: &[Vec3], ids: &[u32]| {
        velocities
            .iter()
            .zip(ids)
            .map(|(v, &id)| (v.length(), id))
            .fold((0.0f32, 0u32), |a, b| if b.0 > a.0 { b } else { a })
    };
    // The fluid's step found its largest speed: the particle is looked for only past the
    // limit.
    let fluid = (sim.fluid().last_step_max_speed() > limit).then(|| {
        let state = sim.fluid().state();
        ("fluid", fastest(state.velocities(), state.ids()))
    });
    let bodies = sim
        .bodies()
        .iter()
        .map(|b| ("body", fastest(b.state().velocities(), b.state().ids())));
    fluid
        .into_iter()
        .chain(bodies)
        .find(|(_, (speed, _))| *speed > limit)
        .map(|(kind, (speed, id))| Failure {
            kind,
            id,
            what: format!(
                "a speed of {speed:.3e} m/s, above the limit of {limit} m/s (the fluid's sound speed)"
            ),
        })
}
