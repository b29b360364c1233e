//! Scenes as TOML text, and `key.path=value` overrides of any field.

use crate::error::SceneError;
use crate::model::Scene;

impl Scene {
    /// The scene as TOML.
    pub fn to_toml(&self) -> Result<String, SceneError> {
        toml::to_string(self).map_err(|e| SceneError::Invalid(e.to_string()))
    }

    /// Parses a scene from TOML text; `origin` names the source in errors. A `[body]` table
    /// (one body, the format before several bodies) is refused with how to write it now.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, SceneError> {
        if toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key("body")) {
            return Err(SceneError::Invalid(format!(
                "{origin}: a scene's bodies are `[[bodies]]` tables now (a scene may hold several): write `[[bodies]]` for `[body]` and `[bodies.shape.…]` for `[body.shape.…]`"
            )));
        }
        toml::from_str(text).map_err(|e| {
            let message = e.to_string();
            let hint = typo_hint(e.message()).unwrap_or_default();
            SceneError::Invalid(format!("{origin}: {message}{hint}"))
        })
    }

    /// A copy with `key.path=value` applied. The key must exist (a body is `bodies.K`, K from
    /// 0); the value is parsed as TOML (a bare word that is not valid TOML is taken as a
    /// string), and integers are accepted where a float is expected. One assignment per call.
    /// The meshes read into [`Scene::meshes`] are kept.
    pub fn with_override(&self, assignment: &str) -> Result<Self, SceneError> {
        let (key, raw) = assignment
            .split_once('=')
            .map(|(k, v)| (k.trim(), v.trim()))
            .filter(|(k, v)| !k.is_empty() && !v.is_empty())
            .ok_or_else(|| SceneError::MalformedOverride(assignment.to_string()))?;
        let mut root =
            toml::Value::try_from(self).map_err(|e| SceneError::Invalid(e.to_string()))?;
        let all_keys = key_paths(&root, "");
        let mut node = &mut root;
        for part in key.split('.') {
            let child = match node {
                toml::Value::Table(t) => t.get_mut(part),
                toml::Value::Array(a) => part.parse::<usize>().ok().and_then(|k| a.get_mut(k)),
                _ => None,
            };
            node = child.ok_or_else(|| SceneError::UnknownKey {
                key: key.to_string(),
                suggestion: nearest(key, &all_keys),
            })?;
        }
        let mut value = parse_value(raw);
        if let (toml::Value::Float(_), toml::Value::Integer(i)) = (&*node, &value) {
            value = toml::Value::Float(*i as f64);
        }
        *node = value;
        let mut scene: Scene = root.try_into().map_err(|e: toml::de::Error| {
            SceneError::Invalid(format!("`{key}`: {}", e.message()))
        })?;
        // The meshes are no TOML keys; those read so far stay (a mesh an override newly
        // names is read by `springsph_io::load_meshes`).
        scene.meshes = self.meshes.clone();
        Ok(scene)
    }
}

fn parse_value(raw: &str) -> toml::Value {
    toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()))
}

/// Every key path of a TOML tree (tables, array elements by index, and leaves).
fn key_paths(value: &toml::Value, prefix: &str) -> Vec<String> {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    let mut out = Vec::new();
    match value {
        toml::Value::Table(table) => {
            for (k, v) in table {
                let path = join(k);
                out.extend(key_paths(v, &path));
                out.push(path);
            }
        }
        toml::Value::Array(items) => {
            for (k, v) in items.iter().enumerate() {
                let path = join(&k.to_string());
                if v.is_table() {
                    out.extend(key_paths(v, &path));
                    out.push(path);
                }
            }
        }
        _ => {}
    }
    out
}

/// For serde's "unknown field `x`, expected one of `a`, `b`" messages: the nearest valid key.
fn typo_hint(message: &str) -> Option<String> {
    let rest = message.strip_prefix("unknown field `")?;
    let (field, rest) = rest.split_once('`')?;
    let candidates: Vec<String> = rest
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect();
    nearest(field, &candidates).map(|n| format!("did you mean `{n}`?"))
}

fn nearest(key: &str, candidates: &[String]) -> Option<String> {
    candidates
        .iter()
        .map(|c| (strsim::levenshtein(key, c), c))
        .filter(|(d, c)| *d <= (c.len() / 3).max(2))
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c.clone())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::{builtin, builtin_names};

    #[test]
    fn a_typo_in_scene_text_names_the_origin_line_and_nearest_key() {
        let text = builtin("hydrostatic").unwrap().to_toml().unwrap();
        let bad = text.replace("sound_speed", "sound_sped");
        let message = Scene::from_toml(&bad, "bad.toml").unwrap_err().to_string();
        assert!(
            message.contains("bad.toml") && message.contains("sound_sped"),
            "{message}"
        );
        assert!(message.contains("line"), "{message}");
        assert!(message.contains("did you mean `sound_speed`?"), "{message}");
    }

    #[test]
    fn every_builtin_round_trips_through_toml() {
        for name in builtin_names() {
            let scene = builtin(name).unwrap();
            let text = scene.to_toml().unwrap();
            assert_eq!(Scene::from_toml(&text, name).unwrap(), scene);
        }
    }

    #[test]
    fn overrides_change_values_and_reject_typos() {
        let s = builtin("dam-break").unwrap();
        let t = s.with_override("fluid.sound_speed=40").unwrap();
        assert_eq!(t.fluid.sound_speed, 40.0);
        let t = s
            .with_override("fluid.time_step={ fixed = { dt = 1e-4 } }")
            .unwrap();
        assert!(matches!(
            t.fluid.time_step,
            springsph_fluid::TimeStepPolicy::Fixed { .. }
        ));
        match s.with_override("fluid.sound_sped=40") {
            Err(SceneError::UnknownKey { suggestion, .. }) => {
                assert_eq!(suggestion.as_deref(), Some("fluid.sound_speed"))
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            s.with_override("fluid.sound_speed=fast"),
            Err(SceneError::Invalid(_))
        ));
        assert!(matches!(
            s.with_override("duration"),
            Err(SceneError::MalformedOverride(_))
        ));
        assert!(Scene::from_toml("name = 1", "x").is_err());
    }
}
