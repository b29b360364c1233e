//! Running a scene and measuring it.

use crate::body_metrics::{self, BellCrossings, Pulse};
use crate::checkpoint::{self, Checkpoint};
use crate::output::{self, write_ply, write_pvd, write_vtu, CsvTable, FrameData, ParticleKind};
use crate::render;
use crate::validation::front_rms_error;
use crate::{BodyIntegrator, BodySettings, BodyShape, BodyVolumeModel, FixedParticles};
use crate::{Scene, SceneError, SceneKind};
use glam::Vec3;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};
use springsph_coupling::{BodyVolumes, CoupledSimulation, CouplingParams};
use springsph_fluid::{sampling, Boundary, FluidSolver, FluidState};
use springsph_softbody::{shapes, BodyParams, BodyState, Integrator, SoftBody, Springs};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How to run a scene.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder (created if missing).
    pub out_dir: PathBuf,
    /// Worker threads (`None`: rayon's default, one per core).
    pub threads: Option<usize>,
    /// Replace a finished run (a `summary.json`) in `out_dir`; without it such a folder is
    /// an error ([`SceneError::OutputExists`]), so no run is overwritten silently.
    pub force: bool,
    /// Write a checkpoint (`checkpoint.bin`) every this many simulated seconds (`None`:
    /// none); [`resume`] continues from the latest.
    pub checkpoint_every: Option<f64>,
}

impl RunOptions {
    /// Default options writing into `out_dir`.
    pub fn new(out_dir: impl Into<PathBuf>) -> Self {
        Self {
            out_dir: out_dir.into(),
            threads: None,
            force: false,
            checkpoint_every: None,
        }
    }
}

/// Reported to the caller after every output frame.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Simulated time so far (s).
    pub time: f64,
    /// Simulated time to reach (s).
    pub duration: f64,
    /// Steps so far.
    pub steps: u64,
    /// Wall-clock time so far (s).
    pub wall_time_s: f64,
    /// Particle-steps per wall-clock second so far.
    pub particle_steps_per_s: f64,
}

/// What `summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Body particles.
    pub body_particles: usize,
    /// Wall particles.
    pub wall_particles: usize,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time (s).
    pub simulated_time_s: f64,
    /// Wall-clock time of the simulation loop, output included (s).
    pub wall_time_s: f64,
    /// (fluid + body particles) × steps / wall time.
    pub particle_steps_per_s: f64,
    /// Worker threads.
    pub threads: usize,
    /// Wall-clock milliseconds per step in each phase of the fluid solver (search, density,
    /// boundary, forces, pressure_solve, integrate), over the steps of this run or, after a
    /// resume, of its last leg: where the time goes.
    pub fluid_phase_ms_per_step: BTreeMap<String, f64>,
    /// Scene-specific metrics.
    #[serde(flatten)]
    pub metrics: BTreeMap<String, Value>,
}

/// Runs `scene`, writing `summary.json`, `metrics.csv` and (if enabled) `frames/` and
/// `frames.pvd` into `options.out_dir`, calling `progress` after every output frame.
pub fn run(
    scene: &Scene,
    options: &RunOptions,
    progress: &mut (dyn FnMut(&Progress) + Send),
) -> Result<Summary, SceneError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = options.threads {
        if n == 0 {
            return Err(SceneError::Invalid("--threads must be at least 1".into()));
        }
        builder = builder.num_threads(n);
    }
    let pool = builder
        .build()
        .map_err(|e| SceneError::Invalid(format!("thread pool: {e}")))?;
    if let Some(every) = options.checkpoint_every {
        if !(every.is_finite() && every > 0.0) {
            return Err(SceneError::Invalid(format!(
                "--checkpoint-every must be > 0 s, got {every}"
            )));
        }
    }
    pool.install(|| run_in_pool(scene, options, progress, None))
}

/// Continues the interrupted run in `dir` from its checkpoint (`checkpoint.bin`), with the
/// checkpoint's scene and checkpoint interval, on `threads` worker threads (`None`: as many as
/// the interrupted run had, which makes the result bit-identical to an uninterrupted run).
/// Refuses a finished run.
pub fn resume(
    dir: &Path,
    threads: Option<usize>,
    progress: &mut (dyn FnMut(&Progress) + Send),
) -> Result<Summary, SceneError> {
    if dir.join("summary.json").exists() {
        return Err(SceneError::OutputExists(dir.to_path_buf()));
    }
    let checkpoint = checkpoint::read(dir)?;
    let scene = Scene::from_toml(
        &checkpoint.scene_toml,
        &dir.join(checkpoint::FILE).display().to_string(),
    )?;
    let options = RunOptions {
        out_dir: dir.to_path_buf(),
        threads: Some(threads.unwrap_or(checkpoint.threads)),
        force: false,
        checkpoint_every: checkpoint.checkpoint_every,
    };
    if options.threads == Some(0) {
        return Err(SceneError::Invalid("--threads must be at least 1".into()));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.threads.unwrap_or(1))
        .build()
        .map_err(|e| SceneError::Invalid(format!("thread pool: {e}")))?;
    pool.install(|| run_in_pool(&scene, &options, progress, Some(checkpoint)))
}

/// Fluid-only metrics that depend on the tank geometry.
struct Geometry {
    /// Inner tank corners, widened by half a spacing: beyond lies the first wall layer.
    inside_lo: Vec3,
    inside_hi: Vec3,
    tank_min: Vec3,
    spacing: f32,
    support_radius: f32,
    /// Dam-break column width L (m).
    column_width: f32,
    /// Initial water height H (m).
    water_height: f32,
}

