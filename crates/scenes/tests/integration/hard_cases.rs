//! Hard cases: a box dropped from ten times its default height, fluid poured onto a fixed
//! body's corner, springs a hundred times stiffer with the implicit integrator, a membrane
//! loaded to its clamp limit. None may
//! produce a non-finite value (the runner stops with `SceneError::BlowUp` if one does), leak
//! fluid into the body, lose fluid from the tank, or gain energy from nowhere. (The paper's
//! scenes at twice their default durations are in `validation.rs`.)

use springsph_scenes::{builtin, run, RunOptions, Scene, Summary};

fn with(scene: Scene, overrides: &[&str]) -> Scene {
    overrides.iter().fold(scene, |s, o| {
        s.with_override(o).unwrap_or_else(|e| panic!("{o}: {e}"))
    })
}

/// Runs `scene`; returns its summary and the largest fluid kinetic energy over its frames.
fn run_scene(scene: &Scene, name: &str) -> (Summary, f64) {
    let finished =
        run(scene, &RunOptions::default(), &mut []).unwrap_or_else(|e| panic!("{name}: {e}"));
    let max_energy = finished
        .metrics
        .column("kinetic_energy_j")
        .unwrap()
        .into_iter()
        .fold(0.0, f64::max);
    (finished.summary, max_energy)
}

/// Energy the scene can release at most: all its fluid and body mass falling the tank's
/// height (J).
fn energy_budget(scene: &Scene, summary: &Summary) -> f64 {
    let d = f64::from(scene.fluid.particle_spacing);
    let fluid_mass =
        summary.fluid_particles as f64 * f64::from(scene.fluid.rest_density) * d * d * d;
    // Every body particle as heavy as the heaviest body's (the particles are counted together).
    let body_mass = scene.bodies.iter().fold(0.0f64, |m, b| {
        let l0 = f64::from(b.spacing);
        m.max(summary.body_particles as f64 * f64::from(b.specific_gravity) * 1000.0 * l0 * l0 * l0)
    });
    let height = f64::from(scene.tank.max[1] - scene.tank.min[1]);
    (fluid_mass + body_mass) * 9.81 * height
}

/// No fluid inside the body or outside the tank, and no energy from nowhere.
fn assert_sound(scene: &Scene, summary: &Summary, max_energy: f64) {
    assert_eq!(metric(summary, "max_penetrated_fluid_particles"), 0.0);
    assert_eq!(metric(summary, "max_outside_tank_particles"), 0.0);
    let budget = energy_budget(scene, summary);
    assert!(
        max_energy < budget,
        "fluid kinetic energy {max_energy} J, budget {budget} J"
    );
}

fn metric(summary: &Summary, key: &str) -> f64 {
    summary
        .metrics
        .number(key)
        .unwrap_or_else(|| panic!("{key}: {:?}", summary.metrics.to_json().get(key)))
}

#[test]
fn a_box_dropped_from_ten_times_its_height_splashes_without_leaking() {
    // Default: the box's lowest particles 32.5 mm above the water; here 325 mm, in a tank
    // tall enough (it hits the water at about 2.5 m/s).
    let scene = with(
        builtin("falling-box").unwrap(),
        &[
            "output.frames=false",
            "tank.max=[0.2,0.5,0.2]",
            "bodies.0.shape.box.min=[0.0825,0.415,0.0825]",
            "duration=0.6",
        ],
    );
    let (summary, max_energy) = run_scene(&scene, "drop");
    assert_sound(&scene, &summary, max_energy);
    // It reached the water and is floating or sinking in it, not stuck above.
    assert!(metric(&summary, "body_centroid_y_m") < 0.15);
}

#[test]
fn fluid_poured_onto_a_fixed_bodys_corner_flows_round_it() {
    // A fixed elastic box (every particle held) with a water column above its corner.
    let scene = with(
        builtin("falling-box").unwrap(),
        &[
            "output.frames=false",
            "bodies.0.fixed=\"all\"",
            "bodies.0.shape.box.min=[0.05,0.03,0.05]",
            "water.min=[0.06,0.09,0.06]",
            "water.max=[0.12,0.19,0.12]",
            "duration=0.5",
        ],
    );
    let (summary, max_energy) = run_scene(&scene, "pour");
    assert_sound(&scene, &summary, max_energy);
    // Held fast: the body's springs never stretched.
    assert!(metric(&summary, "max_body_stretch") < 1.0 + 1e-6);
}

#[test]
fn springs_a_hundred_times_stiffer_stay_stable_with_the_implicit_integrator() {
    let scene = with(
        builtin("falling-box").unwrap(),
        &[
            "output.frames=false",
            "bodies.0.stiffness=1000",
            "bodies.0.integrator=\"implicit\"",
            "duration=0.5",
        ],
    );
    let (summary, max_energy) = run_scene(&scene, "stiff");
    assert_sound(&scene, &summary, max_energy);
    // Stiff: the box hardly deforms on impact.
    let stretch = metric(&summary, "max_body_stretch");
    assert!(stretch < 1.05, "max stretch {stretch}");
}

#[test]
fn a_membrane_loaded_to_its_clamp_limit_still_holds_the_fluid() {
    // The membrane's first water column only (0.13 m, no pouring), which takes the stretched
    // particles' L_dens to about 0.57, with the clamp raised to 0.7: their thresholds sit on
    // the clamp.
    let mut scene = with(
        builtin("membrane").unwrap(),
        &[
            "output.frames=false",
            "output.render.pictures=0",
            "water.max=[0.1,0.25,0.1]",
            "duration=0.8",
            "coupling.min_length_ratio_density=0.7",
        ],
    );
    scene.emitters.clear();
    let (summary, max_energy) = run_scene(&scene, "clamp");
    assert_eq!(
        metric(&summary, "min_length_ratio_density"),
        0.7f32 as f64,
        "clamp reached"
    );
    assert_sound(&scene, &summary, max_energy);
}
