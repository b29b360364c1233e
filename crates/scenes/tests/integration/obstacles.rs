//! `[[obstacles]]`: a block standing in still water, and the rules for bad ones. Slow in
//! debug: run with `cargo test --release`.

use glam::Vec3;
use springsph_scenes::{build, run, Finished, RunOptions, RunSink, RunView, Scene};

use crate::common::{assert_refused, builtin_with, KeepProbes};

/// The built-in `hydrostatic` column (0.2 m deep, 0.1 m square, d = 1 cm) with a block
/// 4 × 8 × 4 cm on the floor in its middle, a gauge over it and sensors on its faces.
fn column_round_a_block() -> Scene {
    let extra = r#"
[[obstacles]]
name = "block"
box = { min = [0.03, 0.0, 0.03], max = [0.07, 0.08, 0.07] }

[[probes]]
name = "H_over"
height = { x = 0.05, z = 0.05 }

[[probes]]
name = "P_top"
pressure = { position = [0.05, 0.08, 0.05] }

[[probes]]
name = "P_side"
pressure = { position = [0.03, 0.04, 0.05] }
"#;
    builtin_with("hydrostatic", extra)
}

/// Counts, at every output frame, the fluid particles whose centres are inside the block.
struct InsideBlock {
    most: usize,
    frames: usize,
}

impl RunSink for InsideBlock {
    fn frame(
        &mut self,
        run: &RunView<'_>,
        _frame: &springsph_scenes::Frame,
    ) -> Result<(), springsph_scenes::SinkError> {
        let (lo, hi) = (Vec3::new(0.03, 0.0, 0.03), Vec3::new(0.07, 0.08, 0.07));
        let inside = run
            .sim
            .fluid()
            .state()
            .positions()
            .iter()
            .filter(|p| p.cmpgt(lo).all() && p.cmplt(hi).all())
            .count();
        self.most = self.most.max(inside);
        self.frames += 1;
        Ok(())
    }
}

#[test]
fn a_block_in_still_water_displaces_it_holds_it_out_and_feels_rho_g_depth() {
    let scene = column_round_a_block();
    let sim = build(&scene).unwrap();
    // The block takes 4 × 8 × 4 lattice cells of the 10 × 20 × 10 column, exactly.
    assert_eq!(sim.fluid().state().len(), 2000 - 128);
    // Its hollow shell of two wall layers: 4 × 8 × 4 cells, none interior (4 − 2·2 = 0 across).
    assert_eq!(sim.setup().obstacle_particles.len(), 128);
    assert_eq!(
        sim.fluid().boundary().len(),
        build(&Scene {
            obstacles: Vec::new(),
            ..scene.clone()
        })
        .unwrap()
        .fluid()
        .boundary()
        .len()
            + 128
    );
    let mut inside = InsideBlock { most: 0, frames: 0 };
    let mut keep = KeepProbes::default();
    let finished: Finished = run(
        &scene,
        &RunOptions::default(),
        &mut [&mut inside, &mut keep],
    )
    .unwrap();
    assert!(inside.frames >= 20);
    assert_eq!(inside.most, 0, "fluid particles inside the block");
    let maxima = &finished
        .summary
        .metrics
        .probes
        .as_ref()
        .unwrap()
        .probe_maxima;
    assert!(maxima.contains_key("P_top"));
    // The time means after settling, against ρ0 g (H − y), with the bounds of the probes'
    // own test on the open column (tests/probes.rs): the gauge over the block counts the
    // block as wet, so it reads the water's depth.
    let rho_g = 1000.0 * 9.81;
    let probes = keep.0.unwrap();
    let mean = |name: &str| {
        let late: Vec<f64> = probes
            .series(name)
            .unwrap()
            .into_iter()
            .filter(|s| s.0 >= 0.8)
            .map(|s| s.1)
            .collect();
        late.iter().sum::<f64>() / late.len() as f64
    };
    let over = mean("H_over");
    assert!((over - 0.2).abs() <= 0.005, "gauge over the block {over} m");
    for (name, y) in [("P_top", 0.08), ("P_side", 0.04)] {
        let p = mean(name);
        let expected = rho_g * (0.2 - y);
        assert!(
            (p - expected).abs() <= 0.05 * rho_g * 0.2,
            "{name}: {p:.1} Pa against {expected:.1} Pa"
        );
    }
}

#[test]
fn bad_obstacles_are_refused_by_key_and_rule() {
    let scene = column_round_a_block();
    assert_refused(
        &scene,
        &[
            (
                "obstacles.0.box.max=[0.01,0.08,0.07]",
                "obstacles.0.box.max",
                "must exceed",
            ),
            ("obstacles.0.friction=2", "obstacles.0.friction", "[0, 1]"),
            ("obstacles.0.name=\"\"", "obstacles.0.name", "empty"),
        ],
    );
    for (set, key, rule) in [
        (
            "obstacles.0.box={min=[-0.5,-0.5,-0.5],max=[0.5,0.5,0.5]}",
            "obstacles",
            "no room for the water",
        ),
        (
            "obstacles.0.box={min=[2,2,2],max=[3,3,3]}",
            "obstacles.0.box",
            "no wall particle inside the tank",
        ),
    ] {
        let message = build(&scene.clone().with_override(set).unwrap())
            .unwrap_err()
            .to_string();
        assert!(
            message.contains(&format!("`{key}`")) && message.contains(rule),
            "{set}: {message}"
        );
    }
}
