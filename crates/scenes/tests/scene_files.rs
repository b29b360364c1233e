//! The repository's `scenes/*.toml` are the built-in scenes, and the command handles scene
//! files and finished output folders as the README says.

use springsph_scenes::{builtin, builtin_names, load_scene, run, RunOptions, SceneError};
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
