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
    (
        "rubber-ring",
        include_str!("../../../scenes/rubber-ring.toml"),
    ),
];

/// The mesh files the built-in scenes name, by the path their TOML writes (relative to
/// `scenes/`), compiled in.
const BUILTIN_MESHES: &[(&str, &[u8])] = &[(
    "meshes/ring.obj",
    include_bytes!("../../../scenes/meshes/ring.obj"),
)];

/// The bytes of mesh file `path` as a built-in scene names it (`meshes/ring.obj`), for
/// `springsph_io` to read; `None` for a path no built-in scene uses.
pub fn builtin_mesh_file(path: &str) -> Option<&'static [u8]> {
    BUILTIN_MESHES
        .iter()
        .find(|(p, _)| *p == path)
        .map(|(_, bytes)| *bytes)
}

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
