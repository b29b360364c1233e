//! Scenes from files.

use crate::error::OutputError;
use crate::meshes::{load_builtin_meshes, load_meshes};
use springsph_scenes::{builtin, Scene};
use std::path::Path;

/// A scene by built-in name (with the meshes it names), or from a TOML file when `name_or_path` names one (ends in
/// `.toml` or is an existing file). Errors name the file, and toml's message gives the line,
/// column and key.
pub fn load_scene(name_or_path: &str) -> Result<Scene, OutputError> {
    let path = Path::new(name_or_path);
    let is_file = path.extension().is_some_and(|e| e == "toml") || path.is_file();
    if !is_file {
        let mut scene = builtin(name_or_path)?;
        load_builtin_meshes(&mut scene)?;
        return Ok(scene);
    }
    let text = std::fs::read_to_string(path).map_err(|e| OutputError::io(path, e))?;
    let mut scene = Scene::from_toml(&text, &path.display().to_string())?;
    load_meshes(&mut scene, path.parent().unwrap_or(Path::new(".")))?;
    Ok(scene)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scene_files_load_and_bad_ones_name_the_file_and_key() {
        let dir = std::env::temp_dir().join(format!("springsph-scene-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("mine.toml");
        let text = builtin("hydrostatic").unwrap().to_toml().unwrap();
        assert!(text.contains("duration = 1.4"), "{text}");
        std::fs::write(&good, text.replace("duration = 1.4", "duration = 0.25")).unwrap();
        let scene = load_scene(good.to_str().unwrap()).unwrap();
        assert_eq!(scene.duration, 0.25);
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, text.replace("sound_speed", "sound_sped")).unwrap();
        let message = load_scene(bad.to_str().unwrap()).unwrap_err().to_string();
        assert!(
            message.contains("bad.toml") && message.contains("sound_sped"),
            "{message}"
        );
        assert!(message.contains("did you mean `sound_speed`?"), "{message}");
        assert!(load_scene(dir.join("missing.toml").to_str().unwrap()).is_err());
        assert!(load_scene("no-such-scene").is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
