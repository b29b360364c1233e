//! Running a scene and measuring it.

use crate::output::{write_pvd, write_vtu, CsvTable, FrameData, ParticleKind};
use crate::validation::front_rms_error;
use crate::{Scene, SceneError, SceneKind};
use glam::Vec3;
use serde::Serialize;
use serde_json::{json, Value};
use springsph_fluid::{sampling, Boundary, FluidSolver, FluidState};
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
}

impl RunOptions {
    /// Default options writing into `out_dir`.
    pub fn new(out_dir: impl Into<PathBuf>) -> Self {
        Self {
            out_dir: out_dir.into(),
            threads: None,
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
    pool.install(|| run_in_pool(scene, options, progress))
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
) -> Result<Summary, SceneError> {
    if !(scene.duration.is_finite() && scene.duration > 0.0) {
        return Err(SceneError::Invalid(format!(
            "duration must be > 0 s, got {}",
            scene.duration
        )));
    }
    if !(scene.output.fps.is_finite() && scene.output.fps > 0.0) {
        return Err(SceneError::Invalid(format!(
            "output.fps must be > 0, got {}",
            scene.output.fps
        )));
    }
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
    let mut solver = FluidSolver::new(params, state, boundary)?;
    if !(scene.settle_time.is_finite() && scene.settle_time >= 0.0) {
        return Err(SceneError::Invalid(format!(
            "settle_time must be >= 0 s, got {}",
            scene.settle_time
        )));
    }
    solver.set_velocity_damping(scene.settle_damping)?;
    let mut settling = scene.settle_time > 0.0;
    if !settling {
        solver.set_velocity_damping(0.0)?;
    }
    let mut settled_bottom_pressure = (0.0f64, 0usize);
    let mut settled_time = 0.0f64;

    let out = &options.out_dir;
    std::fs::create_dir_all(out).map_err(|e| SceneError::io(out, e))?;
    let frames_dir = out.join("frames");
    if scene.output.frames {
        std::fs::create_dir_all(&frames_dir).map_err(|e| SceneError::io(&frames_dir, e))?;
        let b = solver.boundary();
        write_vtu(
            &out.join("walls.vtu"),
            &FrameData {
                positions: b.positions(),
                velocities: None,
                densities: None,
                pressures: None,
                ids: None,
                kind: ParticleKind::Wall,
            },
        )?;
    }

    let fluid_particles = solver.state().len();
    let started = Instant::now();
    let mut metrics = CsvTable::default();
    let mut frames: Vec<(f64, PathBuf)> = Vec::new();
    let mut fronts: Vec<[f64; 2]> = Vec::new();
    let mut max_outside = 0usize;
    let mut last_dt = 0.0f32;
    let frame_interval = 1.0 / scene.output.fps;
    let mut next_frame = 0.0f64;
    loop {
        let time = solver.time();
        if time + 1e-12 >= next_frame || time >= scene.duration {
            let diag = solver.diagnostics();
            let outside = geometry.outside_count(solver.state().positions());
            max_outside = max_outside.max(outside);
            let mut row = vec![
                ("time_s", time),
                ("steps", solver.steps() as f64),
                ("dt_s", f64::from(last_dt)),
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
                    let front = geometry.front(time, solver.state().positions(), g);
                    fronts.push(front);
                    row.push(("front_t", front[0]));
                    row.push(("front_z", front[1]));
                }
                SceneKind::Hydrostatic => {
                    let p = geometry.bottom_pressure(solver.state(), rest_density, g, 0.0);
                    row.push(("bottom_pressure_pa", p));
                    let c = geometry.bottom_pressure(
                        solver.state(),
                        rest_density,
                        g,
                        geometry.support_radius,
                    );
                    row.push(("bottom_pressure_centre_pa", c));
                }
            }
            metrics.push(&row);
            if scene.output.frames {
                let name = PathBuf::from(format!("frames/frame_{:05}.vtu", frames.len()));
                let s = solver.state();
                write_vtu(
                    &out.join(&name),
                    &FrameData {
                        positions: s.positions(),
                        velocities: Some(s.velocities()),
                        densities: Some(s.densities()),
                        pressures: Some(s.pressures()),
                        ids: Some(s.ids()),
                        kind: ParticleKind::Fluid,
                    },
                )?;
                frames.push((time, name));
            }
            next_frame += frame_interval;
            let wall = started.elapsed().as_secs_f64();
            progress(&Progress {
                time,
                duration: scene.duration,
                steps: solver.steps(),
                wall_time_s: wall,
                particle_steps_per_s: fluid_particles as f64 * solver.steps() as f64
                    / wall.max(1e-9),
            });
        }
        if time >= scene.duration {
            break;
        }
        if settling && time >= scene.settle_time {
            settling = false;
            solver.set_velocity_damping(0.0)?;
        }
        last_dt = solver.step()?.dt;
        if scene.kind == SceneKind::Hydrostatic && !settling {
            // Time mean over every step after settling, weighted by the step.
            let p = geometry.bottom_pressure(solver.state(), rest_density, g, 0.0);
            settled_bottom_pressure.0 += p * f64::from(last_dt);
            settled_bottom_pressure.1 += 1;
            settled_time += f64::from(last_dt);
        }
    }
    let wall_time_s = started.elapsed().as_secs_f64();

    let diag = solver.diagnostics();
    let mut extra = BTreeMap::new();
    extra.insert("description".into(), json!(scene.description));
    extra.insert("kinetic_energy_j".into(), json!(diag.kinetic_energy));
    extra.insert("max_density_error".into(), json!(diag.max_density_error));
    extra.insert("mean_density_error".into(), json!(diag.mean_density_error));
    extra.insert("max_speed_m_s".into(), json!(diag.max_speed));
    extra.insert(
        "outside_tank_particles".into(),
        json!(geometry.outside_count(solver.state().positions())),
    );
    extra.insert("max_outside_tank_particles".into(), json!(max_outside));
    match scene.kind {
        SceneKind::DamBreak => {
            let (all, n_all) = front_rms_error(&fronts, None);
            let (ko, n_ko) = front_rms_error(&fronts, Some("KO"));
            let (mm, n_mm) = front_rms_error(&fronts, Some("MM"));
            extra.insert("front_positions".into(), json!(fronts));
            extra.insert("front_rms_error".into(), json!(all));
            extra.insert("front_rms_error_ko".into(), json!(ko));
            extra.insert("front_rms_error_mm".into(), json!(mm));
            extra.insert("front_points_compared".into(), json!([n_all, n_ko, n_mm]));
            extra.insert("column_width_m".into(), json!(geometry.column_width));
        }
        SceneKind::Hydrostatic => {
            // Time mean over the steps after the settling phase (the final snapshot too).
            let final_pressure = geometry.bottom_pressure(solver.state(), rest_density, g, 0.0);
            let measured = if settled_bottom_pressure.1 > 0 && settled_time > 0.0 {
                settled_bottom_pressure.0 / settled_time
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
        body_particles: 0,
        wall_particles: solver.boundary().len(),
        steps: solver.steps(),
        simulated_time_s: solver.time(),
        wall_time_s,
        particle_steps_per_s: fluid_particles as f64 * solver.steps() as f64
            / wall_time_s.max(1e-9),
        threads: rayon::current_num_threads(),
        metrics: extra,
    };
    metrics.write(&out.join("metrics.csv"))?;
    if scene.output.frames {
        write_pvd(&out.join("frames.pvd"), &frames)?;
    }
    write_json(&out.join("summary.json"), &summary)?;
    Ok(summary)
}

fn write_json(path: &Path, summary: &Summary) -> Result<(), SceneError> {
    let text = serde_json::to_string_pretty(summary).map_err(|e| SceneError::io(path, e))?;
    std::fs::write(path, text + "\n").map_err(|e| SceneError::io(path, e))
}
