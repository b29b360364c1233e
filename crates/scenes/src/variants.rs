//! Variants of a scene for a comparison: `key=a,b` overrides expand into one run per value
//! (several listed keys: every combination).

use crate::error::SceneError;

/// One run of a comparison: a label and the overrides that make it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Variant {
    /// What tells this run apart, e.g. `coupling.length_ratio_threshold=false`.
    pub label: String,
    /// `key=value` overrides applied to the base scene.
    pub overrides: Vec<String>,
}

impl Variant {
    /// The variant's folder name inside the comparison folder.
    pub fn folder(&self) -> String {
        self.label
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || "._=-".contains(c) {
                    c
                } else {
                    '_'
                }
            })
            .collect()
    }
}

/// Splits `value` at commas that are not inside brackets or quotes (`[1,2,3]` stays whole).
fn split_top_level(value: &str) -> Vec<String> {
    let (mut parts, mut current) = (Vec::new(), String::new());
    let (mut depth, mut quote) = (0i32, None::<char>);
    for c in value.chars() {
        match (c, quote) {
            ('"' | '\'', None) => quote = Some(c),
            (q, Some(open)) if q == open => quote = None,
            ('[' | '{', None) => depth += 1,
            (']' | '}', None) => depth -= 1,
            (',', None) if depth == 0 => {
                parts.push(std::mem::take(&mut current).trim().to_string());
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    parts.push(current.trim().to_string());
    parts
}

/// Splits `--set` arguments into those every run shares and the variants: each argument whose
/// value lists several comma-separated values multiplies the variants (every combination, in
/// the order given). Fails when nothing varies or a listed value is empty.
pub fn expand_variants(overrides: &[String]) -> Result<(Vec<String>, Vec<Variant>), SceneError> {
    let mut shared = Vec::new();
    let mut variants = vec![Variant {
        label: String::new(),
        overrides: Vec::new(),
    }];
    for o in overrides {
        let (key, value) = o
            .split_once('=')
            .map(|(k, v)| (k.trim(), v.trim()))
            .filter(|(k, v)| !k.is_empty() && !v.is_empty())
            .ok_or_else(|| SceneError::MalformedOverride(o.clone()))?;
        let values = split_top_level(value);
        if values.len() == 1 {
            shared.push(o.clone());
            continue;
        }
        if values.iter().any(String::is_empty) {
            return Err(SceneError::MalformedOverride(o.clone()));
        }
        variants = variants
            .iter()
            .flat_map(|v| {
                values.iter().map(move |value| {
                    let assignment = format!("{key}={value}");
                    let label = if v.label.is_empty() {
                        assignment.clone()
                    } else {
                        format!("{} {assignment}", v.label)
                    };
                    let mut overrides = v.overrides.clone();
                    overrides.push(assignment);
                    Variant { label, overrides }
                })
            })
            .collect();
    }
    if variants.len() < 2 {
        return Err(SceneError::Invalid(
            "nothing to compare: give at least one --set key=value1,value2".into(),
        ));
    }
    const MAX_VARIANTS: usize = 8;
    if variants.len() > MAX_VARIANTS {
        return Err(SceneError::Invalid(format!(
            "{} combinations to compare; at most {MAX_VARIANTS}",
            variants.len()
        )));
    }
    Ok((shared, variants))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn listed_values_become_variants_and_arrays_stay_whole() {
        let (shared, variants) = expand_variants(&strings(&[
            "coupling.length_ratio_threshold=true,false",
            "output.render.eye=[1,2,3]",
            "body.stiffness=5, 50",
        ]))
        .unwrap();
        assert_eq!(shared, strings(&["output.render.eye=[1,2,3]"]));
        let labels: Vec<&str> = variants.iter().map(|v| v.label.as_str()).collect();
        assert_eq!(
            labels,
            [
                "coupling.length_ratio_threshold=true body.stiffness=5",
                "coupling.length_ratio_threshold=true body.stiffness=50",
                "coupling.length_ratio_threshold=false body.stiffness=5",
                "coupling.length_ratio_threshold=false body.stiffness=50",
            ]
        );
        assert_eq!(
            variants[1].overrides,
            strings(&["coupling.length_ratio_threshold=true", "body.stiffness=50"])
        );
        assert_eq!(
            variants[0].folder(),
            "coupling.length_ratio_threshold=true_body.stiffness=5"
        );
        let (_, arrays) =
            expand_variants(&strings(&["output.render.eye=[1,2,3],[4,5,6]"])).unwrap();
        assert_eq!(arrays[1].overrides, strings(&["output.render.eye=[4,5,6]"]));
    }

    #[test]
    fn nothing_to_compare_or_empty_values_are_errors() {
        assert!(matches!(
            expand_variants(&strings(&["body.stiffness=5"])),
            Err(SceneError::Invalid(_))
        ));
        assert!(matches!(
            expand_variants(&strings(&["body.stiffness=5,"])),
            Err(SceneError::MalformedOverride(_))
        ));
        assert!(matches!(
            expand_variants(&strings(&["a=1,2", "b=1,2", "c=1,2", "d=1,2"])),
            Err(SceneError::Invalid(_))
        ));
    }
}
