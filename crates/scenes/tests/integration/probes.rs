//! The `[[probes]]` on still water, against ρ0 g (H − y) and the column's depth, and on a dry
//! floor. Slow in debug: run with `cargo test --release`.

use springsph_scenes::metrics::{ProbeKind, ProbeMetrics};
use springsph_scenes::{run, Finished, RunOptions, Scene};

use crate::common::{assert_refused, builtin_with, KeepProbes};

/// The built-in `hydrostatic` column (0.2 m deep, d = 1 cm, 1.4 s with 0.6 s of settling) with
/// gauges and sensors, without frames.
fn column_with_probes() -> Scene {
    let probes = r#"
[[probes]]
name = "H_centre"
height = { x = 0.05, z = 0.05 }

[[probes]]
name = "H_wall"
height = { x = 0.0, z = 0.05 }

[[probes]]
name = "P_wall_05"
pressure = { position = [0.0, 0.05, 0.05] }

[[probes]]
name = "P_wall_10"
pressure = { position = [0.0, 0.10, 0.05] }

[[probes]]
name = "P_wall_15"
pressure = { position = [0.0, 0.15, 0.05] }

[[probes]]
name = "P_centre_10"
pressure = { position = [0.05, 0.10, 0.05] }

[[probes]]
name = "P_floor"
pressure = { position = [0.05, 0.0, 0.05] }

[[probes]]
name = "P_air"
pressure = { position = [0.05, 0.27, 0.05] }
"#;
    builtin_with("hydrostatic", probes)
}

#[test]
fn probes_on_a_resting_column_read_its_depth_and_rho_g_h_minus_y() {
    let scene = column_with_probes();
    let (finished, probes) = run_probes(&scene);
    let metrics = &finished.summary.metrics;
    let depth = 0.2;
    let rho_g = 1000.0 * 9.81;
    let d = 0.01;
    // The settled part: after the settling phase (0.6 s) and the transient it leaves.
    let settled_mean = |name: &str| {
        let series = probes.series(name).unwrap();
        let late: Vec<f64> = series
            .iter()
            .filter(|(t, _)| *t >= 0.8)
            .map(|s| s.1)
            .collect();
        assert!(late.len() >= 550, "{name}: {} samples", late.len());
        late.iter().sum::<f64>() / late.len() as f64
    };
    // 1000 samples per simulated second over 1.4 s, the first at t = 0.
    assert!((1400..=1402).contains(&metrics.probes.as_ref().unwrap().probe_samples));
    // The free surface of a particle column is defined to within its top particles' extent:
    // their centres sit half a spacing below it.
    let centre = settled_mean("H_centre");
    assert!((centre - depth).abs() <= 0.5 * d, "centre gauge {centre} m");
    // On the wall's face too: the share of the open space divides the wall out.
    let wall = settled_mean("H_wall");
    assert!((wall - depth).abs() <= 0.5 * d, "wall gauge {wall} m");
    // Pressures. The bound: the solver's own pressure error where the sensors sit, plus 1 %
    // for the sensor (a kernel average of a linear profile is unbiased; what is left is its
    // sampling of the particles' acoustic noise). The hydrostatic validation bounds the error
    // by 1 % at the floor in the column's middle, but a wall sensor reads the first particle
    // layers along the wall, whose own pressures spread from −2.5 % to +3.9 % of ρ0 g H about
    // ρ0 g (H − y) (the particles themselves, not a sensor: docs/performance.md, "Kernels",
    // "Near the walls"): 4 % for the solver, 5 % in all.
    let bound = 0.05 * rho_g * depth;
    for (name, y) in [
        ("P_wall_05", 0.05),
        ("P_wall_10", 0.10),
        ("P_wall_15", 0.15),
        ("P_centre_10", 0.10),
        ("P_floor", 0.0),
    ] {
        let p = settled_mean(name);
        let expected = rho_g * (depth - y);
        assert!(
            (p - expected).abs() <= bound,
            "{name}: {p:.1} Pa against {expected:.1} Pa"
        );
    }
    // The floor sensor agrees with the floor's own pressure metric (the bottom layer's mean,
    // extrapolated to the floor). The sensor averages particles up to one support radius
    // h = 2d above the floor without extrapolating, so the two may differ by the hydrostatic
    // change across that support, ρ0 g h.
    let floor_metric = metrics.number("bottom_pressure_pa").unwrap();
    let floor = settled_mean("P_floor");
    assert!(
        (floor - floor_metric).abs() <= rho_g * 2.0 * d,
        "floor sensor {floor:.1} Pa, floor metric {floor_metric:.1} Pa"
    );
    // Above the water the sensor is dry.
    assert!(probes.series("P_air").unwrap().iter().all(|s| s.1 == 0.0));
}

/// Runs `scene` without output: what it returns and its probe samples.
fn run_probes(scene: &Scene) -> (Finished, ProbeMetrics) {
    let mut keep = KeepProbes::default();
    let finished = run(scene, &RunOptions::default(), &mut [&mut keep]).unwrap();
    (finished, keep.0.unwrap())
}

#[test]
fn probes_on_a_dry_floor_read_zero_and_bad_probes_are_refused() {
    let scene = builtin_with(
        "dam-break",
        r#"
[[probes]]
name = "H_dry"
height = { x = 0.5, z = 0.02 }

[[probes]]
name = "P_dry"
pressure = { position = [0.584, 0.01, 0.02] }
"#,
    );
    let tank_max_x = scene.tank.max[0];
    let scene = scene
        .with_override("duration=0.01")
        .unwrap()
        .with_override(&format!(
            "probes.1.pressure.position=[{tank_max_x},0.01,0.02]"
        ))
        .unwrap();
    let (_, probes) = run_probes(&scene);
    let kinds: Vec<ProbeKind> = probes.probes().map(|p| p.1).collect();
    assert!(matches!(kinds[0], ProbeKind::Height { .. }));
    for name in ["H_dry", "P_dry"] {
        let series = probes.series(name).unwrap();
        assert!(series.len() >= 10, "{name}");
        assert!(series.iter().all(|s| s.1 == 0.0), "{name}: {series:?}");
    }
    assert_refused(
        &scene,
        &[
            (
                "probes.1.pressure.position=[9,0.01,0.02]",
                "probes.1.pressure.position",
                "inside the tank",
            ),
            ("probes.0.height.x=-1", "probes.0.height", "inside the tank"),
            ("probes.1.name=\"H_dry\"", "probes.1.name", "differ"),
            ("probes.1.name=\"a,b\"", "probes.1.name", "letters"),
            ("output.probe_rate=0", "output.probe_rate", "> 0"),
        ],
    );
    let mut both = scene.clone();
    both.probes[0].pressure = both.probes[1].pressure;
    let message = both.validate().unwrap_err().to_string();
    assert!(message.contains("`probes.0`") && message.contains("exactly one"));
}
