//! Obstacles from OBJ and STL files: a box-shaped mesh makes the box obstacle's particles, an
//! open mesh and a missing file are refused by key.

use springsph_io::{load_scene, OutputError};
use springsph_scenes::{build, builtin, unit_cube};
use std::path::{Path, PathBuf};

/// A fresh folder for one test's files.
fn folder(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("springsph-mesh-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The 4 × 8 × 4 cm block of `tests/obstacles.rs` (in the scene library) as a mesh: the unit
/// cube scaled per axis and moved, `skip` triangles left out.
fn block_triangles(skip: usize) -> Vec<[[f32; 3]; 3]> {
    let cube = unit_cube();
    let place = |i: u32| {
        let v = cube.vertices()[i as usize];
        [0.03 + 0.04 * v.x, 0.08 * v.y, 0.03 + 0.04 * v.z]
    };
    cube.triangles()[skip..]
        .iter()
        .map(|t| t.map(place))
        .collect()
}

fn write_obj(path: &Path, triangles: &[[[f32; 3]; 3]]) {
    let mut text = String::from("# a block\no block\n");
    for t in triangles {
        for v in t {
            text += &format!("v {} {} {}\n", v[0], v[1], v[2]);
        }
    }
    for k in 0..triangles.len() {
        text += &format!("f {} {} {}\n", 3 * k + 1, 3 * k + 2, 3 * k + 3);
    }
    std::fs::write(path, text).unwrap();
}

fn write_stl(path: &Path, triangles: &[[[f32; 3]; 3]]) {
    let mut text = String::from("solid block\n");
    for t in triangles {
        text += "facet normal 0 0 0\nouter loop\n";
        for v in t {
            text += &format!("vertex {} {} {}\n", v[0], v[1], v[2]);
        }
        text += "endloop\nendfacet\n";
    }
    text += "endsolid block\n";
    std::fs::write(path, text).unwrap();
}

/// The `hydrostatic` scene with one obstacle given by `obstacle` (TOML), written into `dir`.
fn scene_file(dir: &Path, obstacle: &str) -> PathBuf {
    let text = format!(
        "{}\n[[obstacles]]\nname = \"block\"\n{obstacle}\n",
        builtin("hydrostatic").unwrap().to_toml().unwrap()
    );
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_box_shaped_mesh_makes_the_box_obstacle() {
    let dir = folder("box");
    let boxed = scene_file(
        &dir,
        "box = { min = [0.03, 0.0, 0.03], max = [0.07, 0.08, 0.07] }",
    );
    let reference = build(&load_scene(boxed.to_str().unwrap()).unwrap()).unwrap();
    write_obj(&dir.join("block.obj"), &block_triangles(0));
    write_stl(&dir.join("block.stl"), &block_triangles(0));
    for file in ["block.obj", "block.stl"] {
        let path = scene_file(&dir, &format!("mesh = \"{file}\""));
        let scene = load_scene(path.to_str().unwrap()).unwrap();
        assert_eq!(scene.meshes.len(), 1, "{file}");
        let sim = build(&scene).unwrap();
        assert_eq!(
            sim.fluid().state().len(),
            reference.fluid().state().len(),
            "{file}"
        );
        assert_eq!(sim.fluid().state().len(), 2000 - 128, "{file}");
        assert_eq!(
            sim.setup().obstacle_particles.len(),
            reference.setup().obstacle_particles.len(),
            "{file}"
        );
    }
    // Scaled and moved: the same block from a mesh twice as large, halved.
    let doubled: Vec<[[f32; 3]; 3]> = block_triangles(0)
        .iter()
        .map(|t| t.map(|v| v.map(|c| 2.0 * c)))
        .collect();
    write_obj(&dir.join("double.obj"), &doubled);
    let path = scene_file(&dir, "mesh = \"double.obj\"\nscale = 0.5");
    let sim = build(&load_scene(path.to_str().unwrap()).unwrap()).unwrap();
    assert_eq!(sim.fluid().state().len(), 2000 - 128);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_open_mesh_and_a_missing_file_are_refused_by_key() {
    let dir = folder("bad");
    write_obj(&dir.join("open.obj"), &block_triangles(2));
    let open = scene_file(&dir, "mesh = \"open.obj\"");
    let message = build(&load_scene(open.to_str().unwrap()).unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("`obstacles.0.mesh`")
            && message.contains("open.obj")
            && message.contains("not a closed surface"),
        "{message}"
    );
    let missing = scene_file(&dir, "mesh = \"nowhere.obj\"");
    let error = load_scene(missing.to_str().unwrap()).unwrap_err();
    let message = error.to_string();
    assert!(matches!(error, OutputError::Scene(_)), "{message}");
    assert!(
        message.contains("`obstacles.0.mesh`") && message.contains("nowhere.obj"),
        "{message}"
    );
    let both = scene_file(
        &dir,
        "mesh = \"open.obj\"\nbox = { min = [0.03, 0.0, 0.03], max = [0.07, 0.08, 0.07] }",
    );
    let scene = load_scene(both.to_str().unwrap()).unwrap();
    let message = scene.validate().unwrap_err().to_string();
    assert!(message.contains("exactly one"), "{message}");
    let _ = std::fs::remove_dir_all(&dir);
}