impl Geometry {
    fn outside_count(&self, positions: &[Vec3]) -> usize {
        positions
            .iter()
            .filter(|p| !(p.cmpgt(self.inside_lo).all() && p.cmplt(self.inside_hi).all()))
            .count()
    }

    /// `(T, Z)` of the surge front: largest x plus half a spacing, from the left wall, over L.
    fn front(&self, time: f64, positions: &[Vec3], g: f64) -> [f64; 2] {
        let l = f64::from(self.column_width);
        let max_x = positions
            .iter()
            .map(|p| p.x)
            .fold(f32::NEG_INFINITY, f32::max);
        let z = (f64::from(max_x) + 0.5 * f64::from(self.spacing) - f64::from(self.tank_min.x)) / l;
        [time * (2.0 * g / l).sqrt(), z]
    }

    /// Mean pressure of the bottom layer of particles (y within one spacing of the floor) at
    /// least `margin` from the side walls,
    /// extrapolated hydrostatically from the layer's mean height down to the floor.
    fn bottom_pressure(&self, state: &FluidState, rest_density: f64, g: f64, margin: f32) -> f64 {
        let floor = self.tank_min.y;
        let (lo, hi) = (
            self.inside_lo + Vec3::splat(0.5 * self.spacing),
            self.inside_hi - Vec3::splat(0.5 * self.spacing),
        );
        let away_from_sides = |p: &Vec3| {
            p.x > lo.x + margin && p.x < hi.x - margin && p.z > lo.z + margin && p.z < hi.z - margin
        };
        let (mut p, mut y, mut n) = (0.0f64, 0.0f64, 0usize);
        for (pos, &pr) in state.positions().iter().zip(state.pressures()) {
            if pos.y < floor + self.spacing && away_from_sides(pos) {
                p += f64::from(pr);
                y += f64::from(pos.y - floor);
                n += 1;
            }
        }
        if n == 0 {
            return 0.0;
        }
        p / n as f64 + rest_density * g * y / n as f64
    }
}

