//! The repository's `scenes/*.toml` are the built-in scenes, and the command handles scene
//! files and finished output folders as the README says.

use springsph::commands::compare::compare;
use springsph::commands::run::{run_into, Target};
use springsph::CliError;
use springsph_io::{load_scene, OutputError};
use springsph_scenes::{builtin, builtin_names, expand_variants, Scene};
use std::path::PathBuf;

/// The one piece of a `.vtu` file the run wrote.
fn vtu_piece(path: &std::path::Path) -> vtkio::model::UnstructuredGridPiece {
    match vtkio::Vtk::import(path).unwrap().data {
        vtkio::model::DataSet::UnstructuredGrid { mut pieces, .. } => match pieces.remove(0) {
            vtkio::model::Piece::Inline(piece) => *piece,
            _ => panic!("expected an inline piece"),
        },
        _ => panic!("expected an unstructured grid"),
    }
}

fn scenes_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes")
}

#[test]
fn every_scene_file_is_a_builtin_and_shows_as_it_loads() {
    let mut files: Vec<String> = std::fs::read_dir(scenes_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .map(|n| n.trim_end_matches(".toml").to_string())
        .collect();
    files.sort();
    assert_eq!(
        files,
        builtin_names(),
        "scenes/*.toml and the built-in scenes"
    );
    for name in builtin_names() {
        let path = scenes_dir().join(format!("{name}.toml"));
        let from_file = load_scene(path.to_str().unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let scene = load_scene(name).unwrap();
        assert_eq!(from_file, scene, "{name}");
        // `springsph show` prints every key; what it prints loads as the same scene.
        let shown = scene.to_toml().unwrap();
        // (The meshes are no TOML keys: the scene names their files.)
        let without_meshes = Scene {
            meshes: Default::default(),
            ..scene
        };
        assert_eq!(
            Scene::from_toml(&shown, name).unwrap(),
            without_meshes,
            "{name}"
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
    let mut target = Target::new(&dir);
    run_into(&scene, &target, &mut |_| {}).unwrap();
    let again = run_into(&scene, &target, &mut |_| {});
    let Err(e) = again else {
        panic!("a second run into a finished folder was not refused");
    };
    assert!(
        e.to_string().contains("holds a finished run"),
        "the library says what is wrong: {e}"
    );
    assert!(
        e.line().contains("--force"),
        "the command says the flag: {}",
        e.line()
    );
    target.replace = true;
    run_into(&scene, &target, &mut |_| {}).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_tiny_run_writes_vtu_and_ply_frames_that_agree() {
    let dir = std::env::temp_dir().join(format!("springsph-ply-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut scene = builtin("membrane")
        .unwrap()
        .with_override("duration=0.001")
        .unwrap()
        .with_override("output.ply=true")
        .unwrap();
    // Without its nozzle, so that every frame holds the summary's particle count.
    scene.emitters.clear();
    let summary = run_into(&scene, &Target::new(&dir), &mut |_| {}).unwrap();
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
        let points: Vec<f32> = vtu_piece(&dir.join("frames").join(format!("{file}.vtu")))
            .points
            .cast_into()
            .unwrap();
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
    let options = Target::new(&dir);
    let comparison = compare(&scene, &variants, &options, &mut |_, _| {}).unwrap();
    assert_eq!(comparison.runs.len(), 2);
    let flags: Vec<_> = comparison
        .runs
        .iter()
        .map(|(_, summary, _)| {
            summary
                .metrics
                .body
                .as_ref()
                .map(|b| b.length_ratio_threshold)
        })
        .collect();
    assert_eq!(flags, [Some(true), Some(false)]);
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
        matches!(
            again,
            Err(CliError::Output(OutputError::FinishedRunExists(_)))
        ),
        "{again:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_last_frame_holds_every_fluid_particle_at_the_front_the_summary_reports() {
    let dir = std::env::temp_dir().join(format!("springsph-front-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let scene = builtin("dam-break")
        .unwrap()
        .with_override("duration=0.05")
        .unwrap()
        .with_override("output.render.pictures=0")
        .unwrap();
    let summary = run_into(&scene, &Target::new(&dir), &mut |_| {}).unwrap();
    assert!(dir.join("frames.pvd").exists());
    let Some(springsph_scenes::metrics::KindReport::DamBreak(report)) = &summary.metrics.kind
    else {
        panic!("a dam-break reports its front");
    };
    let last = report.front_positions.len() - 1;
    let piece = vtu_piece(&dir.join(format!("frames/frame_{last:05}.vtu")));
    assert_eq!(piece.num_points(), summary.fluid_particles);
    let names: Vec<&str> = piece.data.point.iter().map(|a| a.name()).collect();
    for wanted in ["kind", "velocity", "density", "pressure", "id"] {
        assert!(names.contains(&wanted), "{wanted} missing from {names:?}");
    }
    let xs: Vec<f32> = piece.points.cast_into::<f32>().unwrap();
    let max_x = xs.chunks(3).map(|p| p[0]).fold(f32::MIN, f32::max);
    let z = (f64::from(max_x) + 0.5 * f64::from(scene.fluid.particle_spacing))
        / f64::from(report.column_width_m);
    let reported = report.front_positions[last][1];
    assert!(
        (z - reported).abs() < 1e-6,
        "frame front {z} vs summary {reported}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
