//! Several bodies in one scene, the scene's gravity on them, and the scene file's body tables.

use springsph_scenes::{builtin, run, BodyShape, RunOptions, Scene};

/// `falling-box` for `duration` seconds with a second box like the first, 6 cm to its side.
fn two_boxes(duration: f64) -> Scene {
    let mut scene = builtin("falling-box")
        .unwrap()
        .with_override(&format!("duration={duration}"))
        .unwrap();
    let mut second = scene.bodies[0].clone();
    if let BodyShape::Box { min, .. } = &mut second.shape {
        min[0] += 0.06;
    }
    scene.bodies[0].shape = match scene.bodies[0].shape.clone() {
        BodyShape::Box { mut min, counts } => {
            min[0] -= 0.03;
            BodyShape::Box { min, counts }
        }
        other => other,
    };
    scene.bodies.push(second);
    scene
}

#[test]
fn two_boxes_fall_side_by_side_and_both_reach_the_water() {
    let scene = two_boxes(0.3);
    let finished = run(&scene, &RunOptions::default(), &mut []).unwrap();
    let body = finished.summary.metrics.body.as_ref().unwrap();
    assert_eq!(body.bodies, 2);
    assert_eq!(finished.summary.body_particles, 2 * 8 * 6 * 8);
    assert_eq!(body.max_penetrated_fluid_particles, 0);
    // Both fell from 3 cm above the 9 cm deep water into it: each centroid is below its start
    // (0.1375 m) by more than the free fall to the surface (3 cm).
    for column in ["body_centroid_y_m", "body_1_centroid_y_m"] {
        let y = finished.metrics.column(column).unwrap();
        assert!(y[0] > 0.13, "{column} starts at {}", y[0]);
        let last = *y.last().unwrap();
        assert!(last < y[0] - 0.03, "{column}: {} -> {last}", y[0]);
    }
}

#[test]
fn bodies_feel_the_scenes_gravity() {
    // Without gravity the box hangs where it starts (no fluid within reach in 0.02 s); with
    // gravity g it falls ½ g t², less the implicit Euler's first-order lag g Δt t / 2 with
    // Δt ≤ the scene's max_dt of 1 ms (the bound allows twice that).
    let drop = |gravity: f32| {
        let scene = builtin("falling-box")
            .unwrap()
            .with_override(&format!("fluid.gravity=[0.0, {gravity}, 0.0]"))
            .unwrap()
            .with_override("duration=0.02")
            .unwrap();
        let table = run(&scene, &RunOptions::default(), &mut [])
            .unwrap()
            .metrics;
        let y = table.column("body_centroid_y_m").unwrap();
        let t = *table.column("time_s").unwrap().last().unwrap();
        (y[0] - y.last().unwrap(), t)
    };
    assert!(drop(0.0).0.abs() < 1e-6);
    for g in [9.81f64, 19.62] {
        let (fall, t) = drop(-g as f32);
        let expected = 0.5 * g * t * t;
        assert!(
            (fall - expected).abs() <= g * 1e-3 * t,
            "g = {g}: fell {fall} m in {t} s, ½ g t² = {expected}"
        );
    }
}

#[test]
fn a_body_table_of_the_old_format_says_how_to_write_it_now() {
    let text = builtin("membrane").unwrap().to_toml().unwrap();
    let old = text
        .replace("[[bodies]]", "[body]")
        .replace("[bodies.", "[body.");
    let message = Scene::from_toml(&old, "old.toml").unwrap_err().to_string();
    assert!(
        message.contains("old.toml") && message.contains("[[bodies]]"),
        "{message}"
    );
    // Bodies are addressed by index in overrides.
    let scene = builtin("membrane")
        .unwrap()
        .with_override("bodies.0.stiffness=5")
        .unwrap();
    assert_eq!(scene.bodies[0].stiffness, 5.0);
    let wrong = builtin("membrane")
        .unwrap()
        .with_override("bodies.1.stiffness=5")
        .unwrap_err()
        .to_string();
    assert!(wrong.contains("bodies.1.stiffness"), "{wrong}");
}

/// `body-pile` for 0.4 s (the boxes have sunk and piled up on the floor by 0.3 s), frames off.
fn pile(contact: bool) -> springsph_scenes::Summary {
    let scene = builtin("body-pile")
        .unwrap()
        .with_override("duration=0.4")
        .unwrap()
        .with_override(&format!("coupling.body_contact={contact}"))
        .unwrap();
    run(&scene, &RunOptions::default(), &mut [])
        .unwrap()
        .summary
}

#[test]
fn piled_boxes_keep_apart_with_contact_and_pass_into_each_other_without() {
    // The contact stops particles closing at up to half the sound speed before they come
    // within half their spacing (crates/coupling/src/contact.rs); the boxes land at well
    // under 1 m/s. The bound, 0.4 l0, leaves room for the frames' sampling.
    let with = pile(true);
    let body = with.metrics.body.as_ref().unwrap();
    assert_eq!(body.bodies, 3);
    let l0 = body.body_spacing_m;
    assert!(
        body.min_contact_distance_m >= 0.4 * l0,
        "with contact two boxes came within {} m (l0 = {l0} m)",
        body.min_contact_distance_m
    );
    assert_eq!(body.max_penetrated_fluid_particles, 0);
    // Without contact nothing keeps one box's particles from another's: they interpenetrate.
    let without = pile(false);
    let body = without.metrics.body.as_ref().unwrap();
    assert!(
        body.min_contact_distance_m < 0.2 * l0,
        "without contact the boxes still kept {} m apart",
        body.min_contact_distance_m
    );
}
