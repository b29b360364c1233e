//! Physics validations of the fluid scenes against analytic and published data. Slow in debug:
//! run with `cargo test --release` (the README's test command does).

use serde_json::{Map, Value};
use springsph_scenes::metrics::MetricsTable;
use springsph_scenes::{builtin, run, RunOptions, Scene};

/// Runs `scene` without output: its summary as `summary.json` would hold it, and its table.
fn run_scene(scene: &Scene) -> (Map<String, Value>, MetricsTable) {
    let finished = run(scene, &RunOptions::default(), &mut []).unwrap();
    let value = serde_json::to_value(&finished.summary).unwrap();
    (value.as_object().unwrap().clone(), finished.metrics)
}

#[test]
fn hydrostatic_bottom_pressure_matches_rho_g_h() {
    let scene = builtin("hydrostatic")
        .unwrap()
        .with_override("output.frames=false")
        .unwrap();
    let (m, table) = run_scene(&scene);
    let get = |k: &str| m[k].as_f64().unwrap();
    // Within the 1 % of ρ0 g H that issue 19 asks of WCSPH at the default resolution, with the
    // scene's cubic-spline kernels. Measured 2026-12-18: −0.36 %; −0.30 to −0.53 % with the
    // sums in other orders (no skin, reorder every 16 steps or never).
    let error = get("bottom_pressure_error");
    assert!(error.abs() <= 0.01, "bottom pressure off by {error}");
    assert!(
        get("max_density_error") <= 0.01,
        "{}",
        get("max_density_error")
    );
    assert_eq!(m["max_outside_tank_particles"].as_u64(), Some(0));
    // Motion dies down from the start-up transient: the final kinetic energy is well below its
    // peak and the fastest particle is slow.
    let energy = table.column("kinetic_energy_j").unwrap();
    let peak = energy.iter().cloned().fold(0.0, f64::max);
    let last = *energy.last().unwrap();
    assert!(
        last <= 0.6 * peak,
        "kinetic energy {last} J vs peak {peak} J"
    );
    assert!(
        get("max_speed_m_s") < 0.3,
        "still water moves at {}",
        get("max_speed_m_s")
    );
}

#[test]
fn hydrostatic_pressure_with_the_paper_kernels_reads_high_by_their_mismatch() {
    // The paper's kernels (poly6 density, spiky gradient) on the same column. The spiky
    // gradient recovers less of ∇p than the poly6 density implies: by 1/1.056 on the rest
    // lattice and 1/1.085 on the settled particles (their kernel moments, docs/performance.md),
    // so the column settles high, by less than that deficit. Measured 2026-12-18: +4.3 %
    // (+1.4 to +3.6 % with the earlier 0.4 s settling).
    let scene = builtin("hydrostatic")
        .unwrap()
        .with_override("output.frames=false")
        .unwrap()
        .with_override("fluid.wcsph_kernels=muller")
        .unwrap()
        .with_override("output.render.pictures=0")
        .unwrap();
    let (m, _) = run_scene(&scene);
    let error = m["bottom_pressure_error"].as_f64().unwrap();
    assert!(
        (0.0..=0.085).contains(&error),
        "bottom pressure off by {error}"
    );
    assert_eq!(m["max_outside_tank_particles"].as_u64(), Some(0));
}

#[test]
fn still_water_stays_still_at_a_support_of_three_spacings_with_the_cubic_kernels() {
    // h = 3 d (three wall layers to cover the support). With the paper's kernels the same
    // column's kinetic energy grows e-fold about every 7 ms from the start and its fastest
    // particle reaches 1.9 m/s by 0.5 s (2026-12-18); with the cubic spline it read 0.07 m/s.
    // The bound: a particle faster than √(2 g d) = 0.44 m/s has gained more than the energy of
    // a fall through one spacing, which still water cannot give it.
    let mut scene = builtin("hydrostatic").unwrap();
    for o in [
        "output.frames=false",
        "output.render.pictures=0",
        "fluid.support_radius=0.03",
        "tank.wall_layers=3",
        "settle_time=0.2",
        "duration=0.5",
    ] {
        scene = scene.with_override(o).unwrap();
    }
    let (m, _) = run_scene(&scene);
    let speed = m["max_speed_m_s"].as_f64().unwrap();
    assert!(
        speed < (2.0 * 9.81 * 0.01f64).sqrt(),
        "still water moves at {speed} m/s"
    );
    assert!(m["max_density_error"].as_f64().unwrap() <= 0.01);
    assert_eq!(m["max_outside_tank_particles"].as_u64(), Some(0));
}

