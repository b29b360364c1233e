//! The built-in `rubber-ring` (a body from `scenes/meshes/ring.obj`): its mesh is read with the
//! scene, filled to the mesh's volume, and the ring falls into the water without fluid
//! getting into it. Slow in debug: run with `cargo test --release`.

use glam::Vec3;
use springsph_io::load_scene;
use springsph_scenes::{build, run, BodyShape, RunOptions};

#[test]
fn the_ring_is_its_mesh_filled_with_the_body_lattice() {
    let scene = load_scene("rubber-ring").unwrap();
    let BodyShape::Mesh {
        mesh, translation, ..
    } = &scene.bodies[0].shape
    else {
        panic!("rubber-ring's body is not a mesh");
    };
    let ring = &scene.meshes[mesh];
    assert_eq!(ring.open_edges(), 0);
    // Outward-facing: +1 inside the tube (at the tube's centre circle, R = 3.5 cm), 0 in the
    // hole at the axis.
    assert!((ring.winding_number(Vec3::new(0.035, 0.0, 0.0)) - 1.0).abs() < 1e-6);
    assert!(ring.winding_number(Vec3::ZERO).abs() < 1e-6);
    let sim = build(&scene).unwrap();
    let body = &sim.bodies()[0];
    let l0 = scene.bodies[0].spacing;
    // Each particle stands for a cube l0 on a side; only the cubes cut by the surface can be
    // misjudged, and those lie within √3 l0/2 of it, so the lattice's volume is the mesh's to
    // within its area times √3 l0/2 (the area of the 32 × 12 torus is under that of the
    // smooth one, 4π² R r).
    let volume = body.state().len() as f64 * f64::from(l0).powi(3);
    let area = 4.0 * std::f64::consts::PI.powi(2) * 0.035 * 0.015;
    let bound = area * 3f64.sqrt() / 2.0 * f64::from(l0);
    assert!(
        (volume - ring.volume()).abs() < bound,
        "lattice {volume} m³ against the mesh's {} m³ (bound {bound})",
        ring.volume()
    );
    // Nothing in the hole: every particle at least R − r − l0/2 from the ring's axis.
    let axis = Vec3::from_array(*translation);
    for p in body.state().positions() {
        let off_axis = Vec3::new(p.x - axis.x, 0.0, p.z - axis.z).length();
        assert!(off_axis > 0.035 - 0.015 - 0.5 * l0, "{p}");
    }
}

#[test]
fn the_ring_falls_in_and_keeps_the_water_out() {
    // 0.3 s: it reaches the water (2 cm below it) at 0.064 s and is pushed under by its fall.
    let scene = load_scene("rubber-ring")
        .unwrap()
        .with_override("duration=0.3")
        .unwrap()
        .with_override("output.frames=false")
        .unwrap()
        .with_override("output.render.pictures=0")
        .unwrap();
    let start = build(&scene).unwrap().bodies()[0].state().positions()[0].y;
    let finished = run(&scene, &RunOptions::default(), &mut []).unwrap();
    let summary = serde_json::to_value(&finished.summary).unwrap();
    let metrics = &summary;
    assert_eq!(
        metrics["max_penetrated_fluid_particles"].as_u64(),
        Some(0),
        "{metrics}"
    );
    assert_eq!(
        metrics["max_outside_tank_particles"].as_u64(),
        Some(0),
        "{metrics}"
    );
    // It is in the water and afloat, neither above it nor sunk: part of it under the free
    // surface and part above, so its centroid (the tube's centre plane) within the tube radius
    // r = 1.5 cm of that surface. The surface lies between the still 9 cm and 9 cm plus the
    // ring's whole volume over the tank's 0.04 m² (3.7 mm). (It bobs: the centroid read
    // 8.8 cm at 0.3 s and 9.2 cm at 0.4 s in the 2 s run.)
    let fraction = metrics["submerged_fraction"].as_f64().unwrap();
    assert!(
        fraction > 0.0 && fraction < 1.0,
        "submerged fraction {fraction}"
    );
    let centroid = metrics["body_centroid_y_m"].as_f64().unwrap();
    let (r, rise) = (0.015, 1.475e-4 / 0.04);
    assert!(
        centroid > 0.09 - r && centroid < 0.09 + rise + r,
        "centroid at {centroid} m (start {start})"
    );
}
