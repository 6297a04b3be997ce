//! Plausibility of the input: values the models accept but sea ice does not usually have (most
//! often a unit slip: `density = 0.917` in g/cm3, `time.end = 3` in days, `youngs_modulus = 1.0` in
//! MPa, `length = 0.625` in km, a wind in km/h) get one warning line each, naming the file, the
//! key, the value and the usual range. The impossible stays an error of the input layer
//! (`crate::scene`, `crate::driver`).
//!
//! Also the CFL factor's measured stability limit, [`CFL_STABLE_MAX`].

use crate::material::Material;
use crate::material::spec::resolve_material;
use std::path::Path;

/// Largest CFL factor `time.cfl` a run takes without `--force`: the measured stability limit of the
/// scheme on `sqrt((D + G)/rho)` (validation/report: calc 1 stable up to 0.9 with the same error,
/// 1.0 unstable; validation/hard-cases: calc 2 at 0.9).
pub const CFL_STABLE_MAX: f64 = 0.9;

/// A usual range: `(lo, hi, unit, what)`; the optional hint is appended when the value lies below
/// `lo` (a value in a larger unit) or above `hi` (a smaller one).
struct Usual {
    lo: f64,
    hi: f64,
    unit: &'static str,
    what: &'static str,
    below: Option<fn(f64) -> String>,
    above: Option<fn(f64) -> String>,
}

fn check(out: &mut Vec<String>, file: &str, key: &str, v: f64, u: &Usual) {
    if !v.is_finite() || (u.lo..=u.hi).contains(&v) {
        return;
    }
    let hint = if v < u.lo {
        u.below.map(|h| h(v))
    } else {
        u.above.map(|h| h(v))
    };
    out.push(format!(
        "{file}: key `{key}` = {v}: outside the usual range of {}, {} to {} {}{}",
        u.what,
        short(u.lo),
        short(u.hi),
        u.unit,
        hint.map(|h| format!(" ({h})")).unwrap_or_default()
    ));
}

fn short(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-2) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

const DENSITY: Usual = Usual {
    lo: 800.0,
    hi: 1000.0,
    unit: "kg/m3",
    what: "sea ice",
    below: Some(|v| format!("in g/cm3? {v} g/cm3 = {} kg/m3", v * 1e3)),
    above: None,
};
const THICKNESS: Usual = Usual {
    lo: 0.01,
    hi: 50.0,
    unit: "m",
    what: "sea ice (nilas to ridges)",
    below: None,
    above: Some(|v| format!("in cm? {v} cm = {} m", v * 1e-2)),
};
const LENGTH: Usual = Usual {
    lo: 1.0,
    hi: 1e5,
    unit: "m",
    what: "a regularisation length (the point size, 625 m in calc 2)",
    below: Some(|v| format!("in km? {v} km = {} m", v * 1e3)),
    above: None,
};
const END: Usual = Usual {
    lo: 600.0,
    hi: 3.2e9,
    unit: "s",
    what: "a sea-ice run (hours to a century)",
    below: Some(|v| format!("in days? {v} days = {} s", v * 86400.0)),
    above: None,
};
const CELL: Usual = Usual {
    lo: 1.0,
    hi: 1e5,
    unit: "m",
    what: "a grid cell",
    below: Some(|v| format!("in km? {v} km = {} m", v * 1e3)),
    above: None,
};
const MODULUS: Usual = Usual {
    lo: 1e4,
    hi: 1e11,
    unit: "Pa",
    what: "the Young's modulus of sea ice (1e6 Pa at the seed's scale, 1e9-1e10 Pa in the laboratory)",
    below: Some(|v| format!("in MPa? {v} MPa = {:e} Pa", v * 1e6)),
    above: None,
};
const STRENGTH: Usual = Usual {
    lo: 1.0,
    hi: 1e7,
    unit: "Pa",
    what: "sea-ice strengths (1e2 Pa for weakened pack ice to 1e6 Pa in the laboratory)",
    below: Some(|v| format!("in kPa? {v} kPa = {} Pa", v * 1e3)),
    above: None,
};
const WIND: Usual = Usual {
    lo: 0.0,
    hi: 20.0,
    unit: "m/s",
    what: "winds over sea ice (gales 20-25 m/s)",
    below: None,
    above: Some(|v| format!("in km/h? {v} km/h = {:.2} m/s", v / 3.6)),
};
const WATER_DENSITY: Usual = Usual {
    lo: 990.0,
    hi: 1050.0,
    unit: "kg/m3",
    what: "sea water",
    below: Some(|v| format!("in g/cm3? {v} g/cm3 = {} kg/m3", v * 1e3)),
    above: None,
};
const AIR_DENSITY: Usual = Usual {
    lo: 1.0,
    hi: 1.6,
    unit: "kg/m3",
    what: "air near the surface",
    below: None,
    above: None,
};
const CURRENT: Usual = Usual {
    lo: 0.0,
    hi: 2.0,
    unit: "m/s",
    what: "ocean currents",
    below: None,
    above: Some(|v| format!("in cm/s? {v} cm/s = {} m/s", v * 1e-2)),
};

fn num(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn get<'a>(v: &'a toml::Value, path: &[&str]) -> Option<&'a toml::Value> {
    path.iter().try_fold(v, |v, k| v.get(*k))
}

fn speed(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Array(a) if a.len() >= 2 => {
            Some(num(&a[a.len() - 2])?.hypot(num(&a[a.len() - 1])?))
        }
        _ => None,
    }
}

