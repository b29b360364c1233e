//! The built-in scenes: the files in the repository's `scenes/` folder, compiled in.

use crate::error::SceneError;
use crate::model::Scene;

/// Each built-in scene's name and TOML text.
const BUILTIN: &[(&str, &str)] = &[
    ("body-pile", include_str!("../../../scenes/body-pile.toml")),
    ("box-drop", include_str!("../../../scenes/box-drop.toml")),
    (
        "box-drop-iisph",
        include_str!("../../../scenes/box-drop-iisph.toml"),
    ),
    ("dam-break", include_str!("../../../scenes/dam-break.toml")),
    (
        "dam-break-obstacle",
        include_str!("../../../scenes/dam-break-obstacle.toml"),
    ),
    (
        "elastic-gate",
        include_str!("../../../scenes/elastic-gate.toml"),
    ),
    (
        "falling-box",
        include_str!("../../../scenes/falling-box.toml"),
    ),
    (
        "hydrostatic",
        include_str!("../../../scenes/hydrostatic.toml"),
    ),
    ("jellyfish", include_str!("../../../scenes/jellyfish.toml")),
    ("lobovsky", include_str!("../../../scenes/lobovsky.toml")),
    ("membrane", include_str!("../../../scenes/membrane.toml")),
];

/// Names of the built-in scenes, in alphabetical order.
pub fn builtin_names() -> Vec<&'static str> {
    BUILTIN.iter().map(|(name, _)| *name).collect()
}

/// The TOML text of the built-in scene `name` (what `scenes/NAME.toml` holds).
pub fn builtin_text(name: &str) -> Result<&'static str, SceneError> {
    BUILTIN
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
        .ok_or_else(|| SceneError::UnknownScene {
            name: name.to_string(),
            known: builtin_names().join(", "),
        })
}

/// The built-in scene `name`.
pub fn builtin(name: &str) -> Result<Scene, SceneError> {
    Scene::from_toml(builtin_text(name)?, &format!("scenes/{name}.toml"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_parses_names_itself_and_is_valid() {
        for name in builtin_names() {
            let scene = builtin(name).unwrap();
            assert_eq!(scene.name, name);
            scene.validate().unwrap();
        }
        assert!(matches!(
            builtin("no-such-scene"),
            Err(SceneError::UnknownScene { .. })
        ));
    }
}
