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
    // Measured +2.0 % (2026-12-12), +1.4 % and +3.0 % (2026-12-15, with the neighbour lists
    // summed in two different orders): the settled column's time mean moves by about a
    // percent with rounding, so the bound leaves that margin.
    let error = get("bottom_pressure_error");
    assert!(error.abs() <= 0.04, "bottom pressure off by {error}");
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

fn membrane_run(threshold: bool, duration: f64) -> Map<String, Value> {
    // Softer than the paper's k = 30 N/m so that the default load stretches the membrane far
    // enough (about 2×) for fluid to slip through without the threshold; the rest as Fig. 2.
    let scene = builtin("membrane")
        .unwrap()
        .with_override("output.frames=false")
        .unwrap()
        .with_override("bodies.0.stiffness=5")
        .unwrap()
        .with_override(&format!("coupling.length_ratio_threshold={threshold}"))
        .unwrap()
        .with_override(&format!("duration={duration}"))
        .unwrap();
    run_scene(&scene).0
}

#[test]
fn membrane_holds_the_fluid_only_with_the_length_ratio_threshold() {
    // With the threshold: twice the default 0.8 s (a hard case: the membrane keeps sagging,
    // measured max stretch 2.58 at 1.6 s); without it, the default duration already leaks.
    let with = membrane_run(true, 1.6);
    let without = membrane_run(false, 0.8);
    let stretch = |m: &Map<String, Value>| m["max_body_stretch"].as_f64().unwrap();
    assert_eq!(
        with["max_penetrated_fluid_particles"].as_u64(),
        Some(0),
        "leak with the threshold (stretch {})",
        stretch(&with)
    );
    assert!(
        without["max_penetrated_fluid_particles"].as_u64().unwrap() > 0,
        "no leak without the threshold (stretch {})",
        stretch(&without)
    );
    // The threshold really engaged: stretched particles got lower thresholds.
    assert!(with["min_length_ratio_density"].as_f64().unwrap() < 0.9);
    assert!(stretch(&with) > 1.5 && stretch(&without) > 1.5);
}

fn falling_box_run(specific_gravity: f32, duration: f64) -> Map<String, Value> {
    let scene = builtin("falling-box")
        .unwrap()
        .with_override("output.frames=false")
        .unwrap()
        .with_override(&format!("duration={duration}"))
        .unwrap()
        .with_override(&format!("bodies.0.specific_gravity={specific_gravity}"))
        .unwrap();
    run_scene(&scene).0
}

#[test]
fn falling_box_floats_as_archimedes_says_and_a_heavy_one_sinks() {
    // Twice the default 2 s (a hard case): it floats on, settled (0.68 at 2 s, 0.67 at 4 s;
    // 0.647 at 4 s after the neighbour-order and wall-order changes of 2026-12-15: the
    // floating depth moves by a few hundredths with rounding).
    let light = falling_box_run(0.7, 4.0);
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
    // A tenth heavier than the water, it sinks to the floor and then squeezes out the last
    // layer of water under it only slowly (SPH at a 1 cm fluid spacing: measured 1.6 cm above
    // the floor at 2 s, 1.3 cm at 3 s, still descending ~2 mm/s).
    let heavy = falling_box_run(1.1, 3.0);
    let gap = heavy["floor_gap_m"].as_f64().unwrap();
    assert!(gap < 0.015, "s = 1.1 box stays {gap} m above the floor");
    assert!(heavy["submerged_fraction"].as_f64().unwrap() > 0.99);
}

#[test]
fn jellyfish_swims_forward_pulse_after_pulse() {
    // Twice the default 2.8 s (a hard case): ten pulses, the last ones with the bell's top
    // close under the tank's lid.
    let scene = builtin("jellyfish")
        .unwrap()
        .with_override("output.frames=false")
        .unwrap()
        .with_override("duration=5.6")
        .unwrap();
    let (m, table) = run_scene(&scene);
    let pulses = m["pulses"].as_u64().unwrap();
    assert!(pulses >= 10, "{pulses} pulses");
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
    // The water stays calm and in the tank.
    assert!(m["max_speed_m_s"].as_f64().unwrap() < 1.0);
    assert_eq!(m["max_outside_tank_particles"].as_u64(), Some(0));
    // Few fluid particles cross the bell while it swims: measured 1 by 1 s, 4 by 4.5 s and 8 at
    // 5 s. Once the bell presses the water against the lid (from 5 s) more are squeezed
    // through it: 18 by 5.6 s, and 28 after the neighbour-search and wall-order changes of
    // 2026-12-15 (this phase is sensitive to rounding; the swimming phase is not).
    let times = table.column("time_s").unwrap();
    let penetrated = table.column("penetrated_fluid_particles").unwrap();
    let swimming = times
        .iter()
        .zip(&penetrated)
        .filter(|(t, _)| **t <= 5.0)
        .map(|(_, p)| *p)
        .fold(0.0, f64::max);
    assert!(
        swimming <= 12.0,
        "{swimming} fluid particles crossed the bell by 5 s"
    );
    let crossed = m["max_penetrated_fluid_particles"].as_u64().unwrap();
    assert!(crossed <= 40, "{crossed} fluid particles crossed the bell");
}

const IISPH: &str = "fluid.solver={ iisph = { max_density_error = 0.001, max_iterations = 100, relaxation = 0.5 } }";
const IISPH_STEP: &str =
    "fluid.time_step={ adaptive = { cfl = 0.4, min_dt = 1e-6, max_dt = 0.004 } }";

fn iisph_run(scene: &str, extra: &[&str]) -> Map<String, Value> {
    let mut scene = builtin(scene).unwrap();
    for o in ["output.frames=false", "output.render.pictures=0", IISPH]
        .iter()
        .chain(extra)
    {
        scene = scene.with_override(o).unwrap();
    }
    run_scene(&scene).0
}

#[test]
fn iisph_dam_break_front_follows_the_experiments() {
    // Measured 2026-12-15: front RMS 0.056 (WCSPH 0.045) in about a twentieth of the steps.
    let m = iisph_run("dam-break", &[IISPH_STEP]);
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
    // Mirrored-pressure walls read high at the floor: measured +8.6 % (WCSPH +1.4 %).
    let m = iisph_run("hydrostatic", &[IISPH_STEP]);
    let error = m["bottom_pressure_error"].as_f64().unwrap();
    assert!(error.abs() <= 0.15, "bottom pressure off by {error}");
    assert_eq!(m["max_outside_tank_particles"].as_u64(), Some(0));
}

#[test]
fn iisph_membrane_holds_the_fluid() {
    // At the scene's own step (at most 1 ms): measured max stretch 2.73, 0 through. The body's
    // coupling, not the fluid, limits the step here: at up to 2 ms the membrane stretched to
    // 3.74 and at up to 4 ms to 5.3 with fluid at 7 m/s and a particle through it.
    // The speed bound caught Chebyshev extrapolation from the second iteration on (resting
    // water jittering at up to 1.2 m/s, 0.70 at the end).
    let m = iisph_run("membrane", &["bodies.0.stiffness=5"]);
    assert_eq!(m["max_penetrated_fluid_particles"].as_u64(), Some(0));
    let stretch = m["max_body_stretch"].as_f64().unwrap();
    assert!(stretch > 1.5 && stretch < 3.2, "max stretch {stretch}");
    assert!(m["max_speed_m_s"].as_f64().unwrap() < 0.5);
    assert!(m["min_length_ratio_density"].as_f64().unwrap() < 0.9);
}
