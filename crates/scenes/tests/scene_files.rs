//! The repository's `scenes/*.toml` are the built-in scenes, and the command handles scene
//! files and finished output folders as the README says.

use springsph_scenes::{
    builtin, builtin_names, compare, expand_variants, load_scene, run, RunOptions, SceneError,
};
use std::path::PathBuf;

fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

#[test]
fn every_builtin_scene_has_its_file_and_they_agree() {
    for name in builtin_names() {
        let path = scenes_dir().join(format!("{name}.toml"));
        let from_file = load_scene(path.to_str().unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(
            from_file,
            builtin(name).unwrap(),
            "{} differs from the built-in scene: regenerate it with `springsph show {name}`",
            path.display()
        );
    }
}

#[test]
fn a_finished_run_is_not_overwritten_without_force() {
    let dir = std::env::temp_dir().join(format!("springsph-force-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scene = builtin("hydrostatic")
        .unwrap()
        .with_override("duration=0.002")
        .unwrap()
        .with_override("settle_time=0.0")
        .unwrap();
    let mut options = RunOptions::new(&dir);
    run(&scene, &options, &mut |_| {}).unwrap();
    let again = run(&scene, &options, &mut |_| {});
    assert!(
        matches!(again, Err(SceneError::OutputExists(_))),
        "{again:?}"
    );
    options.force = true;
    run(&scene, &options, &mut |_| {}).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_tiny_run_writes_vtu_and_ply_frames_that_agree() {
    let dir = std::env::temp_dir().join(format!("springsph-ply-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scene = builtin("membrane")
        .unwrap()
        .with_override("duration=0.001")
        .unwrap()
        .with_override("output.ply=true")
        .unwrap();
    let summary = run(&scene, &RunOptions::new(&dir), &mut |_| {}).unwrap();
    for (file, count) in [
        ("frame_00000", summary.fluid_particles),
        ("frame_00001", summary.fluid_particles),
        ("body_00001", summary.body_particles),
    ] {
        let mut f = std::fs::File::open(dir.join("frames").join(format!("{file}.ply"))).unwrap();
        let ply = ply_rs_bw::parser::Parser::<ply_rs_bw::ply::DefaultElement>::new()
            .read_ply(&mut f)
            .unwrap();
        let vertices = &ply.payload["vertex"];
        assert_eq!(vertices.len(), count, "{file}");
        let vtk = vtkio::Vtk::import(dir.join("frames").join(format!("{file}.vtu"))).unwrap();
        let points: Vec<f32> = match vtk.data {
            vtkio::model::DataSet::UnstructuredGrid { mut pieces, .. } => match pieces.remove(0) {
                vtkio::model::Piece::Inline(piece) => piece.points.cast_into().unwrap(),
                _ => panic!("expected an inline piece"),
            },
            _ => panic!("expected an unstructured grid"),
        };
        let float = |v: &ply_rs_bw::ply::DefaultElement, k: &str| match v[k] {
            ply_rs_bw::ply::Property::Float(x) => x,
            ref other => panic!("{k}: {other:?}"),
        };
        for (v, p) in vertices.iter().zip(points.chunks(3)) {
            assert_eq!(
                [float(v, "x"), float(v, "y"), float(v, "z")],
                [p[0], p[1], p[2]]
            );
        }
        if file.starts_with("body") {
            assert!(float(&vertices[0], "length_ratio_density") > 0.0);
            assert!(float(&vertices[0], "stretch") >= 1.0);
            assert_eq!(vertices[0]["kind"], ply_rs_bw::ply::Property::UChar(1));
        }
    }
    // The pictures show particles: pixels other than the background.
    let sheet = image::open(dir.join("contact_sheet.png"))
        .unwrap()
        .to_rgb8();
    let background = image::Rgb([245u8, 245, 240]);
    let drawn = sheet.pixels().filter(|p| **p != background).count();
    assert!(
        drawn > 1000,
        "{drawn} drawn pixels of {}",
        sheet.width() * sheet.height()
    );
    // Plots of the metrics, in both formats.
    for stem in ["energy", "density_error", "penetration", "stretch"] {
        for ext in ["png", "svg"] {
            let path = dir.join("plots").join(format!("{stem}.{ext}"));
            assert!(path.exists(), "{} missing", path.display());
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn compare_runs_each_variant_and_puts_the_pictures_side_by_side() {
    let dir = std::env::temp_dir().join(format!("springsph-compare-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (shared, variants) = expand_variants(&[
        "coupling.length_ratio_threshold=true,false".to_string(),
        "duration=0.001".to_string(),
    ])
    .unwrap();
    let mut scene = builtin("membrane").unwrap();
    for o in &shared {
        scene = scene.with_override(o).unwrap();
    }
    let options = RunOptions::new(&dir);
    let comparison = compare(&scene, &variants, &options, &mut |_, _| {}).unwrap();
    assert_eq!(comparison.runs.len(), 2);
    let flags: Vec<_> = comparison
        .runs
        .iter()
        .map(|(_, summary, _)| summary.metrics["length_ratio_threshold"].clone())
        .collect();
    assert_eq!(flags, [serde_json::json!(true), serde_json::json!(false)]);
    let render = scene.output.render.as_ref().unwrap();
    let side = image::open(comparison.pictures.as_ref().unwrap())
        .unwrap()
        .to_rgb8();
    assert_eq!(side.width(), 2 * render.width, "two columns");
    assert!(side.height() > render.height, "labels above the pictures");
    let table = std::fs::read_to_string(&comparison.table).unwrap();
    assert!(
        table.contains("`coupling.length_ratio_threshold=false`"),
        "{table}"
    );
    assert!(
        table.contains("| max_penetrated_fluid_particles |"),
        "{table}"
    );
    assert!(dir.join("plots/penetration.svg").exists());
    // A second comparison into the same folder is refused before anything runs.
    let again = compare(&scene, &variants, &options, &mut |_, _| {});
    assert!(
        matches!(again, Err(SceneError::OutputExists(_))),
        "{again:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
