//! What the probe, obstacle and Lobovsky tests share: a built-in scene with TOML added, and a
//! sink that keeps the probes' samples.

use springsph_scenes::metrics::ProbeMetrics;
use springsph_scenes::{builtin_text, RunSink, RunView, Scene, SinkError, Summary};

/// The built-in scene `name` with `extra` TOML (probes, obstacles) appended, without frames or
/// pictures.
pub fn builtin_with(name: &str, extra: &str) -> Scene {
    let text = format!("{}{extra}", builtin_text(name).unwrap());
    let scene = Scene::from_toml(&text, "test")
        .unwrap()
        .with_override("output.frames=false")
        .unwrap();
    if scene.output.render.is_some() {
        scene.with_override("output.render.pictures=0").unwrap()
    } else {
        scene
    }
}

/// Keeps the probes' samples at the end of a run.
#[derive(Default)]
pub struct KeepProbes(pub Option<ProbeMetrics>);

impl RunSink for KeepProbes {
    fn finish(&mut self, run: &RunView<'_>, _summary: &Summary) -> Result<(), SinkError> {
        self.0 = run.record.scene_metrics.probes().cloned();
        Ok(())
    }
}

/// Checks that `scene` with each `(override, key, rule)` fails its validation with a message
/// naming the key (in backticks) and the rule.
pub fn assert_refused(scene: &Scene, cases: &[(&str, &str, &str)]) {
    for (set, key, rule) in cases {
        let message = scene
            .clone()
            .with_override(set)
            .unwrap()
            .validate()
            .unwrap_err()
            .to_string();
        assert!(
            message.contains(&format!("`{key}`")) && message.contains(rule),
            "{set}: {message}"
        );
    }
}
