//! Scene text and files to a validated [`Scene`]: overrides (`seaice run SCENE --set KEY=VALUE`)
//! edit the parsed TOML tree before validation; the key is a dotted path (`grid.cell`,
//! `ice.0.thickness`: an integer segment indexes an array), the value is parsed as TOML (falling
//! back to a string).

use super::Scene;
use super::spec::{IceSpec, LeadSpec, SceneSpec};
use crate::error::{SpecError, read_text};
use std::path::Path;

/// Sets `key` (dotted path) in `root` to `raw` parsed as TOML (or a string).
pub fn apply_override(
    root: &mut toml::Value,
    key: &str,
    raw: &str,
    file: &str,
) -> Result<(), SpecError> {
    let value: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.to_string()),
    };
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(SpecError::value(
            file,
            "--set",
            format!("{key}={raw}"),
            "KEY=VALUE with KEY a dotted path such as grid.cell or ice.0.thickness",
        ));
    }
    let mut cur = root;
    for (k, part) in parts.iter().enumerate() {
        let last = k + 1 == parts.len();
        let here = parts[..=k].join(".");
        cur = match cur {
            toml::Value::Table(t) => {
                if last {
                    t.insert(part.to_string(), value);
                    return Ok(());
                }
                // a missing key followed by an index is an array (`--set lead.0={...}` on a
                // scene without leads creates the first)
                let next_is_index = parts[k + 1].parse::<usize>().is_ok();
                t.entry(part.to_string()).or_insert_with(|| {
                    if next_is_index {
                        toml::Value::Array(Vec::new())
                    } else {
                        toml::Value::Table(toml::Table::new())
                    }
                })
            }
            toml::Value::Array(a) => {
                let i: usize = part.parse().map_err(|_| {
                    SpecError::value(file, &here, part, "an array index (0, 1, ...)")
                })?;
                let n = a.len();
                if i == n && last {
                    // one past the end appends (`--set ice.1={...}` adds a region)
                    a.push(value);
                    return Ok(());
                }
                let slot = a.get_mut(i).ok_or_else(|| {
                    SpecError::value(
                        file,
                        &here,
                        i,
                        format!("an index below the array length {n}"),
                    )
                })?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                slot
            }
            other => {
                return Err(SpecError::value(
                    file,
                    &parts[..k].join("."),
                    other.to_string(),
                    format!("a table or array to hold `{part}`"),
                ));
            }
        };
    }
    Ok(())
}

/// Parses scene text (with overrides `KEY=VALUE` applied) and validates it. `file` names the source
/// in errors and anchors relative material paths.
///
/// An error that an override brings into a file that is fine without it is reported as an error of
/// that `--set` argument ([`SpecError::Override`]).
pub fn load_scene_text(text: &str, file: &Path, overrides: &[String]) -> Result<Scene, SpecError> {
    load_scene_raw(text, file, overrides)
        .map_err(|e| crate::error::blame_override(e, overrides, |o| load_scene_raw(text, file, o)))
}

fn load_scene_raw(text: &str, file: &Path, overrides: &[String]) -> Result<Scene, SpecError> {
    let fname = file.display().to_string();
    let mut root: toml::Value = toml::from_str::<toml::Table>(text)
        .map(toml::Value::Table)
        .map_err(|e| SpecError::parse(&fname, e))?;
    for o in overrides {
        let (k, v) = o
            .split_once('=')
            .ok_or_else(|| SpecError::value(&fname, "--set", o, "KEY=VALUE"))?;
        apply_override(&mut root, k.trim(), v.trim(), &fname)?;
    }
    let spec: SceneSpec = match root.clone().try_into() {
        Ok(s) => s,
        Err(e) => return Err(locate_array_error(&root, &fname, e)),
    };
    Scene::from_spec(&spec, file)
}

/// toml names a bad key inside an array of tables without its index (`ice.thickness`): find the
/// entry of `[[ice]]` or `[[lead]]` that fails and name it (`ice.0.thickness`).
fn locate_array_error(root: &toml::Value, fname: &str, e: toml::de::Error) -> SpecError {
    fn entry<T: serde::de::DeserializeOwned>(v: &toml::Value) -> Option<toml::de::Error> {
        v.clone().try_into::<T>().err()
    }
    for (name, check) in [
        (
            "ice",
            entry::<IceSpec> as fn(&toml::Value) -> Option<toml::de::Error>,
        ),
        ("lead", entry::<LeadSpec>),
    ] {
        if let Some(toml::Value::Array(a)) = root.get(name) {
            for (i, v) in a.iter().enumerate() {
                if let Some(e2) = check(v) {
                    let m = crate::error::one_line(&e2.to_string());
                    let m = match m.strip_prefix("key `") {
                        Some(rest) => format!("key `{name}.{i}.{rest}"),
                        None => format!("key `{name}.{i}`: {m}"),
                    };
                    return SpecError::Parse {
                        file: fname.to_string(),
                        message: m,
                    };
                }
            }
        }
    }
    SpecError::parse(fname, e)
}

/// Loads a scene file.
pub fn load_scene(path: &Path, overrides: &[String]) -> Result<Scene, SpecError> {
    let text = read_text(path)?;
    load_scene_text(&text, path, overrides)
}