/// Warnings on a material given at `key` of `file`: its Young's modulus and strengths (the keys of
/// an inline table, or the resolved material of a preset or file).
fn material_warnings(out: &mut Vec<String>, file: &Path, key: &str, v: &toml::Value) {
    let f = file.display().to_string();
    if let toml::Value::Table(t) = v {
        for (k, u) in [
            ("youngs_modulus", &MODULUS),
            ("tau_nf", &STRENGTH),
            ("tau_sf", &STRENGTH),
            ("fc", &STRENGTH),
            ("p_star", &STRENGTH),
        ] {
            if let Some(x) = t.get(k).and_then(num) {
                check(out, &f, &format!("{key}.{k}"), x, u);
            }
        }
        if t.contains_key("youngs_modulus") {
            return;
        }
    } else if matches!(v, toml::Value::String(s) if Material::preset(s).is_some()) {
        return;
    }
    // a material file, or E derived from the bulk and shear moduli
    if let Ok(m) = resolve_material(v, file, key) {
        check(
            out,
            &f,
            &format!("{key} (Young's modulus E)"),
            m.elastic().e,
            &MODULUS,
        );
    }
}

/// Warnings on a scene (text as read, with its `--set` overrides applied; the scene must have
/// loaded): ice density, thickness, regularisation length, material modulus and strengths,
/// `time.end`, `grid.cell`, wind speeds, water and air density, current.
pub fn scene_warnings(text: &str, file: &Path, overrides: &[String]) -> Vec<String> {
    let f = file.display().to_string();
    let Ok(mut root) = toml::from_str::<toml::Table>(text).map(toml::Value::Table) else {
        return Vec::new();
    };
    for o in overrides {
        if let Some((k, v)) = o.split_once('=') {
            let _ = crate::scene::apply_override(&mut root, k.trim(), v.trim(), &f);
        }
    }
    let mut out = Vec::new();
    if let Some(x) = get(&root, &["time", "end"]).and_then(num) {
        check(&mut out, &f, "time.end", x, &END);
    }
    if let Some(x) = get(&root, &["grid", "cell"]).and_then(num) {
        check(&mut out, &f, "grid.cell", x, &CELL);
    }
    if let Some(toml::Value::Array(ice)) = root.get("ice") {
        for (i, r) in ice.iter().enumerate() {
            for (k, u) in [
                ("density", &DENSITY),
                ("thickness", &THICKNESS),
                ("length", &LENGTH),
            ] {
                if let Some(x) = r.get(k).and_then(num) {
                    check(&mut out, &f, &format!("ice.{i}.{k}"), x, u);
                }
            }
            if let Some(m) = r.get("material") {
                material_warnings(&mut out, file, &format!("ice.{i}.material"), m);
            }
        }
    }
    if let Some(w) = get(&root, &["forcing", "wind"]) {
        if let Some(s) = w.get("velocity").and_then(speed) {
            check(&mut out, &f, "forcing.wind.velocity (speed)", s, &WIND);
        }
        if let Some(x) = w.get("air_density").and_then(num) {
            check(&mut out, &f, "forcing.wind.air_density", x, &AIR_DENSITY);
        }
        if let Some(toml::Value::Array(sch)) = w.get("schedule") {
            for (i, e) in sch.iter().enumerate() {
                if let Some(s) = speed(e) {
                    check(
                        &mut out,
                        &f,
                        &format!("forcing.wind.schedule[{i}] (speed)"),
                        s,
                        &WIND,
                    );
                }
            }
        }
    }
    if let Some(w) = get(&root, &["forcing", "water"]) {
        if let Some(x) = w.get("density").and_then(num) {
            check(&mut out, &f, "forcing.water.density", x, &WATER_DENSITY);
        }
        if let Some(s) = w.get("current").and_then(speed) {
            check(&mut out, &f, "forcing.water.current (speed)", s, &CURRENT);
        }
    }
    out
}

/// Warnings on a single-point path file (its text): regularisation length, thickness and the
/// material's modulus and strengths.
pub fn path_warnings(text: &str, file: &Path) -> Vec<String> {
    let f = file.display().to_string();
    let Ok(root) = toml::from_str::<toml::Table>(text).map(toml::Value::Table) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (k, u) in [("length", &LENGTH), ("thickness", &THICKNESS)] {
        if let Some(x) = root.get(k).and_then(num) {
            check(&mut out, &f, k, x, u);
        }
    }
    if let Some(m) = root.get("material") {
        material_warnings(&mut out, file, "material", m);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = include_str!("../mpm/schulkes-calc2.toml");

    #[test]
    fn the_shipped_scenes_and_paths_give_no_warning() {
        let f = Path::new("mpm/schulkes-calc2.toml");
        assert_eq!(scene_warnings(SCENE, f, &[]), Vec::<String>::new());
        let p = include_str!("../material-tests/uniaxial-tension.toml");
        assert!(path_warnings(p, Path::new("p.toml")).is_empty());
    }

    /// Each of the unit slips gives one line naming the key, the value and the range.
    #[test]
    fn unit_slips_warn_once_each() {
        let f = Path::new("s.toml");
        for (set, key, hint) in [
            ("ice.0.density=0.917", "ice.0.density", "g/cm3"),
            ("time.end=3", "time.end", "days"),
            ("ice.0.length=0.625", "ice.0.length", "km"),
            (
                "ice.0.material={preset=\"table3\", youngs_modulus=1.0}",
                "ice.0.material.youngs_modulus",
                "MPa",
            ),
            (
                "forcing.wind.velocity=[0.0, -21.5]",
                "forcing.wind.velocity",
                "km/h",
            ),
        ] {
            let w = scene_warnings(SCENE, f, &[set.to_string()]);
            assert_eq!(w.len(), 1, "{set}: {w:?}");
            assert!(
                w[0].contains(key) && w[0].contains(hint) && w[0].contains("usual range"),
                "{w:?}"
            );
        }
    }
}
