//! Physics validations of the fluid scenes against analytic and published data. Slow in debug:
//! run with `cargo test --release` (the README's test command does).

use springsph_scenes::{builtin, run, RunOptions};
use std::path::PathBuf;

fn temp_out(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("springsph-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn hydrostatic_bottom_pressure_matches_rho_g_h() {
    let scene = builtin("hydrostatic")
        .unwrap()
        .with_override("output.frames=false")
        .unwrap();
    let out = temp_out("hydrostatic");
    let summary = run(&scene, &RunOptions::new(&out), &mut |_| {}).unwrap();
    let m = &summary.metrics;
    let get = |k: &str| m[k].as_f64().unwrap();
    let error = get("bottom_pressure_error");
    assert!(error.abs() <= 0.03, "bottom pressure off by {error}");
    assert!(
        get("max_density_error") <= 0.01,
        "{}",
        get("max_density_error")
    );
    assert_eq!(m["max_outside_tank_particles"].as_u64(), Some(0));
    // Motion dies down from the start-up transient: the final kinetic energy is well below its
    // peak and the fastest particle is slow.
    let csv = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    let energy = column(&csv, "kinetic_energy_j");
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
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn dam_break_front_follows_the_experiments() {
    let scene = builtin("dam-break").unwrap();
    let out = temp_out("dam-break");
    let summary = run(&scene, &RunOptions::new(&out), &mut |_| {}).unwrap();
    let fronts = summary.metrics["front_positions"].as_array().unwrap();
    assert!(fronts.len() >= 20, "{} front samples", fronts.len());
    let last_t = fronts.last().unwrap()[0].as_f64().unwrap();
    assert!(last_t >= 3.0, "front sampled only to T = {last_t}");
    let rms = summary.metrics["front_rms_error"].as_f64().unwrap();
    assert!(rms <= 0.08, "front RMS error {rms}");
    assert_eq!(
        summary.metrics["max_outside_tank_particles"].as_u64(),
        Some(0)
    );
    assert!(out.join("frames.pvd").exists() && out.join("frames/frame_00000.vtu").exists());
    let _ = std::fs::remove_dir_all(&out);
}

fn membrane_run(threshold: bool) -> serde_json::Map<String, serde_json::Value> {
    // Softer than the paper's k = 30 N/m so that the default load stretches the membrane far
    // enough (about 2×) for fluid to slip through without the threshold; the rest as Fig. 2.
    let scene = builtin("membrane")
        .unwrap()
        .with_override("output.frames=false")
        .unwrap()
        .with_override("body.stiffness=5")
        .unwrap()
        .with_override(&format!("coupling.length_ratio_threshold={threshold}"))
        .unwrap();
    let out = temp_out(&format!("membrane-{threshold}"));
    let summary = run(&scene, &RunOptions::new(&out), &mut |_| {}).unwrap();
    let _ = std::fs::remove_dir_all(&out);
    let value = serde_json::to_value(&summary).unwrap();
    value.as_object().unwrap().clone()
}

#[test]
fn membrane_holds_the_fluid_only_with_the_length_ratio_threshold() {
    let with = membrane_run(true);
    let without = membrane_run(false);
    let stretch =
        |m: &serde_json::Map<String, serde_json::Value>| m["max_body_stretch"].as_f64().unwrap();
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
