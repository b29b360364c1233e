//! `output.surface`: the fluid's surface mesh around the resting `hydrostatic` column is
//! closed and encloses the fluid's volume. Slow in debug: run with `cargo test --release`.

use springsph_io::{fluid_surface, read_mesh, FolderSink, OutputFolder};
use springsph_scenes::{build, builtin, run, RunOptions};

/// The fluid's volume: each particle's lattice volume `m/ρ0` (d³).
fn fluid_volume(particles: usize, spacing: f32) -> f64 {
    particles as f64 * f64::from(spacing).powi(3)
}

#[test]
fn the_resting_column_s_surface_is_closed_and_holds_its_volume() {
    let scene = builtin("hydrostatic")
        .unwrap()
        .with_override("duration=0.3")
        .unwrap()
        .with_override("output.fps=10")
        .unwrap()
        .with_override("output.surface=true")
        .unwrap();
    let d = scene.fluid.particle_spacing;
    // The lattice as built, and the column after 0.3 s of settling, written by the run.
    let sim = build(&scene).unwrap();
    let positions = sim.fluid().state().positions();
    let built = fluid_surface(positions, d, 1000.0).unwrap().unwrap();
    let dir = std::env::temp_dir().join(format!("springsph-surface-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut files = FolderSink::new(OutputFolder::new(&dir), true);
    run(&scene, &RunOptions::default(), &mut [&mut files]).unwrap();
    let last = dir.join(OutputFolder::surface_frame(3));
    let settled = read_mesh(&last).unwrap();
    let volume = fluid_volume(positions.len(), d);
    for (name, mesh) in [("built", &built), ("settled", &settled)] {
        assert_eq!(mesh.open_edges(), 0, "{name}: not closed");
        let error = (mesh.volume() - volume).abs() / volume;
        // The bound: within 5 % of the fluid's volume.
        assert!(
            error < 0.05,
            "{name}: encloses {} m³ against the fluid's {volume} m³",
            mesh.volume()
        );
        println!(
            "{name}: {} m³ against {volume} m³ ({:.2} %)",
            mesh.volume(),
            100.0 * error
        );
    }
    assert!(fluid_surface(&[], d, 1000.0).unwrap().is_none());
    let _ = std::fs::remove_dir_all(&dir);
}