fn run_in_pool(
    scene: &Scene,
    options: &RunOptions,
    progress: &mut (dyn FnMut(&Progress) + Send),
    resume: Option<Checkpoint>,
) -> Result<Summary, SceneError> {
    scene.validate()?;
    let params = scene.fluid.clone();
    params.validate()?;
    let d = params.particle_spacing;
    let mut water = sampling::block(
        Vec3::from_array(scene.water.min),
        Vec3::from_array(scene.water.max),
        d,
    )?;
    let (tank_min, tank_max) = (
        Vec3::from_array(scene.tank.min),
        Vec3::from_array(scene.tank.max),
    );
    if water
        .iter()
        .any(|p| !(p.cmpgt(tank_min).all() && p.cmplt(tank_max).all()))
    {
        return Err(SceneError::Invalid(
            "water must lie inside the tank (water.min/max within tank.min/max)".into(),
        ));
    }
    if scene.kind == SceneKind::Hydrostatic {
        sampling::compress_hydrostatically(
            &mut water,
            &params,
            scene.water.min[1],
            scene.water.max[1],
        )?;
    }
    let built = scene.body.as_ref().map(build_body).transpose()?;
    if let Some(built) = &built {
        // Body particles sit l0/2 + d/2 from the nearest fluid particle, as at a wall.
        let l0 = scene.body.as_ref().map_or(d, |b| b.spacing);
        let before = water.len();
        body_metrics::carve(&mut water, built.body.state().positions(), 0.5 * (d + l0));
        if water.len() < before {
            // Not an error: this is how a body is placed in water (see ARCHITECTURE.md).
            log::info!(
                "{}: removed {} fluid particles overlapping the body",
                scene.name,
                before - water.len()
            );
        }
        if water.is_empty() {
            return Err(SceneError::InvalidValue {
                key: "water".into(),
                value: format!("{:?}..{:?}", scene.water.min, scene.water.max),
                rule: "lies entirely inside the body: no fluid particle is left".into(),
            });
        }
    }
    let walls = sampling::box_tank(
        tank_min,
        tank_max,
        d,
        scene.tank.wall_layers,
        scene.tank.open_top,
    )?;
    let mass = sampling::lattice_mass(&params)?;
    let state = FluidState::new(water, mass, params.rest_density)?;
    let friction: Vec<f32> = walls
        .iter()
        .map(|p| {
            if p.y < tank_min.y {
                scene.tank.floor_friction
            } else {
                scene.tank.side_friction
            }
        })
        .collect();
    let boundary = Boundary::with_volume(walls, mass / params.rest_density)?
        .with_friction_factors(friction)?;
    let g = f64::from(params.gravity_vector().length());
    let rest_density = f64::from(params.rest_density);
    let geometry = Geometry {
        inside_lo: tank_min - Vec3::splat(0.5 * d),
        inside_hi: tank_max + Vec3::splat(0.5 * d),
        tank_min,
        spacing: d,
        support_radius: params.support_radius,
        column_width: scene.water.max[0] - scene.water.min[0],
        water_height: scene.water.max[1] - scene.water.min[1],
    };
    let solver = FluidSolver::new(params, state, boundary)?;
    let body_spacing = scene.body.as_ref().map_or(d, |b| b.spacing);
    let (body, layout) = match built {
        Some(b) => (Some(b.body), b.layout),
        None => (None, BodyLayout::Other),
    };
    let pulse = match (&layout, scene.body.as_ref().and_then(|b| b.pulse.clone())) {
        (BodyLayout::Bell { centre, radius }, Some(settings)) => {
            let b = body.as_ref().expect("a bell layout comes with a body");
            let springs = b.springs();
            Some(Pulse::new(
                settings,
                b.state().positions(),
                springs.first(),
                springs.second(),
                springs.rest_lengths(),
                *centre,
                *radius,
            ))
        }
        (_, Some(_)) => {
            return Err(SceneError::Invalid(
                "body.pulse needs a bell (body.shape = { bell = ... })".into(),
            ))
        }
        _ => None,
    };
    let crossings = match (&layout, body.as_ref()) {
        (BodyLayout::Bell { centre, .. }, Some(b)) => Some(BellCrossings::new(
            b.state().positions(),
            *centre,
            body_spacing,
            scene.fluid.support_radius,
            solver.state().len(),
        )),
        _ => None,
    };
    let coupling = CouplingParams {
        body_volumes: match scene.coupling.body_volumes {
            BodyVolumeModel::Akinci => BodyVolumes::Akinci,
            BodyVolumeModel::Lattice => BodyVolumes::Lattice {
                spacing: body_spacing,
            },
        },
        length_ratio_threshold: scene.coupling.length_ratio_threshold,
        min_length_ratio_density: scene.coupling.min_length_ratio_density,
        max_length_ratio_density: scene.coupling.max_length_ratio_density,
        body_rest_density: scene.fluid.rest_density,
        ..CouplingParams::default()
    };
    let mut sim = CoupledSimulation::new(Some(solver), body, coupling)?;
    fluid_mut(&mut sim).set_velocity_damping(scene.settle_damping)?;
    let resuming = resume.is_some();
    let mut record = RunRecord {
        settling: scene.settle_time > 0.0,
        crossings,
        next_checkpoint: options.checkpoint_every.unwrap_or(f64::INFINITY),
        ..RunRecord::default()
    };
    if !record.settling {
        fluid_mut(&mut sim).set_velocity_damping(0.0)?;
    }
    let mut pictures: Vec<image::RgbImage> = Vec::new();
    if let Some(checkpoint) = resume {
        sim.restore(&checkpoint.sim)?;
        record = checkpoint.record;
        for path in &record.pictures {
            let full = options.out_dir.join(path);
            let picture = image::open(&full)
                .map_err(|e| SceneError::io(&full, e))?
                .to_rgb8();
            pictures.push(picture);
        }
    }

    let out = &options.out_dir;
    prepare_output_folder(out, options.force, resuming)?;
    let frames_dir = out.join("frames");
    if scene.output.frames {
        std::fs::create_dir_all(&frames_dir).map_err(|e| SceneError::io(&frames_dir, e))?;
        output::remove_partials(&frames_dir)?;
        let b = fluid_of(&sim).boundary();
        write_vtu(
            &out.join("walls.vtu"),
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

    let fluid_particles = fluid_of(&sim).state().len();
    log::info!(
        "{}: {} fluid, {} body, {} wall particles, {} s; output in {}{}",
        scene.name,
        fluid_particles,
        sim.body().map_or(0, |b| b.state().len()),
        fluid_of(&sim).boundary().len(),
        scene.duration,
        out.display(),
        if resuming {
            format!(", resumed at t = {:.4} s", fluid_of(&sim).time())
        } else {
            String::new()
        }
    );
    let fluid_volume = mass / scene.fluid.rest_density;
    let started = Instant::now();
    let render_settings = scene.output.render.as_ref().filter(|r| r.pictures > 0);
    if let Some(r) = render_settings {
        r.validate()?;
        let dir = out.join("renders");
        std::fs::create_dir_all(&dir).map_err(|e| SceneError::io(&dir, e))?;
        output::remove_partials(&dir)?;
    }
    let total_frames = (scene.duration * scene.output.fps).floor() as u64 + 1;
    // Spread the pictures from the first frame to the last.
    let render_stride = render_settings.map_or(u64::MAX, |r| {
        let gaps = u64::from(r.pictures.saturating_sub(1)).max(1);
        total_frames.saturating_sub(1).div_ceil(gaps).max(1)
    });
    let frame_interval = 1.0 / scene.output.fps;
    // A speed no particle of a sound run reaches: the weakly compressible fluid assumes flow
    // far below its sound speed, and a body faster than the fluid's sound speed has left it.
    let speed_limit = scene.fluid.sound_speed;
    let mut last_good = sim.snapshot();
    let mut just_resumed = resuming;
    let elapsed = |record: &RunRecord| record.wall_time_s + started.elapsed().as_secs_f64();
    loop {
        let time = fluid_of(&sim).time();
        // A resumed run re-enters the loop where its checkpoint was taken: after that
        // iteration's output.
        if !just_resumed && (time + 1e-12 >= record.next_frame || time >= scene.duration) {
            let diag = fluid_of(&sim).diagnostics();
            let outside = geometry.outside_count(fluid_of(&sim).state().positions());
            record.max_outside = record.max_outside.max(outside);
            let mut row = vec![
                ("time_s", time),
                ("steps", fluid_of(&sim).steps() as f64),
                ("dt_s", f64::from(record.last_dt)),
                ("kinetic_energy_j", diag.kinetic_energy),
                ("momentum_x", diag.momentum.x),
                ("momentum_y", diag.momentum.y),
                ("momentum_z", diag.momentum.z),
                ("max_density_error", diag.max_density_error),
                ("mean_density_error", diag.mean_density_error),
                ("max_speed_m_s", diag.max_speed),
                ("outside_tank", outside as f64),
            ];
            match scene.kind {
                SceneKind::DamBreak => {
                    let front = geometry.front(time, fluid_of(&sim).state().positions(), g);
                    record.fronts.push(front);
                    row.push(("front_t", front[0]));
                    row.push(("front_z", front[1]));
                }
                SceneKind::Hydrostatic => {
                    let p = geometry.bottom_pressure(fluid_of(&sim).state(), rest_density, g, 0.0);
                    row.push(("bottom_pressure_pa", p));
                    let c = geometry.bottom_pressure(
                        fluid_of(&sim).state(),
                        rest_density,
                        g,
                        geometry.support_radius,
                    );
                    row.push(("bottom_pressure_centre_pa", c));
                }
                SceneKind::Membrane
                | SceneKind::FallingBox
                | SceneKind::Jellyfish
                | SceneKind::BoxDrop => {}
            }
            if let Some(body) = sim.body() {
                let positions = body.state().positions();
                let fluid_positions = fluid_of(&sim).state().positions();
                let penetrated = penetrated_count(
                    &layout,
                    record.crossings.as_ref(),
                    fluid_positions,
                    positions,
                    body_spacing,
                );
                let centroid = body_metrics::centroid(positions);
                record.body_track.push((time, centroid));
                row.push(("body_centroid_y_m", centroid.y));
                if let BodyLayout::Box { .. } = layout {
                    let surface = body_metrics::free_surface_height(
                        fluid_positions,
                        positions,
                        (tank_min, tank_max),
                        fluid_volume,
                        geometry.support_radius,
                    );
                    let fraction = surface.map_or(f64::NAN, |s| {
                        body_metrics::submerged_fraction(positions, s, body_spacing)
                    });
                    row.push(("submerged_fraction", fraction));
                }
                record.max_penetrated = record.max_penetrated.max(penetrated);
                let stretch = body.springs().max_stretch(positions).unwrap_or(1.0);
                record.max_stretch = record.max_stretch.max(stretch);
                let l = sim.length_ratio_densities();
                let (lo, hi) = l.iter().fold((f32::INFINITY, f32::NEG_INFINITY), |a, &v| {
                    (a.0.min(v), a.1.max(v))
                });
                if !l.is_empty() {
                    record.min_l_dens = record.min_l_dens.min(lo);
                    record.max_l_dens = record.max_l_dens.max(hi);
                }
                row.push(("penetrated_fluid_particles", penetrated as f64));
                row.push(("max_body_stretch", f64::from(stretch)));
                row.push(("min_length_ratio_density", f64::from(lo)));
            }
            record.metrics.push(&row);
            if scene.output.frames {
                let name = PathBuf::from(format!("frames/frame_{:05}.vtu", record.frames.len()));
                write_fluid_frame(&sim, &out.join(&name), scene.output.ply, true)?;
                log::debug!("t = {time:.4} s: wrote {}", name.display());
                record.frames.push((time, name));
                if sim.body().is_some() {
                    let name =
                        PathBuf::from(format!("frames/body_{:05}.vtu", record.body_frames.len()));
                    write_body_frame(&sim, &out.join(&name), scene.output.ply, true)?;
                    record.body_frames.push((time, name));
                }
            }
            if let Some(r) = render_settings {
                let last = time >= scene.duration;
                if (record.frame_index % render_stride == 0 || last)
                    && pictures.len() < r.pictures as usize
                {
                    let picture = picture(r, &sim, d, body_spacing);
                    let name =
                        PathBuf::from(format!("renders/render_{:05}.png", record.frame_index));
                    render::save(&picture, &out.join(&name))?;
                    pictures.push(picture);
                    record.pictures.push(name);
                }
            }
            record.frame_index += 1;
            record.next_frame += frame_interval;
            let wall = elapsed(&record);
            progress(&Progress {
                time,
                duration: scene.duration,
                steps: fluid_of(&sim).steps(),
                wall_time_s: wall,
                particle_steps_per_s: fluid_particles as f64 * fluid_of(&sim).steps() as f64
                    / wall.max(1e-9),
            });
        }
        if let Some(every) = options.checkpoint_every {
            if !just_resumed && time >= record.next_checkpoint && time < scene.duration {
                while record.next_checkpoint <= time {
                    record.next_checkpoint += every;
                }
                let path = write_checkpoint(scene, options, &sim, &record, elapsed(&record))?;
                log::debug!("t = {time:.4} s: wrote {}", path.display());
            }
        }
        just_resumed = false;
        if time >= scene.duration {
            break;
        }
        if record.settling && time >= scene.settle_time {
            record.settling = false;
            fluid_mut(&mut sim).set_velocity_damping(0.0)?;
        }
        if let (Some(pulse), Some(body)) = (pulse.as_ref(), sim.body_mut()) {
            // The bell rests through the settling phase and pulses from its end.
            pulse.apply(
                (time - scene.settle_time).max(0.0),
                body.springs_mut().rest_lengths_mut(),
            );
        }
        sim.snapshot_into(&mut last_good);
        let failure = match sim.step() {
            Ok(dt) => {
                record.last_dt = dt;
                too_fast(&sim, speed_limit)
            }
            Err(e) => Some(Failure::from_error(e)?),
        };
        if let Some(failure) = failure {
            sim.restore(&last_good)?;
            let wall = elapsed(&record);
            return Err(blow_up(scene, options, &sim, &record, failure, wall));
        }
        if let (Some(c), Some(body)) = (record.crossings.as_mut(), sim.body()) {
            let s = fluid_of(&sim).state();
            c.update(s.positions(), s.ids(), body.state().positions());
        }
        if scene.kind == SceneKind::Hydrostatic && !record.settling {
            // Time mean over every step after settling, weighted by the step.
            let p = geometry.bottom_pressure(fluid_of(&sim).state(), rest_density, g, 0.0);
            record.settled_bottom_pressure.0 += p * f64::from(record.last_dt);
            record.settled_bottom_pressure.1 += 1;
            record.settled_time += f64::from(record.last_dt);
        }
    }
    let wall_time_s = elapsed(&record);

    let diag = fluid_of(&sim).diagnostics();
    let mut extra = BTreeMap::new();
    extra.insert("description".into(), json!(scene.description));
    extra.insert("kinetic_energy_j".into(), json!(diag.kinetic_energy));
    extra.insert("max_density_error".into(), json!(diag.max_density_error));
    extra.insert("mean_density_error".into(), json!(diag.mean_density_error));
    extra.insert("max_speed_m_s".into(), json!(diag.max_speed));
    extra.insert(
        "outside_tank_particles".into(),
        json!(geometry.outside_count(fluid_of(&sim).state().positions())),
    );
    extra.insert(
        "max_outside_tank_particles".into(),
        json!(record.max_outside),
    );
    if let Some(body) = sim.body() {
        let positions = body.state().positions();
        extra.insert(
            "penetrated_fluid_particles".into(),
            json!(penetrated_count(
                &layout,
                record.crossings.as_ref(),
                fluid_of(&sim).state().positions(),
                positions,
                body_spacing
            )),
        );
        extra.insert(
            "max_penetrated_fluid_particles".into(),
            json!(record.max_penetrated),
        );
        extra.insert("max_body_stretch".into(), json!(record.max_stretch));
        extra.insert("min_length_ratio_density".into(), json!(record.min_l_dens));
        extra.insert("max_length_ratio_density".into(), json!(record.max_l_dens));
        extra.insert(
            "length_ratio_threshold".into(),
            json!(scene.coupling.length_ratio_threshold),
        );
    }
    match scene.kind {
        SceneKind::Membrane | SceneKind::BoxDrop => {}
        SceneKind::FallingBox => {
            if let Some(body) = sim.body() {
                let positions = body.state().positions();
                let surface = body_metrics::free_surface_height(
                    fluid_of(&sim).state().positions(),
                    positions,
                    (tank_min, tank_max),
                    fluid_volume,
                    geometry.support_radius,
                );
                let fraction =
                    surface.map(|s| body_metrics::submerged_fraction(positions, s, body_spacing));
                let lowest = positions.iter().map(|p| p.y).fold(f32::INFINITY, f32::min);
                let heights: Vec<(f64, f64)> =
                    record.body_track.iter().map(|(t, c)| (*t, c.y)).collect();
                extra.insert("submerged_fraction".into(), json!(fraction));
                extra.insert("free_surface_height_m".into(), json!(surface));
                extra.insert(
                    "floor_gap_m".into(),
                    json!(lowest - 0.5 * body_spacing - tank_min.y),
                );
                extra.insert(
                    "settle_time_s".into(),
                    json!(body_metrics::settle_time(
                        &heights,
                        f64::from(SETTLE_BAND * body_spacing)
                    )),
                );
                extra.insert(
                    "body_centroid_y_m".into(),
                    json!(record.body_track.last().map(|(_, c)| c.y)),
                );
            }
        }
        SceneKind::Jellyfish => {
            if let Some(pulse) = pulse.as_ref() {
                let time = fluid_of(&sim).time();
                let t0 = scene.settle_time;
                let pulses = pulse.completed((time - t0).max(0.0));
                // Centroid height at the start of each pulse (the nearest output frame).
                let at = |t: f64| {
                    record
                        .body_track
                        .iter()
                        .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
                        .map_or(0.0, |(_, c)| c.y)
                };
                let boundary = |k: u64| t0 + k as f64 * pulse.period();
                let per_pulse: Vec<f64> = (0..pulses)
                    .map(|k| at(boundary(k + 1)) - at(boundary(k)))
                    .collect();
                let rise = at(boundary(pulses)) - at(boundary(0));
                extra.insert("pulses".into(), json!(pulses));
                extra.insert(
                    "displacement_per_pulse_m".into(),
                    json!(if pulses > 0 {
                        rise / pulses as f64
                    } else {
                        0.0
                    }),
                );
                extra.insert("pulse_displacements_m".into(), json!(per_pulse));
                extra.insert("axis".into(), json!([0.0, 1.0, 0.0]));
            }
        }
        SceneKind::DamBreak => {
            let (all, n_all) = front_rms_error(&record.fronts, None);
            let (ko, n_ko) = front_rms_error(&record.fronts, Some("KO"));
            let (mm, n_mm) = front_rms_error(&record.fronts, Some("MM"));
            extra.insert("front_positions".into(), json!(record.fronts));
            extra.insert("front_rms_error".into(), json!(all));
            extra.insert("front_rms_error_ko".into(), json!(ko));
            extra.insert("front_rms_error_mm".into(), json!(mm));
            extra.insert("front_points_compared".into(), json!([n_all, n_ko, n_mm]));
            extra.insert("column_width_m".into(), json!(geometry.column_width));
        }
        SceneKind::Hydrostatic => {
            // Time mean over the steps after the settling phase (the final snapshot too).
            let final_pressure =
                geometry.bottom_pressure(fluid_of(&sim).state(), rest_density, g, 0.0);
            let measured = if record.settled_bottom_pressure.1 > 0 && record.settled_time > 0.0 {
                record.settled_bottom_pressure.0 / record.settled_time
            } else {
                final_pressure
            };
            let expected = rest_density * g * f64::from(geometry.water_height);
            extra.insert("bottom_pressure_pa".into(), json!(measured));
            extra.insert("bottom_pressure_final_pa".into(), json!(final_pressure));
            extra.insert("expected_bottom_pressure_pa".into(), json!(expected));
            extra.insert(
                "bottom_pressure_error".into(),
                json!((measured - expected) / expected),
            );
        }
    }
    let summary = Summary {
        scene: scene.name.clone(),
        fluid_particles,
        body_particles: sim.body().map_or(0, |b| b.state().len()),
        wall_particles: fluid_of(&sim).boundary().len(),
        steps: fluid_of(&sim).steps(),
        simulated_time_s: fluid_of(&sim).time(),
        wall_time_s,
        particle_steps_per_s: fluid_particles as f64 * fluid_of(&sim).steps() as f64
            / wall_time_s.max(1e-9),
        threads: rayon::current_num_threads(),
        fluid_phase_ms_per_step: phase_ms_per_step(fluid_of(&sim).phase_times()),
        metrics: extra,
    };
    if let Some(sheet) = render::contact_sheet(&pictures, 3) {
        render::save(&sheet, &out.join("contact_sheet.png"))?;
    }
    record.metrics.write(&out.join("metrics.csv"))?;
    crate::plots::write_plots(out)?;
    if scene.output.frames {
        write_pvd(&out.join("frames.pvd"), &record.frames)?;
        if !record.body_frames.is_empty() {
            write_pvd(&out.join("body.pvd"), &record.body_frames)?;
        }
    }
    write_json(&out.join("summary.json"), &summary)?;
    // A finished run needs no checkpoint; `resume` refuses a finished run anyway.
    let stale = out.join(checkpoint::FILE);
    if stale.exists() {
        std::fs::remove_file(&stale).map_err(|e| SceneError::io(&stale, e))?;
    }
    Ok(summary)
}

/// Everything the runner accumulates over a run besides the simulation itself: metrics rows,
/// frame lists, extremes, counters. Part of a checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct RunRecord {
    metrics: CsvTable,
    frames: Vec<(f64, PathBuf)>,
    body_frames: Vec<(f64, PathBuf)>,
    fronts: Vec<[f64; 2]>,
    max_penetrated: usize,
    max_stretch: f32,
    min_l_dens: f32,
    max_l_dens: f32,
    max_outside: usize,
    body_track: Vec<(f64, glam::DVec3)>,
    /// Pictures written so far, relative to the output folder.
    pictures: Vec<PathBuf>,
    frame_index: u64,
    last_dt: f32,
    next_frame: f64,
    settling: bool,
    /// Σ p dt and the steps it spans, after the settling phase (hydrostatic).
    settled_bottom_pressure: (f64, usize),
    settled_time: f64,
    crossings: Option<BellCrossings>,
    /// Wall-clock seconds spent before this process took over (resumed runs).
    wall_time_s: f64,
    next_checkpoint: f64,
}

impl Default for RunRecord {
    fn default() -> Self {
        Self {
            metrics: CsvTable::default(),
            frames: Vec::new(),
            body_frames: Vec::new(),
            fronts: Vec::new(),
            max_penetrated: 0,
            max_stretch: 1.0,
            min_l_dens: 1.0,
            max_l_dens: 1.0,
            max_outside: 0,
            body_track: Vec::new(),
            pictures: Vec::new(),
            frame_index: 0,
            last_dt: 0.0,
            next_frame: 0.0,
            settling: false,
            settled_bottom_pressure: (0.0, 0),
            settled_time: 0.0,
            crossings: None,
            wall_time_s: 0.0,
            next_checkpoint: f64::INFINITY,
        }
    }
}

/// Makes `out` ready for a run: refuses a finished run (`summary.json`) or an interrupted one
/// (`checkpoint.bin`) unless `force`, in which case their frames, pictures, plots and
/// checkpoint go; a resumed run keeps everything but temporary files.
fn prepare_output_folder(out: &Path, force: bool, resuming: bool) -> Result<(), SceneError> {
    if !resuming {
        let finished = out.join("summary.json").exists();
        let interrupted = out.join(checkpoint::FILE).exists();
        if (finished || interrupted) && !force {
            return Err(if finished {
                SceneError::OutputExists(out.to_path_buf())
            } else {
                SceneError::InterruptedRunExists(out.to_path_buf())
            });
        }
        if finished || interrupted {
            // Frames and pictures of the old run would otherwise mix with the new ones.
            for folder in ["frames", "renders", "plots"] {
                let old = out.join(folder);
                if old.exists() {
                    std::fs::remove_dir_all(&old).map_err(|e| SceneError::io(&old, e))?;
                }
            }
            for file in [checkpoint::FILE, "summary.json"] {
                let old = out.join(file);
                if old.exists() {
                    std::fs::remove_file(&old).map_err(|e| SceneError::io(&old, e))?;
                }
            }
        }
    }
    std::fs::create_dir_all(out).map_err(|e| SceneError::io(out, e))?;
    output::remove_partials(out)
}

/// Writes the fluid's particles as `.vtu` (and `.ply` with `ply`); `fields` adds density
/// and pressure (left out for a state whose last step failed).
fn write_fluid_frame(
    sim: &CoupledSimulation,
    path: &Path,
    ply: bool,
    fields: bool,
) -> Result<(), SceneError> {
    let s = fluid_of(sim).state();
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

/// Writes the body's particles with `length_ratio_density` and `stretch`; `fields` adds the
/// fluid's density and pressure at them.
fn write_body_frame(
    sim: &CoupledSimulation,
    path: &Path,
    ply: bool,
    fields: bool,
) -> Result<(), SceneError> {
    let Some(body) = sim.body() else {
        return Ok(());
    };
    let st = body.state();
    let stretch = particle_stretch(body.springs(), st.positions());
    let fluid = fluid_of(sim);
    let data = FrameData {
        positions: st.positions(),
        velocities: Some(st.velocities()),
        // Empty before the first step.
        densities: Some(fluid.partner_densities()).filter(|d| fields && d.len() == st.len()),
        pressures: Some(fluid.partner_pressures()).filter(|p| fields && p.len() == st.len()),
        ids: Some(st.ids()),
        kind: ParticleKind::Body,
        extras: &[
            ("length_ratio_density", sim.length_ratio_densities()),
            ("stretch", &stretch),
        ],
    };
    write_vtu(path, &data)?;
    if ply {
        write_ply(&path.with_extension("ply"), &data)?;
    }
    Ok(())
}

fn write_checkpoint(
    scene: &Scene,
    options: &RunOptions,
    sim: &CoupledSimulation,
    record: &RunRecord,
    wall_time_s: f64,
) -> Result<PathBuf, SceneError> {
    let mut record = record.clone();
    record.wall_time_s = wall_time_s;
    checkpoint::write(
        &options.out_dir,
        &Checkpoint {
            scene_toml: scene.to_toml()?,
            threads: rayon::current_num_threads(),
            checkpoint_every: options.checkpoint_every,
            sim: sim.snapshot(),
            record,
        },
    )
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
    fn from_error(e: springsph_coupling::CouplingError) -> Result<Self, SceneError> {
        use springsph_coupling::CouplingError as C;
        match e {
            C::Fluid(springsph_fluid::FluidError::Diverged { quantity, id, .. }) => Ok(Self {
                kind: "fluid",
                id,
                what: format!("a non-finite {quantity}"),
            }),
            C::Body(springsph_softbody::BodyError::Diverged { quantity, id, .. }) => Ok(Self {
                kind: "body",
                id,
                what: format!("a non-finite {quantity}"),
            }),
            other => Err(other.into()),
        }
    }
}

/// The fastest particle, if it is above `limit` (m/s). Runs every step: no allocation.
fn too_fast(sim: &CoupledSimulation, limit: f32) -> Option<Failure> {
    let fastest = |velocities: &[Vec3], ids: &[u32]| {
        velocities
            .iter()
            .zip(ids)
            .map(|(v, &id)| (v.length(), id))
            .fold((0.0f32, 0u32), |a, b| if b.0 > a.0 { b } else { a })
    };
    let fluid = fluid_of(sim).state();
    let body = sim
        .body()
        .map(|b| ("body", fastest(b.state().velocities(), b.state().ids())));
    std::iter::once(("fluid", fastest(fluid.velocities(), fluid.ids())))
        .chain(body)
        .find(|(_, (speed, _))| *speed > limit)
        .map(|(kind, (speed, id))| Failure {
            kind,
            id,
            what: format!(
                "a speed of {speed:.3e} m/s, above the limit of {limit} m/s (the fluid's sound speed)"
            ),
        })
}

/// Writes the last good state (frames and a checkpoint, and the metrics so far) and
/// returns the error that reports the blow-up.
fn blow_up(
    scene: &Scene,
    options: &RunOptions,
    sim: &CoupledSimulation,
    record: &RunRecord,
    failure: Failure,
    wall_time_s: f64,
) -> SceneError {
    let out = &options.out_dir;
    let written = (|| -> Result<(PathBuf, PathBuf), SceneError> {
        let frames = out.join("frames");
        std::fs::create_dir_all(&frames).map_err(|e| SceneError::io(&frames, e))?;
        let frame = frames.join("last_good.vtu");
        write_fluid_frame(sim, &frame, scene.output.ply, false)?;
        write_body_frame(
            sim,
            &frames.join("body_last_good.vtu"),
            scene.output.ply,
            false,
        )?;
        record.metrics.write(&out.join("metrics.csv"))?;
        let checkpoint = write_checkpoint(scene, options, sim, record, wall_time_s)?;
        Ok((frame, checkpoint))
    })();
    let saved = match written {
        Ok((frame, checkpoint)) => format!(
            "the last good state is in {} and {}",
            frame.display(),
            checkpoint.display()
        ),
        Err(e) => format!("writing the last good state failed too: {e}"),
    };
    SceneError::BlowUp {
        step: fluid_of(sim).steps() + 1,
        time: fluid_of(sim).time(),
        kind: failure.kind,
        id: failure.id,
        what: failure.what,
        saved,
    }
}

/// A picture of the fluid and the body now.
fn picture(
    settings: &render::RenderSettings,
    sim: &CoupledSimulation,
    fluid_spacing: f32,
    body_spacing: f32,
) -> image::RgbImage {
    let state = fluid_of(sim).state();
    let pressures = state.pressures();
    // The 98th percentile: single-particle pressure spikes would wash out the scale.
    let mut sorted = pressures.to_vec();
    sorted.sort_by(f32::total_cmp);
    let max_pressure = sorted
        .get(sorted.len().saturating_sub(1) * 98 / 100)
        .copied()
        .unwrap_or(0.0);
    let fluid_color = |k: usize| render::fluid_color(settings, pressures[k], max_pressure);
    let mut sets = vec![render::Splats {
        positions: state.positions(),
        radius: 0.5 * fluid_spacing,
        color: &fluid_color,
    }];
    let stretch = sim
        .body()
        .map(|b| particle_stretch(b.springs(), b.state().positions()))
        .unwrap_or_default();
    let body_color = |k: usize| render::body_color(settings, stretch[k]);
    if let Some(body) = sim.body() {
        sets.push(render::Splats {
            positions: body.state().positions(),
            radius: 0.5 * body_spacing,
            color: &body_color,
        });
    }
    render::render(settings, &sets)
}

/// Every scene has water, so its simulation always holds a fluid.
/// Milliseconds per step in each phase.
fn phase_ms_per_step(times: &springsph_fluid::PhaseTimes) -> BTreeMap<String, f64> {
    let steps = times.steps.max(1) as f64;
    let mut out: BTreeMap<String, f64> = times
        .phases()
        .iter()
        .map(|(name, t)| (name.to_string(), t.as_secs_f64() * 1e3 / steps))
        .collect();
    out.insert("total".into(), times.total().as_secs_f64() * 1e3 / steps);
    out.insert(
        "search_rebuilds_per_step".into(),
        times.search_rebuilds as f64 / steps,
    );
    if times.pressure_iterations > 0 {
        out.insert(
            "pressure_iterations_per_step".into(),
            times.pressure_iterations as f64 / steps,
        );
    }
    out
}

fn fluid_of(sim: &CoupledSimulation) -> &FluidSolver {
    sim.fluid().expect("every scene has water")
}

fn fluid_mut(sim: &mut CoupledSimulation) -> &mut FluidSolver {
    sim.fluid_mut().expect("every scene has water")
}

/// A settled body stays within this many body spacings of its final centroid height.
const SETTLE_BAND: f32 = 0.2;

/// What the metrics need to know of a body's layout.
#[derive(Debug, Clone)]
enum BodyLayout {
    /// A solid lattice: which particles are interior.
    Box { interior: Vec<bool> },
    /// A bell about `centre` of radius `radius`.
    Bell { centre: Vec3, radius: f32 },
    /// A sheet (membrane).
    Other,
}

struct BuiltBody {
    body: SoftBody,
    layout: BodyLayout,
}

/// Builds the scene's body: particles, fixed rim, springs by radius, integrator.
fn build_body(settings: &BodySettings) -> Result<BuiltBody, SceneError> {
    let l0 = settings.spacing;
    let (points, rim, layout) = match &settings.shape {
        BodyShape::Sheet {
            min,
            nx,
            nz,
            layers,
        } => {
            let points = shapes::sheet(Vec3::from_array(*min), *nx, *nz, *layers, l0)?;
            let rim: Vec<usize> = (0..points.len())
                .filter(|&k| {
                    let (x, z) = (k % nx, (k / nx) % nz);
                    x == 0 || z == 0 || x == nx - 1 || z == nz - 1
                })
                .collect();
            (points, rim, BodyLayout::Other)
        }
        BodyShape::Box { min, counts } => {
            let [nx, ny, nz] = *counts;
            let points = shapes::box_lattice(Vec3::from_array(*min), nx, ny, nz, l0)?;
            let interior = body_metrics::box_interior(*counts);
            (points, Vec::new(), BodyLayout::Box { interior })
        }
        BodyShape::Bell { centre, radius } => {
            let centre = Vec3::from_array(*centre);
            let points = shapes::hemisphere(centre, *radius, l0)?;
            let rim: Vec<usize> = (0..points.len())
                .filter(|&k| points[k].y - centre.y < 0.5 * l0)
                .collect();
            let layout = BodyLayout::Bell {
                centre,
                radius: *radius,
            };
            (points, rim, layout)
        }
    };
    let mass = shapes::particle_mass(settings.specific_gravity, l0)?;
    let mut state = BodyState::new(points, mass)?;
    match settings.fixed {
        FixedParticles::None => {}
        FixedParticles::SheetRim => {
            if rim.is_empty() {
                return Err(SceneError::InvalidValue {
                    key: "body.fixed".into(),
                    value: "\"sheet-rim\"".into(),
                    rule: "needs a sheet or a bell (body.shape)".into(),
                });
            }
            state.fix(&rim)?;
        }
        FixedParticles::All => {
            let all: Vec<usize> = (0..state.len()).collect();
            state.fix(&all)?;
        }
    }
    let springs = Springs::by_radius(
        state.positions(),
        settings.connection_radius * l0,
        settings.stiffness,
        settings.damping,
    )?;
    let integrator = match settings.integrator {
        BodyIntegrator::Implicit => Integrator::ImplicitEuler,
        BodyIntegrator::Explicit => Integrator::SymplecticEuler {
            max_substeps: 100_000,
        },
    };
    let body = SoftBody::new(
        state,
        springs,
        BodyParams {
            integrator,
            ..BodyParams::default()
        },
    )?;
    Ok(BuiltBody { body, layout })
}

/// Largest `|r|/r0` over each particle's springs (1 without springs).
fn particle_stretch(springs: &Springs, positions: &[Vec3]) -> Vec<f32> {
    (0..springs.particle_count())
        .map(|i| {
            springs
                .partners(i)
                .iter()
                .zip(springs.spring_indices(i))
                .filter(|(_, &s)| springs.rest_lengths()[s as usize] > 0.0)
                .map(|(&q, &s)| {
                    (positions[i] - positions[q as usize]).length()
                        / springs.rest_lengths()[s as usize]
                })
                .fold(1.0, f32::max)
        })
        .collect()
}

/// Fluid particles on the wrong side of the body (see the crate docs for each layout).
fn penetrated_count(
    layout: &BodyLayout,
    crossings: Option<&BellCrossings>,
    fluid: &[Vec3],
    body: &[Vec3],
    l0: f32,
) -> usize {
    match layout {
        BodyLayout::Box { interior } => body_metrics::inside_solid(fluid, body, interior, l0),
        BodyLayout::Bell { .. } => crossings.map_or(0, BellCrossings::crossed),
        BodyLayout::Other => body_metrics::below_membrane(fluid, body, l0),
    }
}

fn write_json(path: &Path, summary: &Summary) -> Result<(), SceneError> {
    let text = serde_json::to_string_pretty(summary).map_err(|e| SceneError::io(path, e))?;
    crate::output::write_bytes(path, (text + "\n").as_bytes())
}
