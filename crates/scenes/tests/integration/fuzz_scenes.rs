//! Nothing panics on user input: random and mutated scene files, and random values for every
//! numeric key, either load, validate and run a step, or give an error.

use proptest::prelude::*;
use springsph_fluid::TimeStepPolicy;
use springsph_scenes::{builtin, builtin_names, run, RunOptions, Scene};

/// Every numeric leaf of the scene's TOML, as a dotted key with its value.
fn numeric_keys(scene: &Scene) -> Vec<(String, f64)> {
    fn walk(v: &toml::Value, prefix: &str, out: &mut Vec<(String, f64)>) {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    walk(v, &key, out);
                }
            }
            // A body is `bodies.K`; arrays of numbers (corners, gravity) are left whole.
            toml::Value::Array(items) if items.iter().all(toml::Value::is_table) => {
                for (k, v) in items.iter().enumerate() {
                    walk(v, &format!("{prefix}.{k}"), out);
                }
            }
            toml::Value::Float(x) => out.push((prefix.to_string(), *x)),
            toml::Value::Integer(i) => out.push((prefix.to_string(), *i as f64)),
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(&toml::Value::try_from(scene).unwrap(), "", &mut out);
    out
}

/// A mutation of a scene file's text.
#[derive(Debug, Clone)]
enum Mutation {
    ReplaceChar(usize, char),
    DeleteLine(usize),
    DuplicateLine(usize),
    Insert(usize, &'static str),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let tokens = prop::sample::select(vec![
        "=", "[", "]", "\"", "-1", "nan", "inf", "1e40", "{", ",", "\n", "x", "0",
    ]);
    prop_oneof![
        (any::<usize>(), prop::char::range(' ', '~'))
            .prop_map(|(i, c)| Mutation::ReplaceChar(i, c)),
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), tokens).prop_map(|(i, t)| Mutation::Insert(i, t)),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    match m {
        Mutation::ReplaceChar(i, c) => {
            let mut chars: Vec<char> = text.chars().collect();
            let k = i % chars.len();
            chars[k] = *c;
            return chars.into_iter().collect();
        }
        Mutation::DeleteLine(i) => {
            let k = i % lines.len();
            lines.remove(k);
        }
        Mutation::DuplicateLine(i) => {
            let k = i % lines.len();
            let line = lines[k].clone();
            lines.insert(k, line);
        }
        Mutation::Insert(i, token) => {
            let mut chars: Vec<char> = text.chars().collect();
            let k = i % chars.len();
            for (j, c) in token.chars().enumerate() {
                chars.insert(k + j, c);
            }
            return chars.into_iter().collect();
        }
    }
    lines.join("\n")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn mutated_scene_files_load_or_fail_cleanly(
        scene in prop::sample::select(builtin_names().to_vec()),
        mutations in prop::collection::vec(mutation(), 1..4),
    ) {
        let mut text = builtin(scene).unwrap().to_toml().unwrap();
        for m in &mutations {
            text = apply(&text, m);
        }
        let loaded = Scene::from_toml(&text, "mutated.toml");
        match loaded {
            Ok(parsed) => {
                // Valid or not, the check returns.
                let _ = parsed.validate();
            }
            Err(e) => {
                let message = e.to_string();
                prop_assert!(message.contains("mutated.toml"), "{message}");
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn odd_values_of_any_key_validate_and_run_a_step_or_fail_cleanly(
        scene in prop::sample::select(builtin_names().to_vec()),
        pick in any::<prop::sample::Index>(),
        value_seed in any::<prop::sample::Index>(),
    ) {
        let base = builtin(scene).unwrap();
        let keys = numeric_keys(&base);
        let (key, original) = pick.get(&keys).clone();
        // Values that break rules, sit at their edges, or are merely unusual.
        let values: Vec<String> = vec![
            "-1".into(), "0".into(), "nan".into(), "inf".into(), "1e-9".into(), "1e9".into(),
            format!("{}", original * 0.7), format!("{}", original * 1.3), format!("{}", -original),
        ];
        let value = value_seed.get(&values);
        let Ok(edited) = base.with_override(&format!("{key}={value}")) else {
            return Ok(());
        };
        if let Err(e) = edited.validate() {
            prop_assert!(!e.to_string().is_empty());
            return Ok(());
        }
        // Valid: build it and take a step or two; an error is fine, a panic is not.
        // A few steps at most: a tiny fixed dt (say 1e-9 s) would otherwise make millions.
        let duration = match edited.fluid.time_step {
            TimeStepPolicy::Fixed { dt } => (3.0 * f64::from(dt)).min(0.0002),
            TimeStepPolicy::Adaptive { .. } => 0.0002,
        };
        let short = edited
            .with_override(&format!("duration={duration}")).unwrap()
            .with_override("settle_time=0").unwrap()
            .with_override("output.frames=false").unwrap();
        let _ = run(&short, &RunOptions::default(), &mut []);
    }
}