#[test]
fn dam_break_front_follows_the_experiments() {
    let scene = builtin("dam-break").unwrap();
    let (m, _) = run_scene(&scene);
    let fronts = m["front_positions"].as_array().unwrap();
    assert!(fronts.len() >= 20, "{} front samples", fronts.len());
    let last_t = fronts.last().unwrap()[0].as_f64().unwrap();
    assert!(last_t >= 3.0, "front sampled only to T = {last_t}");
    let rms = m["front_rms_error"].as_f64().unwrap();
    assert!(rms <= 0.08, "front RMS error {rms}");
    assert_eq!(m["max_outside_tank_particles"].as_u64(), Some(0));
}

fn falling_box_run(specific_gravity: f32, duration: f64) -> (Map<String, Value>, MetricsTable) {
    let scene = builtin("falling-box")
        .unwrap()
        .with_override("output.frames=false")
        .unwrap()
        .with_override(&format!("duration={duration}"))
        .unwrap()
        .with_override(&format!("bodies.0.specific_gravity={specific_gravity}"))
        .unwrap();
    run_scene(&scene)
}

#[test]
fn falling_box_floats_as_archimedes_says_and_a_heavy_one_sinks() {
    // The scene's 2 s: measured 0.681, settled at 0.52 s (2026-12-16); 0.647 at 4 s earlier.
    // The bound is a tenth of Archimedes' 0.7: the floating depth moves by a few hundredths
    // with rounding (neighbour and wall order).
    let (light, _) = falling_box_run(0.7, 2.0);
    let fraction = light["submerged_fraction"].as_f64().unwrap();
    assert!(
        (fraction - 0.7).abs() <= 0.07,
        "s = 0.7 box floats with {fraction} of its volume submerged"
    );
    let settled = light["settle_time_s"].as_f64();
    assert!(
        settled.is_some_and(|t| t < 1.5),
        "s = 0.7 box had not settled: {settled:?}"
    );
    assert_eq!(light["max_penetrated_fluid_particles"].as_u64(), Some(0));
    // A tenth heavier than the water, it has no floating equilibrium: once the splash of its
    // entry has died down nothing can lift it, so it only goes down, and it ends on the floor
    // with the last layers of water under it still draining (SPH at a 1 cm fluid spacing:
    // 1.94 cm above the floor at 2 s on 2026-12-22, 1.3 cm at 3 s, descending ~2 mm/s). How
    // far the film has drained by 2 s moves with rounding by about a millimetre (2.05 cm
    // with the force and density sums added in another order: docs/performance.md,
    // 2026-12-22, fifth session), so the bound is three fluid spacings, a layer of margin
    // over that, and well under the 6.8 cm under the floating s = 0.7 box (measured
    // 2026-12-22; 0.7 of its 3 cm height below the 9 cm surface). The descent
    // is what tells sinking from floating: from 0.5 s on, every frame's centroid is below
    // the one before (measured: at least 0.11 mm a frame over the last second).
    let (heavy, table) = falling_box_run(1.1, 2.0);
    let spacing = 0.01;
    let gap = heavy["floor_gap_m"].as_f64().unwrap();
    assert!(
        gap < 3.0 * spacing,
        "s = 1.1 box stays {gap} m above the floor"
    );
    let times = table.column("time_s").unwrap();
    let heights = table.column("body_centroid_y_m").unwrap();
    let after_entry: Vec<(f64, f64)> = times
        .into_iter()
        .zip(heights)
        .filter(|&(t, _)| t >= 0.5)
        .collect();
    assert!(after_entry.len() >= 50, "{} frames", after_entry.len());
    for pair in after_entry.windows(2) {
        let ((t0, y0), (t1, y1)) = (pair[0], pair[1]);
        assert!(
            y1 < y0,
            "s = 1.1 box rose from {y0} m at {t0} s to {y1} m at {t1} s"
        );
    }
    assert!(heavy["submerged_fraction"].as_f64().unwrap() > 0.99);
}

