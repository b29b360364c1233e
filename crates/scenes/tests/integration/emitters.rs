//! Poured fluid: an emitter adds its layers on time, deterministically, and a run resumed from
//! a checkpoint taken while it pours continues bit for bit.

use springsph_scenes::{
    builtin, resume, run, EmitterSettings, RunOptions, RunSink, RunState, Scene, SinkError,
};

/// `hydrostatic` (0.1 m x 0.1 m, water 0.2 m deep, d = 1 cm) without its settling phase, and
/// a nozzle of radius 1.5 cm 7 cm above the water pouring down at 1 m/s from 0.05 to 0.15 s.
fn poured() -> Scene {
    let mut scene = builtin("hydrostatic")
        .unwrap()
        .with_override("settle_time=0")
        .unwrap()
        .with_override("duration=0.2")
        .unwrap()
        .with_override("output.render.pictures=0")
        .unwrap();
    scene.emitters.push(EmitterSettings {
        position: [0.05, 0.27, 0.05],
        direction: [0.0, -1.0, 0.0],
        speed: 1.0,
        radius: 0.015,
        start: 0.05,
        stop: 0.15,
    });
    scene
}

#[test]
fn a_nozzle_adds_its_layers_and_the_fluid_stays_in_the_tank() {
    let scene = poured();
    scene.validate().unwrap();
    let finished = run(&scene, &RunOptions::default(), &mut []).unwrap();
    // 2,000 particles of still water, then ten layers (one per 1 cm of travel at 1 m/s over
    // 0.1 s) of the 9 lattice points within 1.5 cm of the nozzle's centre.
    assert_eq!(finished.summary.fluid_particles, 2000 + 10 * 9);
    let counts = finished.metrics.column("time_s").unwrap();
    assert!(counts.len() > 3);
    assert_eq!(finished.summary.metrics.fluid.max_outside_tank_particles, 0);
    // The jet's momentum went into the water: it moves, but far below the sound speed.
    let speed = finished.summary.metrics.fluid.max_speed_m_s;
    assert!(speed > 0.1 && speed < 5.0, "fastest particle {speed} m/s");
    // A nozzle outside the tank is refused, naming its key.
    let mut bad = poured();
    bad.emitters[0].position = [0.05, 0.5, 0.05];
    let message = bad.validate().unwrap_err().to_string();
    assert!(message.contains("emitters.0.position"), "{message}");
}

/// Keeps the first checkpoint it is handed.
struct FirstCheckpoint(Option<RunState>);

impl RunSink for FirstCheckpoint {
    fn checkpoint(&mut self, state: &RunState) -> Result<(), SinkError> {
        if self.0.is_none() {
            self.0 = Some(state.clone());
        }
        Ok(())
    }
}

#[test]
fn a_run_resumed_while_pouring_matches_one_never_interrupted() {
    let scene = poured();
    let options = RunOptions {
        threads: Some(2),
        checkpoint_every: Some(0.1),
    };
    let mut first = FirstCheckpoint(None);
    let whole = run(&scene, &options, &mut [&mut first]).unwrap();
    let state = first.0.expect("a checkpoint at 0.1 s, mid-pour");
    let resumed = resume(state, None, &mut []).unwrap();
    assert_eq!(
        resumed.summary.fluid_particles,
        whole.summary.fluid_particles
    );
    assert_eq!(resumed.summary.steps, whole.summary.steps);
    assert_eq!(resumed.summary.metrics, whole.summary.metrics);
    assert_eq!(resumed.metrics, whole.metrics);
}
