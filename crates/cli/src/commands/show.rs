//! `springsph list` and `springsph show`: the built-in scenes, and a scene as TOML.

use crate::args::load;
use crate::error::CliError;
use springsph_scenes::{builtin, builtin_names};

/// `springsph list`.
pub fn list() -> Result<(), CliError> {
    for name in builtin_names() {
        println!("{name:<14} {}", builtin(name)?.description);
    }
    Ok(())
}

/// `springsph show SCENE [--set KEY=VALUE]...`.
pub fn show(scene: &str, overrides: &[String]) -> Result<(), CliError> {
    print!("{}", load(scene, overrides)?.to_toml()?);
    Ok(())
}
