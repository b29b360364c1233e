//! The paper's Fig. 2 at its own parameters (s = 1.1, k = 30 N/m, d = 10 N s/m, h_spr = 2.1 l0):
//! water poured on the membrane stays on it only with the length-ratio threshold, and the
//! threshold does not load the membrane by itself. Slow in debug: run with `--release`.

use serde_json::{Map, Value};
use springsph_scenes::{builtin, run, RunOptions, Scene};

fn summary(scene: &Scene) -> Map<String, Value> {
    let finished = run(scene, &RunOptions::default(), &mut []).unwrap();
    let value = serde_json::to_value(&finished.summary).unwrap();
    value.as_object().unwrap().clone()
}

/// The built-in `membrane` without output, with only the coupling's switch changed, run for
/// `duration` seconds.
fn poured(threshold: bool, duration: f64) -> Map<String, Value> {
    let scene = builtin("membrane")
        .unwrap()
        .with_override("output.frames=false")
        .unwrap()
        .with_override("output.render.pictures=0")
        .unwrap()
        .with_override(&format!("coupling.length_ratio_threshold={threshold}"))
        .unwrap()
        .with_override(&format!("duration={duration}"))
        .unwrap();
    summary(&scene)
}

fn number(m: &Map<String, Value>, key: &str) -> f64 {
    m[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing: {m:?}"))
}

#[test]
fn poured_water_stays_on_the_membrane_only_with_the_length_ratio_threshold() {
    // With the threshold the whole pour (1.4 s); without it, the same load to 0.8 s, by when
    // the water has long been pouring through (first particles at 0.4 s).
    let with = poured(true, 1.4);
    let without = poured(false, 0.8);
    // The scene's load stretches the membrane past twice its rest length (the gaps between
    // its particles then reach the fluid's spacing): measured 2.39 (2026-12-16).
    let stretch = number(&with, "max_body_stretch");
    assert!(stretch >= 2.0, "max stretch {stretch} with the threshold");
    assert_eq!(
        with["max_penetrated_fluid_particles"].as_u64(),
        Some(0),
        "fluid through the membrane with the threshold (stretch {stretch})"
    );
    // The threshold engaged: a particle whose springs average a stretch of 1.26 (well short of
    // the 2 above) already has L_dens = 1/1.26³ = 0.5.
    assert!(number(&with, "min_length_ratio_density") < 0.5);
    // Without it the water pours through: a clear leak, not a count that flips with rounding
    // (measured 636 by 1.4 s, 466 by 0.8 s, 2026-12-17; the bound is the issue's).
    let leaked = number(&without, "max_penetrated_fluid_particles");
    assert!(
        leaked >= 50.0,
        "only {leaked} fluid particles leaked without the threshold"
    );
}

/// The built-in `membrane` with its first water column only (0.13 m, no pouring), run until
/// the water rests on the membrane; `edit` changes the body's fixed set or the coupling.
fn resting(edit: &str) -> Map<String, Value> {
    let mut scene = builtin("membrane").unwrap();
    scene.emitters.clear();
    for o in [
        "output.frames=false",
        "output.render.pictures=0",
        "water.max=[0.1, 0.25, 0.1]",
        "duration=1.2",
        edit,
    ] {
        scene = scene.with_override(o).unwrap();
    }
    summary(&scene)
}

#[test]
fn the_threshold_does_not_load_the_membrane() {
    let with = resting("coupling.length_ratio_threshold=true");
    let without = resting("coupling.length_ratio_threshold=false");
    // The same sheet held rigid: the load that this tank's discretisation puts on a bottom
    // sheet. SPH's side walls carry a share of the water next to them through their
    // extrapolated ghost pressure (Adami et al. 2012), which grows with depth along the wall:
    // measured 5.1 % here, the same for a rigid and an elastic sheet. Without that share the
    // water's weight rests on the sheet.
    let rigid = resting("bodies.0.fixed=all");
    let ratio = |m: &Map<String, Value>| number(m, "membrane_load_ratio");
    let wall_share = 1.0 - ratio(&rigid);
    // A fluid particle meets the wall's ghosts with at most half its kernel, and only the
    // water within a support radius (2 cm) of the side walls does: 64 % of it in this
    // 0.1 m x 0.1 m tank, so the walls carry at most 32 % and never pull it down.
    assert!(
        (0.0..0.32).contains(&wall_share),
        "the side walls carry {wall_share} of the water's weight"
    );
    // Water at rest presses on what holds it with its weight: with and without the threshold
    // the membrane carries what the rigid sheet carries, within 3 % of the weight.
    for (name, m) in [("with", &with), ("without", &without)] {
        assert!(
            (ratio(m) - ratio(&rigid)).abs() <= 0.03,
            "{name} the threshold the membrane carries {} of the weight, a rigid sheet {}",
            ratio(m),
            ratio(&rigid)
        );
        assert_eq!(m["max_penetrated_fluid_particles"].as_u64(), Some(0));
    }
    // And the same load stretches it as much with the threshold as without, within 10 %.
    let late = |m: &Map<String, Value>| number(m, "membrane_late_max_stretch");
    let (a, b) = (late(&with), late(&without));
    assert!(
        (a - b).abs() <= 0.1 * b,
        "resting load stretches the membrane to {a} with the threshold, {b} without"
    );
    // The comparison is of a loaded membrane: its springs stretched by at least a fifth of
    // the way to the 2 at which its gaps reach the fluid's spacing.
    assert!(a > 1.2, "the water hardly stretched the membrane: {a}");
}
