//! `elastic-gate` against Antoci, Gallati & Sibilla 2007: the rubber gate's free end follows
//! the measured displacement within the experiment-derived targets of the issue, and no fluid
//! gets through the gate. Slow in debug: run with `--release`.

use serde_json::{Map, Value};
use springsph_scenes::metrics::measured_gate_peak;
use springsph_scenes::{builtin, run, RunOptions};

fn number(m: &Map<String, Value>, key: &str) -> f64 {
    m[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing: {m:?}"))
}

/// The built-in scene for its first `duration` seconds, without output.
fn gate(duration: f64) -> Map<String, Value> {
    let scene = builtin("elastic-gate")
        .unwrap()
        .with_override(&format!("duration={duration}"))
        .unwrap()
        .with_override("output.frames=false")
        .unwrap()
        .with_override("output.render.pictures=0")
        .unwrap();
    let finished = run(&scene, &RunOptions::default(), &mut []).unwrap();
    serde_json::to_value(&finished.summary)
        .unwrap()
        .as_object()
        .unwrap()
        .clone()
}

#[test]
fn the_gate_opens_under_the_released_water_as_the_experiment_measured() {
    // The first 0.1 s, while the water's load opens the gate: the measured points at 0.04 and
    // 0.08 s. Bounds: the targets, fractions of the measured peaks (0.0464 m,
    // 0.0171 m). The whole run's errors are in docs/elastic-gate.md (it closes too early).
    let m = gate(0.1);
    let (_, dx_peak) = measured_gate_peak("dx").unwrap();
    let (_, dy_peak) = measured_gate_peak("dy").unwrap();
    let compared = m["tip_points_compared"].as_array().unwrap();
    assert_eq!(compared[0].as_u64(), Some(2), "{m:?}");
    let dx_rms = number(&m, "tip_dx_rms_error_m");
    assert!(dx_rms <= 0.15 * dx_peak, "dx RMS error {dx_rms} m");
    let dy_rms = number(&m, "tip_dy_rms_error_m");
    assert!(dy_rms <= 0.25 * dy_peak, "dy RMS error {dy_rms} m");
    // It opens: by 0.08 s the measured gate had moved 0.034 m downstream.
    assert!(number(&m, "tip_dx_peak_m") > 0.5 * dx_peak, "{m:?}");
    // The samples every 2 ms from t = 0.
    let samples = m["gate_tip"].as_array().unwrap();
    assert_eq!(samples.len(), 51, "{} samples", samples.len());
    // Water goes under the gate, not through it.
    assert_eq!(number(&m, "gate_crossed_particles"), 0.0);
}

#[test]
fn a_material_and_a_stiffness_together_are_refused_by_key() {
    let wrong = builtin("elastic-gate")
        .unwrap()
        .with_override("bodies.0.stiffness=100")
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(
        wrong.contains("bodies.0.stiffness") && wrong.contains("material"),
        "{wrong}"
    );
    let radius = builtin("elastic-gate")
        .unwrap()
        .with_override("bodies.0.connection_radius=1.2")
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(radius.contains("bodies.0.connection_radius"), "{radius}");
}