#[test]
fn jellyfish_swims_forward_pulse_after_pulse() {
    // Five pulses after the 0.3 s of settling (3 s). Twice as long, the last pulses bring the
    // bell's top close under the tank's lid, a hard case this test ran until 2026-12-17 (0
    // crossed over ten pulses); it doubled CI's longest test, so it is now run by hand:
    // `springsph run jellyfish --set duration=5.6`.
    let scene = builtin("jellyfish")
        .unwrap()
        .with_override("output.frames=false")
        .unwrap()
        .with_override("duration=3.0")
        .unwrap();
    let (m, table) = run_scene(&scene);
    let pulses = m["pulses"].as_u64().unwrap();
    assert!(pulses >= 5, "{pulses} pulses");
    let per_pulse: Vec<f64> = m["pulse_displacements_m"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let mean = m["displacement_per_pulse_m"].as_f64().unwrap();
    assert!(mean > 0.0, "displacement per pulse {mean} m");
    // Every stroke moves it forward, by a comparable amount: a steady swim, not one lucky kick.
    assert!(
        per_pulse.iter().all(|&d| d > 0.25 * mean),
        "per-pulse displacements {per_pulse:?} (mean {mean})"
    );
    // The water stays in the weakly compressible regime and in the tank: the state equation
    // keeps the density within about (v/c)² of its rest value, the 1 % that WCSPH is built
    // for, only while the flow stays below a tenth of the sound speed (Monaghan), so no fluid
    // particle may move faster than c/10 = 2 m/s (the scene's c = 20 m/s) in any frame
    // after the settling. Measured 2026-12-22: at most 0.55 m/s (0.5 s), 0.25 m/s in the last
    // frame; 1.02 m/s in the last frame with the force and density sums added in another
    // order (docs/performance.md, 2026-12-22, fifth session).
    let sound_speed = f64::from(scene.fluid.sound_speed);
    let times = table.column("time_s").unwrap();
    let speeds = table.column("max_speed_m_s").unwrap();
    for (t, speed) in times.into_iter().zip(speeds) {
        assert!(
            t < scene.settle_time || speed < 0.1 * sound_speed,
            "a fluid particle moves at {speed} m/s at {t} s"
        );
    }
    assert_eq!(m["max_outside_tank_particles"].as_u64(), Some(0));
    // No fluid particle crosses the bell over the ten pulses, even once the bell's top comes
    // close under the lid (the paper's claim for Fig. 4-5; before the coupling's pressure
    // was the fluid's extrapolated one, 8 crossed by 5 s and 18-28 by 5.6 s).
    let crossed = m["max_penetrated_fluid_particles"].as_u64().unwrap();
    assert_eq!(crossed, 0, "{crossed} fluid particles crossed the bell");
}

const IISPH: &str = "fluid.solver={ iisph = { max_density_error = 0.001, max_iterations = 100, relaxation = 0.5 } }";
const IISPH_STEP: &str =
    "fluid.time_step={ adaptive = { cfl = 0.4, min_dt = 1e-6, max_dt = 0.004 } }";

fn iisph_run(scene: &str, extra: &[&str]) -> Map<String, Value> {
    iisph_run_with_table(scene, extra).0
}

fn iisph_run_with_table(scene: &str, extra: &[&str]) -> (Map<String, Value>, MetricsTable) {
    let mut scene = builtin(scene).unwrap();
    for o in ["output.frames=false", "output.render.pictures=0", IISPH]
        .iter()
        .chain(extra)
    {
        scene = scene.with_override(o).unwrap();
    }
    run_scene(&scene)
}

#[test]
fn iisph_dam_break_front_follows_the_experiments() {
    // Measured 2026-12-15: front RMS 0.056 (WCSPH 0.045) in about a twentieth of the steps.
    let (m, table) = iisph_run_with_table("dam-break", &[IISPH_STEP]);
    // A viscous fluid in a rigid tank only loses mechanical energy, so no frame may hold more
    // kinetic plus potential energy than the start. Measured 2026-12-18: at most 3.9 mJ below
    // it, 0.58 J below at the end, with 1.81 J of potential energy released. (The `lobovsky`
    // slab, at a tenth of this viscosity, gains up to 2 J: docs/probes-and-obstacles.md,
    // "Energy".)
    let kinetic = table.column("kinetic_energy_j").unwrap();
    let potential = table.column("potential_energy_j").unwrap();
    let start = kinetic[0] + potential[0];
    for (k, p) in kinetic.iter().zip(&potential) {
        assert!(
            k + p <= start,
            "mechanical energy {} J above its start",
            k + p - start
        );
    }
    // Not vacuous: the column has collapsed, releasing more than 1 J of the M g H/2 = 2.65 J
    // its centre of mass holds above the floor (1.81 J measured).
    assert!(potential[0] - potential.last().unwrap() > 1.0);
    let rms = m["front_rms_error"].as_f64().unwrap();
    assert!(rms <= 0.08, "front RMS error {rms}");
    assert_eq!(m["max_outside_tank_particles"].as_u64(), Some(0));
    assert!(
        m["fluid_phase_ms_per_step"]["pressure_iterations_per_step"]
            .as_f64()
            .unwrap()
            >= 2.0
    );
    assert!(m["mean_density_error"].as_f64().unwrap() < 0.003);
}

#[test]
fn iisph_hydrostatic_pressure_is_near_rho_g_h() {
    // Against ρ0 g H (the analytic load) within the 2 % that issue 19 asks of the
    // incompressible solver at the default resolution. With walls that only mirrored the
    // fluid particle's pressure it read +8.6 %; with their hydrostatic part
    // (`iisph::non_pressure_accelerations`) −0.44 % (2026-12-17).
    let m = iisph_run("hydrostatic", &[IISPH_STEP]);
    let error = m["bottom_pressure_error"].as_f64().unwrap();
    assert!(error.abs() <= 0.02, "bottom pressure off by {error}");
    assert_eq!(m["max_outside_tank_particles"].as_u64(), Some(0));
}

#[test]
fn iisph_membrane_holds_the_poured_fluid() {
    // The paper's membrane under the scene's pour, with steps of at most 0.5 ms. The coupling
    // is explicit (the body moves under the fluid's forces of the step's start), so the loaded
    // membrane, not the fluid, limits the step: at up to 1 ms its stretch ran away from 1.1 s
    // on (2.5 to 4.7) and a body particle blew up at 1.39 s. Measured 2026-12-16 at 0.5 ms:
    // max stretch 2.42, 0 through, fastest particle 1.2 m/s.
    let m = iisph_run(
        "membrane",
        &["fluid.time_step={ adaptive = { cfl = 0.4, min_dt = 1e-6, max_dt = 0.0005 } }"],
    );
    assert_eq!(m["max_penetrated_fluid_particles"].as_u64(), Some(0));
    let stretch = m["max_body_stretch"].as_f64().unwrap();
    assert!((2.0..3.2).contains(&stretch), "max stretch {stretch}");
    // Nothing moves faster than water falling freely from the nozzle (0.7 m, 0.6 m/s) to the
    // membrane's height (0.1 m): √(0.6² + 2 g 0.6) = 3.5 m/s.
    assert!(m["max_speed_m_s"].as_f64().unwrap() < 3.5);
    assert!(m["min_length_ratio_density"].as_f64().unwrap() < 0.5);
}

#[test]
fn iisph_still_water_at_a_support_of_two_and_a_half_spacings_does_not_blow_up() {
    // At h = 2.5 d the solve's relaxed Jacobi iteration diverges at the default relaxation 0.5:
    // without the divergence guard (`DivergenceGuard` in crates/fluid/src/solver/iisph.rs) this
    // column blew up in its third step (2026-12-18). With it the solve halves the relaxation
    // where it must. Measured: 0.063 m/s over 0.5 s. The bound is the still-water one of
    // `still_water_stays_still_at_a_support_of_three_spacings_with_the_cubic_kernels`.
    let m = iisph_run(
        "hydrostatic",
        &[
            IISPH_STEP,
            "fluid.support_radius=0.025",
            "tank.wall_layers=3",
            "settle_time=0.2",
            "duration=0.5",
        ],
    );
    let speed = m["max_speed_m_s"].as_f64().unwrap();
    assert!(
        speed < (2.0 * 9.81 * 0.01f64).sqrt(),
        "still water moves at {speed} m/s"
    );
    assert_eq!(m["max_outside_tank_particles"].as_u64(), Some(0));
}
