//! Long runs lose nothing: checkpoints survive a real kill, a resumed run is bit-identical to
//! an uninterrupted one, runs are deterministic, and a blow-up stops with a clear error and
//! the last good state.

use springsph::commands::run::{run_into, Target};
use springsph::CliError;
use springsph_scenes::{builtin, SceneError};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("springsph-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn springsph() -> Command {
    Command::new(env!("CARGO_BIN_EXE_springsph"))
}

/// Every file under `dir` (relative path → bytes), skipping `skip`.
fn files(dir: &Path, skip: &[&str]) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let rel = path.strip_prefix(dir).unwrap().to_path_buf();
                if !skip.iter().any(|s| rel == Path::new(s)) {
                    out.push((rel, std::fs::read(&path).unwrap()));
                }
            }
        }
    }
    out.sort();
    out
}

/// `summary.json` without the wall-clock fields, which differ between any two runs.
fn summary_without_timings(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let map = v.as_object_mut().unwrap();
    map.remove("wall_time_s");
    map.remove("particle_steps_per_s");
    map.remove("fluid_phase_ms_per_step");
    v
}

/// The membrane (fluid, body, walls, reordering) for 0.1 s with PLY frames.
const MEMBRANE_ARGS: [&str; 11] = [
    "-q",
    "run",
    "membrane",
    "--time",
    "0.1",
    "--threads",
    "2",
    "--checkpoint-every",
    "0.02",
    "--set",
    "output.ply=true",
];

/// Waits until `path` exists (or panics after a minute).
fn wait_for(path: &Path) {
    let start = Instant::now();
    while !path.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_run_killed_twice_and_resumed_is_bit_identical_to_an_uninterrupted_one() {
    let whole = temp_dir("whole");
    let status = springsph()
        .args(MEMBRANE_ARGS)
        .arg("--out")
        .arg(&whole)
        .status()
        .unwrap();
    assert!(status.success());
    assert!(
        !whole.join("checkpoint.bin").exists(),
        "a finished run drops its checkpoint"
    );

    let broken = temp_dir("killed");
    let mut child = springsph()
        .args(MEMBRANE_ARGS)
        .arg("--out")
        .arg(&broken)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for(&broken.join("checkpoint.bin"));
    // Kill it while it writes frames, pictures and the next checkpoint.
    std::thread::sleep(Duration::from_millis(150));
    child.kill().unwrap();
    child.wait().unwrap();
    // Every frame present is whole: it parses.
    for (rel, _) in files(&broken, &[]) {
        let name = rel.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue; // a temporary file the kill left; the next run removes it
        }
        if name.ends_with(".vtu") {
            vtkio::Vtk::import(broken.join(&rel))
                .unwrap_or_else(|e| panic!("{}: {e}", rel.display()));
        }
        if name.ends_with(".ply") {
            let mut f = std::fs::File::open(broken.join(&rel)).unwrap();
            ply_rs_bw::parser::Parser::<ply_rs_bw::ply::DefaultElement>::new()
                .read_ply(&mut f)
                .unwrap_or_else(|e| panic!("{}: {e}", rel.display()));
        }
    }
    // A plain run into the interrupted folder is refused and names `resume`.
    let refused = springsph()
        .args(["-q", "run", "membrane", "--out"])
        .arg(&broken)
        .output()
        .unwrap();
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("springsph resume"));

    // Resume, kill again after its next checkpoint, resume to the end.
    let before = std::fs::read(broken.join("checkpoint.bin")).unwrap();
    let mut child = springsph()
        .args(["-q", "resume"])
        .arg(&broken)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while std::fs::read(broken.join("checkpoint.bin")).ok().as_ref() == Some(&before)
        && start.elapsed() < Duration::from_secs(60)
    {
        std::thread::sleep(Duration::from_millis(10));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let status = springsph()
        .args(["-q", "resume"])
        .arg(&broken)
        .status()
        .unwrap();
    assert!(status.success());

    let skip = ["summary.json"];
    let (a, b) = (files(&whole, &skip), files(&broken, &skip));
    let names = |f: &[(PathBuf, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(
        names(&a),
        names(&b),
        "the same files, no temporary ones left"
    );
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{} differs after resuming", name.display());
    }
    assert_eq!(
        summary_without_timings(&whole),
        summary_without_timings(&broken)
    );
    let _ = std::fs::remove_dir_all(&whole);
    let _ = std::fs::remove_dir_all(&broken);
}

#[test]
fn the_same_scene_gives_bit_identical_frames_on_one_and_two_threads() {
    let scene = builtin("membrane")
        .unwrap()
        .with_override("duration=0.03")
        .unwrap();
    let mut dirs = Vec::new();
    for (k, threads) in [1, 2, 2].into_iter().enumerate() {
        let dir = temp_dir(&format!("determinism-{k}"));
        let target = Target {
            threads: Some(threads),
            ..Target::new(&dir)
        };
        run_into(&scene, &target, &mut |_| {}).unwrap();
        dirs.push(dir);
    }
    let reference = files(&dirs[0], &["summary.json"]);
    assert!(reference.len() > 5);
    for dir in &dirs[1..] {
        let other = files(dir, &["summary.json"]);
        assert_eq!(reference.len(), other.len());
        for ((name, x), (_, y)) in reference.iter().zip(&other) {
            assert!(x == y, "{} differs", name.display());
        }
    }
    for dir in dirs {
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn a_blow_up_stops_the_run_with_the_particle_and_keeps_the_last_good_state() {
    // A fixed step far above the stable one: the fluid explodes within a few steps.
    let scene = builtin("hydrostatic")
        .unwrap()
        .with_override("fluid.time_step={fixed={dt=0.004}}")
        .unwrap();
    let dir = temp_dir("blow-up");
    let result = run_into(&scene, &Target::new(&dir), &mut |_| {});
    let Err(CliError::Scene(SceneError::BlowUp {
        step, kind, what, ..
    })) = &result
    else {
        panic!("expected a blow-up, got {result:?}");
    };
    assert!(*step >= 1 && *step < 100, "step {step}");
    assert_eq!(*kind, "fluid");
    assert!(
        what.contains("m/s") || what.contains("non-finite"),
        "{what}"
    );
    let message = result.unwrap_err().to_string();
    assert!(message.contains("last_good.vtu"), "{message}");
    assert!(!dir.join("summary.json").exists());
    let vtk = vtkio::Vtk::import(dir.join("frames/last_good.vtu")).unwrap();
    let points: Vec<f32> = match vtk.data {
        vtkio::model::DataSet::UnstructuredGrid { mut pieces, .. } => match pieces.remove(0) {
            vtkio::model::Piece::Inline(piece) => piece.points.cast_into().unwrap(),
            _ => panic!("expected an inline piece"),
        },
        _ => panic!("expected an unstructured grid"),
    };
    assert!(points.iter().all(|x| x.is_finite()));
    assert!(dir.join("checkpoint.bin").exists());
    // The command says so in one line and exits non-zero.
    let _ = std::fs::remove_dir_all(&dir);
    let out = springsph()
        .args([
            "-q",
            "run",
            "hydrostatic",
            "--set",
            "fluid.time_step={fixed={dt=0.004}}",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("blew up"), "{stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
