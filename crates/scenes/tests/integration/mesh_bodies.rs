//! Bodies from meshes (`shape = { mesh, fill }`): a cube mesh filled solid is the box body
//! it matches, particle for particle; its shell lies on its surface; bad meshes are refused
//! naming the key and the file.

use glam::Vec3;
use springsph_scenes::{build, builtin, unit_cube, BodyShape, MeshFill, Scene, TriangleMesh};

/// The falling box with its 8 × 6 × 8 box replaced by `shape` and `mesh` (if any) loaded
/// under the name `cube.obj`.
fn falling_box_with(shape: BodyShape, mesh: Option<TriangleMesh>) -> Scene {
    let mut scene = builtin("falling-box").unwrap();
    scene.bodies[0].shape = shape;
    if let Some(mesh) = mesh {
        scene.meshes.insert("cube.obj".into(), mesh);
    }
    scene
}

fn cube_shape(fill: MeshFill) -> BodyShape {
    // A 4 cm cube from (0.08, 0.12, 0.08): l0 = 5 mm gives 8 particles a side, their centres
    // from 0.0825, as the box shape's `min = [0.0825, 0.1225, 0.0825]` with counts 8.
    BodyShape::Mesh {
        mesh: "cube.obj".into(),
        fill,
        scale: 0.04,
        translation: [0.08, 0.12, 0.08],
    }
}

#[test]
fn a_cube_mesh_filled_solid_is_the_box_body_it_matches() {
    let from_mesh = build(&falling_box_with(
        cube_shape(MeshFill::Solid),
        Some(unit_cube()),
    ))
    .unwrap();
    let from_box = build(&falling_box_with(
        BodyShape::Box {
            min: [0.0825, 0.1225, 0.0825],
            counts: [8, 8, 8],
        },
        None,
    ))
    .unwrap();
    let (a, b) = (&from_mesh.bodies()[0], &from_box.bodies()[0]);
    assert_eq!(a.state().len(), 512);
    assert_eq!(a.state().len(), b.state().len());
    for (p, q) in a.state().positions().iter().zip(b.state().positions()) {
        assert!(p.distance(*q) < 1e-6, "{p} vs {q}");
    }
    assert_eq!(a.springs().len(), b.springs().len());
    assert_eq!(from_mesh.layouts(), from_box.layouts());
    // The same water is carved round both.
    assert_eq!(
        from_mesh.fluid().state().len(),
        from_box.fluid().state().len()
    );
}

#[test]
fn a_cube_mesh_as_a_shell_is_a_sheet_on_its_surface() {
    let scene = falling_box_with(cube_shape(MeshFill::Shell), Some(unit_cube()));
    let sim = build(&scene).unwrap();
    let body = &sim.bodies()[0];
    let surface = unit_cube().transformed(0.04, Vec3::new(0.08, 0.12, 0.08));
    let l0 = scene.bodies[0].spacing;
    for p in body.state().positions() {
        assert!(surface.distance(*p) < 1e-6, "{p} is off the surface");
    }
    // Neighbours at least l0 apart and the surface covered: between one particle per (2 l0)²
    // and one per l0² of its 96 cm².
    let area = 6.0 * 0.04 * 0.04;
    let n = body.state().len() as f32;
    assert!(n > area / (4.0 * l0 * l0) && n < area / (l0 * l0), "{n}");
    // Springs by the connection radius join every particle to the sheet.
    let mut joined = vec![false; body.state().len()];
    for (&i, &j) in body.springs().first().iter().zip(body.springs().second()) {
        joined[i as usize] = true;
        joined[j as usize] = true;
    }
    assert!(joined.iter().all(|&j| j));
}

#[test]
fn open_missing_and_misplaced_meshes_are_refused_by_key() {
    let cube = unit_cube();
    let open = TriangleMesh::new(cube.vertices().to_vec(), cube.triangles()[2..].to_vec()).unwrap();
    let message = build(&falling_box_with(
        cube_shape(MeshFill::Solid),
        Some(open.clone()),
    ))
    .unwrap_err()
    .to_string();
    assert!(
        message.contains("`bodies.0.shape.mesh`")
            && message.contains("cube.obj")
            && message.contains("not a closed surface"),
        "{message}"
    );
    // Overrides keep the meshes read (they are no TOML keys).
    let scene = falling_box_with(cube_shape(MeshFill::Solid), Some(unit_cube()));
    let changed = scene.with_override("duration=0.5").unwrap();
    assert_eq!(changed.meshes, scene.meshes);
    // A shell may be open (a sheet of cloth).
    assert!(build(&falling_box_with(cube_shape(MeshFill::Shell), Some(open))).is_ok());
    let message = build(&falling_box_with(cube_shape(MeshFill::Solid), None))
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("`bodies.0.shape.mesh`") && message.contains("was not loaded"),
        "{message}"
    );
    let outside = BodyShape::Mesh {
        mesh: "cube.obj".into(),
        fill: MeshFill::Solid,
        scale: 0.04,
        translation: [0.18, 0.12, 0.08],
    };
    let message = falling_box_with(outside, Some(unit_cube()))
        .validate()
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("`bodies.0.shape`") && message.contains("inside the tank"),
        "{message}"
    );
}

#[test]
fn mesh_shapes_read_and_write_as_the_issue_writes_them() {
    let text = builtin("falling-box").unwrap().to_toml().unwrap();
    let start = text.find("[bodies.shape.box]").unwrap();
    let end = start + text[start..].find("\n\n").unwrap();
    let with = |shape: &str| text.replace(&text[start..end], shape);
    let scene = Scene::from_toml(
        &with("[bodies.shape]\nmesh = \"duck.obj\"\nfill = \"solid\""),
        "test",
    )
    .unwrap();
    assert_eq!(
        scene.bodies[0].shape,
        BodyShape::Mesh {
            mesh: "duck.obj".into(),
            fill: MeshFill::Solid,
            scale: 1.0,
            translation: [0.0; 3],
        }
    );
    // What `springsph show` prints reads back the same.
    let shown = scene.to_toml().unwrap();
    assert_eq!(Scene::from_toml(&shown, "shown").unwrap(), scene);
    for (shape, rule) in [
        ("[bodies.shape]\nmesh = \"duck.obj\"", "needs fill"),
        (
            "[bodies.shape]\nmesh = \"duck.obj\"\nfill = \"solid\"\nbox = { min = [0.0, 0.0, 0.0], counts = [2, 2, 2] }",
            "only one of",
        ),
        (
            "[bodies.shape]\nfill = \"solid\"\nbox = { min = [0.0, 0.0, 0.0], counts = [2, 2, 2] }",
            "belong to mesh",
        ),
        ("[bodies.shape]\nmesh = \"duck.obj\"\nfill = \"hollow\"", "hollow"),
    ] {
        let message = Scene::from_toml(&with(shape), "test")
            .unwrap_err()
            .to_string();
        assert!(message.contains(rule), "{shape}: {message}");
    }
}
