//! Material input layer: `MaterialSpec` only parses; [`resolve_material`] validates into a
//! [`Material`]. A material is given wherever one is asked for as
//! - a preset name (`"table2"`, `"table3"`, `"elastic"`, `"elastic-nu0"`),
//! - a path to a material TOML file (relative to the file that names it), whose top-level keys are
//!   those of [`MaterialSpec`], or
//! - an inline table with the keys of [`MaterialSpec`].
//!
//! Keys (SI): `preset` (base to start from), `model` = `"elastic"` | `"decohesive"` |
//! `"viscous-plastic"`,
//! `youngs_modulus` (Pa) and `poisson_ratio`, or `bulk_modulus` and `shear_modulus` (Pa, the 3D
//! moduli of the seed's Table 1); `tau_nf`, `tau_sf`, `fc` (Pa), `u0` (m), `s_m` (-), `kappa` (-,
//! optional: derived from `s_m`; if given it must agree to 1e-6 relative); `flow` = `"printed"`
//! (default, the seed's eq 9) | `"dissipative"` (the cohesive flow rule,
//! [`crate::material::decohesive::Flow`]).
//!
//! Viscous-plastic keys (`model = "viscous-plastic"`, or `preset = "hibler"`; defaults those of
//! [`ViscousPlastic::hibler`]): `p_star` (Pa = N/m2, > 0), `k` (-, >= 0), `eccentricity` (-, > 0),
//! `delta_min` (1/s, > 0), `keep_a` (bool: keep the factor A in the strength), `regularisation`
//! (`"hibler"` | `"kreyscher"`), `evp_modulus` (Pa, > 0: P-wave modulus M of the EVP elasticity),
//! `evp_subcycles` (integer 0..=10000; 0 = exact integration). They take no elasticity or
//! decohesion keys. Compactness and thickness belong to the ice, not the material.

use super::viscous_plastic::Regularisation;
use super::{DecohesiveParams, Elastic, Material, ViscousPlastic};
use crate::error::{SpecError, non_negative, positive, read_text};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Largest shear-to-normal strength ratio `s_m` accepted: `kappa = -ln(1 - 1/s_m^2)` ~ `1/s_m^2`
/// is then >= 1e-6, so that `F_n = (tau_t/(s_m tau_sf))^2 + exp(kappa B_n) - 1` changes by more
/// than its tolerance (1e-10) across the failure surface (seed: s_m = 4).
pub const MAX_SM: f64 = 1000.0;

/// Parsed (not yet validated) material keys. Unknown keys are errors.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    pub preset: Option<String>,
    pub model: Option<String>,
    pub youngs_modulus: Option<f64>,
    pub poisson_ratio: Option<f64>,
    pub bulk_modulus: Option<f64>,
    pub shear_modulus: Option<f64>,
    pub tau_nf: Option<f64>,
    pub tau_sf: Option<f64>,
    pub u0: Option<f64>,
    pub s_m: Option<f64>,
    pub kappa: Option<f64>,
    pub fc: Option<f64>,
    pub flow: Option<String>,
    pub p_star: Option<f64>,
    pub k: Option<f64>,
    pub eccentricity: Option<f64>,
    pub delta_min: Option<f64>,
    pub keep_a: Option<bool>,
    pub regularisation: Option<String>,
    pub evp_modulus: Option<f64>,
    pub evp_subcycles: Option<i64>,
}

impl MaterialSpec {
    /// The spec that reproduces `m` exactly (for writing fitted materials to a file).
    pub fn from_material(m: &Material) -> Self {
        if let Material::ViscousPlastic { vp, .. } = m {
            return MaterialSpec {
                model: Some("viscous-plastic".into()),
                p_star: Some(vp.p_star),
                k: Some(vp.k),
                eccentricity: Some(vp.e),
                delta_min: Some(vp.delta_min),
                keep_a: Some(vp.keep_a),
                regularisation: Some(vp.regularisation.name().into()),
                evp_modulus: Some(vp.evp_modulus),
                evp_subcycles: Some(vp.subcycles as i64),
                ..Default::default()
            };
        }
        let el = m.elastic();
        let mut s = MaterialSpec {
            youngs_modulus: Some(el.e),
            poisson_ratio: Some(el.nu),
            ..Default::default()
        };
        match m {
            Material::Elastic { .. } => s.model = Some("elastic".into()),
            Material::Decohesive { params: p, .. } => {
                s.model = Some("decohesive".into());
                s.tau_nf = Some(p.tau_nf);
                s.tau_sf = Some(p.tau_sf);
                s.u0 = Some(p.u0);
                s.s_m = Some(p.s_m);
                s.kappa = Some(p.kappa);
                s.fc = Some(p.fc);
                s.flow = Some(p.flow.name().into());
            }
            Material::ViscousPlastic { .. } => {}
        }
        s
    }

    /// Validates into a [`Material`]; `file` and `key` (the key path of this table, e.g. `material`)
    /// name the place in errors.
    pub fn validate(&self, file: &str, key: &str) -> Result<Material, SpecError> {
        let k = |name: &str| {
            if key.is_empty() {
                name.to_string()
            } else {
                format!("{key}.{name}")
            }
        };
        let base = match &self.preset {
            Some(name) => Some(Material::preset(name).ok_or_else(|| {
                SpecError::value(
                    file,
                    &k("preset"),
                    format!("{name:?}"),
                    format!("one of {:?}", Material::PRESETS),
                )
            })?),
            None => None,
        };
        let has_vp = self.p_star.is_some()
            || self.k.is_some()
            || self.eccentricity.is_some()
            || self.delta_min.is_some()
            || self.keep_a.is_some()
            || self.regularisation.is_some()
            || self.evp_modulus.is_some()
            || self.evp_subcycles.is_some();
        let is_vp = match self.model.as_deref() {
            Some("viscous-plastic") => true,
            Some(_) => false,
            None => matches!(base, Some(Material::ViscousPlastic { .. })) || has_vp,
        };
        if is_vp {
            return self.validate_vp(file, key, base);
        }
        if matches!(base, Some(Material::ViscousPlastic { .. })) {
            return Err(SpecError::value(
                file,
                &k("model"),
                format!("{:?}", self.model.as_deref().unwrap_or("")),
                "\"viscous-plastic\" (or no `model`) with a viscous-plastic preset",
            ));
        }
        if has_vp {
            return Err(SpecError::invalid(
                file,
                format!(
                    "viscous-plastic keys (p_star, k, eccentricity, delta_min, keep_a, regularisation, evp_modulus, evp_subcycles) need `{}` = \"viscous-plastic\"",
                    k("model")
                ),
            ));
        }
        let has_strength = self.tau_nf.is_some()
            || self.tau_sf.is_some()
            || self.u0.is_some()
            || self.s_m.is_some()
            || self.kappa.is_some()
            || self.fc.is_some()
            || self.flow.is_some();
        let decohesive = match self.model.as_deref() {
            Some("elastic") => {
                if has_strength {
                    return Err(SpecError::invalid(
                        file,
                        format!(
                            "`{}` = \"elastic\" takes no strength keys (tau_nf, tau_sf, u0, s_m, kappa, fc, flow)",
                            k("model")
                        ),
                    ));
                }
                false
            }
            Some("decohesive") => true,
            Some(other) => {
                return Err(SpecError::value(
                    file,
                    &k("model"),
                    format!("{other:?}"),
                    "\"elastic\", \"decohesive\" or \"viscous-plastic\"",
                ));
            }
            None => match base {
                Some(Material::Elastic { .. }) => has_strength,
                Some(Material::Decohesive { .. }) => true,
                Some(Material::ViscousPlastic { .. }) | None => has_strength,
            },
        };

        // elasticity (a viscous-plastic base cannot get here: is_vp above)
        let mut el = base.map(|b| *b.elastic()).unwrap_or_else(Elastic::seed);
        match (
            self.youngs_modulus,
            self.poisson_ratio,
            self.bulk_modulus,
            self.shear_modulus,
        ) {
            (None, None, None, None) => {}
            (e, nu, None, None) => {
                if let Some(e) = e {
                    el.e = e;
                }
                if let Some(nu) = nu {
                    el.nu = nu;
                }
            }
            (None, None, Some(b), Some(g)) => {
                positive(file, &k("bulk_modulus"), b)?;
                positive(file, &k("shear_modulus"), g)?;
                el = Elastic::from_bulk_shear(b, g);
            }
            (None, None, _, _) => {
                return Err(SpecError::invalid(
                    file,
                    format!(
                        "give both `{}` and `{}`",
                        k("bulk_modulus"),
                        k("shear_modulus")
                    ),
                ));
            }
            _ => {
                return Err(SpecError::invalid(
                    file,
                    format!(
                        "give the elasticity either as `{}`/`{}` or as `{}`/`{}`, not both",
                        k("youngs_modulus"),
                        k("poisson_ratio"),
                        k("bulk_modulus"),
                        k("shear_modulus")
                    ),
                ));
            }
        }
        positive(file, &k("youngs_modulus"), el.e)?;
        if !(el.nu.is_finite() && el.nu > -1.0 && el.nu <= 0.5) {
            return Err(SpecError::value(
                file,
                &k("poisson_ratio"),
                el.nu,
                "must lie in (-1, 0.5]",
            ));
        }
        if !decohesive {
            return Ok(Material::Elastic { elastic: el });
        }

        let mut p = match base {
            Some(Material::Decohesive { params, .. }) => params,
            _ => {
                let missing: Vec<&str> = [
                    ("tau_nf", self.tau_nf),
                    ("tau_sf", self.tau_sf),
                    ("u0", self.u0),
                    ("s_m", self.s_m),
                    ("fc", self.fc),
                ]
                .iter()
                .filter(|(_, v)| v.is_none())
                .map(|(n, _)| *n)
                .collect();
                if !missing.is_empty() {
                    return Err(SpecError::invalid(
                        file,
                        format!(
                            "decohesive material {}is missing {:?} (or name a `preset` to start from)",
                            if key.is_empty() {
                                String::new()
                            } else {
                                format!("{key} ")
                            },
                            missing
                        ),
                    ));
                }
                DecohesiveParams::table3()
            }
        };
        if let Some(v) = self.tau_nf {
            p.tau_nf = positive(file, &k("tau_nf"), v)?;
        }
        if let Some(v) = self.tau_sf {
            p.tau_sf = positive(file, &k("tau_sf"), v)?;
        }
        if let Some(v) = self.u0 {
            p.u0 = positive(file, &k("u0"), v)?;
        }
        if let Some(v) = self.fc {
            p.fc = positive(file, &k("fc"), v)?;
        }
        if let Some(v) = self.s_m {
            if !(v.is_finite() && v > 1.0 && v <= MAX_SM) {
                return Err(SpecError::value(
                    file,
                    &k("s_m"),
                    v,
                    "must be finite, > 1 (s_m^2 (1 - exp(-kappa)) = 1 has no kappa > 0 otherwise) and <= 1000 (kappa >= 1e-6: beyond, F_n at failure changes by less than its tolerance and the ice would not fail)",
                ));
            }
            p.s_m = v;
            p.kappa = DecohesiveParams::kappa_from_sm(v);
        }
        if let Some(kappa) = self.kappa {
            let derived = DecohesiveParams::kappa_from_sm(p.s_m);
            let rel = (kappa - derived).abs() / derived;
            if !(kappa.is_finite() && rel <= 1e-6) {
                return Err(SpecError::value(
                    file,
                    &k("kappa"),
                    kappa,
                    format!(
                        "disagrees with s_m = {} (s_m^2 (1 - exp(-kappa)) = 1 gives kappa = {:.9}; off by {:.3e}, relative {:.3e} > 1e-6): omit kappa or fix it",
                        p.s_m,
                        derived,
                        kappa - derived,
                        rel
                    ),
                ));
            }
            p.kappa = derived;
        }
        if let Some(f) = &self.flow {
            p.flow = super::decohesive::Flow::parse(f).ok_or_else(|| {
                SpecError::value(
                    file,
                    &k("flow"),
                    format!("{f:?}"),
                    format!("one of {:?}", super::decohesive::Flow::NAMES),
                )
            })?;
        }
        Ok(Material::Decohesive {
            elastic: el,
            params: p,
        })
    }
}

impl MaterialSpec {
    /// The viscous-plastic branch of [`MaterialSpec::validate`].
    fn validate_vp(
        &self,
        file: &str,
        key: &str,
        base: Option<Material>,
    ) -> Result<Material, SpecError> {
        let k = |name: &str| {
            if key.is_empty() {
                name.to_string()
            } else {
                format!("{key}.{name}")
            }
        };
        let foreign: Vec<&str> = [
            ("youngs_modulus", self.youngs_modulus.is_some()),
            ("poisson_ratio", self.poisson_ratio.is_some()),
            ("bulk_modulus", self.bulk_modulus.is_some()),
            ("shear_modulus", self.shear_modulus.is_some()),
            ("tau_nf", self.tau_nf.is_some()),
            ("tau_sf", self.tau_sf.is_some()),
            ("u0", self.u0.is_some()),
            ("s_m", self.s_m.is_some()),
            ("kappa", self.kappa.is_some()),
            ("fc", self.fc.is_some()),
            ("flow", self.flow.is_some()),
        ]
        .iter()
        .filter(|(_, g)| *g)
        .map(|(n, _)| *n)
        .collect();
        if !foreign.is_empty() {
            return Err(SpecError::invalid(
                file,
                format!(
                    "`{}` = \"viscous-plastic\" takes no elasticity or decohesion keys, got {:?} (its EVP elasticity is set by evp_modulus)",
                    k("model"),
                    foreign
                ),
            ));
        }
        let mut vp = match base {
            Some(Material::ViscousPlastic { vp, .. }) => vp,
            Some(_) => {
                return Err(SpecError::value(
                    file,
                    &k("preset"),
                    format!("{:?}", self.preset.as_deref().unwrap_or("")),
                    "a viscous-plastic preset (\"hibler\") for `model` = \"viscous-plastic\"",
                ));
            }
            None => ViscousPlastic::hibler(),
        };
        if let Some(v) = self.p_star {
            vp.p_star = positive(file, &k("p_star"), v)?;
        }
        if let Some(v) = self.k {
            vp.k = non_negative(file, &k("k"), v)?;
        }
        if let Some(v) = self.eccentricity {
            vp.e = positive(file, &k("eccentricity"), v)?;
        }
        if let Some(v) = self.delta_min {
            vp.delta_min = positive(file, &k("delta_min"), v)?;
        }
        if let Some(v) = self.keep_a {
            vp.keep_a = v;
        }
        if let Some(r) = &self.regularisation {
            vp.regularisation = Regularisation::parse(r).ok_or_else(|| {
                SpecError::value(
                    file,
                    &k("regularisation"),
                    format!("{r:?}"),
                    format!("one of {:?}", Regularisation::NAMES),
                )
            })?;
        }
        if let Some(v) = self.evp_modulus {
            vp.evp_modulus = positive(file, &k("evp_modulus"), v)?;
        }
        if let Some(n) = self.evp_subcycles {
            if !(0..=10_000).contains(&n) {
                return Err(SpecError::value(
                    file,
                    &k("evp_subcycles"),
                    n,
                    "an integer in 0..=10000 (0 = exact integration)",
                ));
            }
            vp.subcycles = n as u32;
        }
        vp.validate()
            .map_err(|m| SpecError::invalid(file, format!("viscous-plastic material: {m}")))?;
        Ok(Material::viscous_plastic(vp))
    }
}

/// Resolves a material given as a TOML value (preset name, file path or inline table) in `file`
/// (whose directory anchors relative paths) under key `key`.
pub fn resolve_material(
    value: &toml::Value,
    file: &Path,
    key: &str,
) -> Result<Material, SpecError> {
    let fname = file.display().to_string();
    match value {
        toml::Value::String(s) => {
            if let Some(m) = Material::preset(s) {
                return Ok(m);
            }
            let p = file.parent().unwrap_or(Path::new(".")).join(s);
            if s.ends_with(".toml") || p.exists() {
                // a material file that cannot be read is named with the key that refers to it
                load_material_file(&p).map_err(|e| match e {
                    SpecError::Io { file: mf, source } => SpecError::value(
                        &fname,
                        key,
                        format!("{s:?}"),
                        format!("cannot read the material file {mf}: {source}"),
                    ),
                    other => other,
                })
            } else {
                Err(SpecError::value(
                    &fname,
                    key,
                    format!("{s:?}"),
                    format!(
                        "a preset ({}) or the path of a material .toml file",
                        Material::PRESETS.join(", ")
                    ),
                ))
            }
        }
        toml::Value::Table(t) => {
            let spec: MaterialSpec =
                toml::Value::Table(t.clone())
                    .try_into()
                    .map_err(|e: toml::de::Error| {
                        SpecError::parse(&fname, format!("in `{key}`: {e}"))
                    })?;
            spec.validate(&fname, key)
        }
        other => Err(SpecError::value(
            &fname,
            key,
            other.to_string(),
            "a preset name, a material file path, or a table",
        )),
    }
}

/// Loads a material TOML file (top-level keys of [`MaterialSpec`]).
pub fn load_material_file(path: &Path) -> Result<Material, SpecError> {
    let fname = path.display().to_string();
    let text = read_text(path)?;
    let spec: MaterialSpec = toml::from_str(&text).map_err(|e| SpecError::parse(&fname, e))?;
    spec.validate(&fname, "")
}

/// Resolves a material named on the command line: a preset name, a file path, or an inline TOML
/// table (`{ preset = "table3", tau_nf = 400.0 }`, the keys of [`MaterialSpec`]).
pub fn material_from_arg(arg: &str) -> Result<Material, SpecError> {
    if let Some(m) = Material::preset(arg) {
        return Ok(m);
    }
    // an inline table, as in scene and path files: `{ preset = "table3", tau_nf = 400.0 }`
    if arg.trim_start().starts_with('{') {
        let v = toml::from_str::<toml::Table>(&format!("material = {arg}"))
            .map_err(|e| SpecError::parse("command line: --material", e))?
            .remove("material")
            .unwrap_or(toml::Value::Boolean(false));
        return resolve_material(&v, Path::new("command line"), "--material");
    }
    let p = Path::new(arg);
    if p.exists() || arg.ends_with(".toml") {
        return load_material_file(p);
    }
    Err(SpecError::value(
        "command line",
        "--material",
        format!("{arg:?}"),
        format!(
            "a preset ({}) or the path of a material .toml file",
            Material::PRESETS.join(", ")
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Material, SpecError> {
        let spec: MaterialSpec = toml::from_str(text).map_err(|e| SpecError::parse("t.toml", e))?;
        spec.validate("t.toml", "")
    }

    #[test]
    fn presets_and_overrides() {
        assert_eq!(
            parse("preset = \"table3\"").unwrap(),
            Material::preset("table3").unwrap()
        );
        let m = parse("preset = \"table3\"\ntau_nf = 250.0").unwrap();
        match m {
            Material::Decohesive { params, .. } => assert_eq!(params.tau_nf, 250.0),
            _ => panic!(),
        }
        let m = parse("bulk_modulus = 11.905e5\nshear_modulus = 3.6765e5").unwrap();
        assert!(matches!(m, Material::Elastic { .. }));
    }

    #[test]
    fn kappa_mismatch_says_by_how_much() {
        let e = parse("preset = \"table3\"\nkappa = 0.07")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("kappa") && e.contains("0.064538521") && e.contains("relative"),
            "{e}"
        );
        // the seed's printed value agrees
        assert!(parse("preset = \"table3\"\nkappa = 0.064538521").is_ok());
    }

    #[test]
    fn bad_values_are_named() {
        let e = parse("preset = \"table3\"\ntau_nf = -3.0")
            .unwrap_err()
            .to_string();
        assert!(e.contains("tau_nf") && e.contains("-3"), "{e}");
        let e = parse("youngs_modulus = 1e6\npoisson_ratio = 0.6")
            .unwrap_err()
            .to_string();
        assert!(e.contains("poisson_ratio") && e.contains("0.6"), "{e}");
        let e = parse("preset = \"table9\"").unwrap_err().to_string();
        assert!(e.contains("table9") && e.contains("table2"), "{e}");
        let e = parse("tau_nff = 1.0").unwrap_err().to_string();
        assert!(e.contains("tau_nff"), "{e}");
        let e = parse("model = \"decohesive\"\ntau_nf = 1.0")
            .unwrap_err()
            .to_string();
        assert!(e.contains("missing"), "{e}");
    }

    #[test]
    fn viscous_plastic_keys() {
        let m = parse("model = \"viscous-plastic\"").unwrap();
        assert_eq!(m, Material::preset("hibler").unwrap());
        let m = parse("preset = \"hibler\"\np_star = 2.75e4\nregularisation = \"kreyscher\"\nevp_subcycles = 120").unwrap();
        match m {
            Material::ViscousPlastic { vp, .. } => {
                assert_eq!(vp.p_star, 2.75e4);
                assert_eq!(vp.regularisation, Regularisation::Kreyscher);
                assert_eq!(vp.subcycles, 120);
            }
            _ => panic!("{m:?}"),
        }
        // round trip through the spec
        let s = MaterialSpec::from_material(&m);
        assert_eq!(s.validate("t.toml", "").unwrap(), m);
        for (text, names) in [
            (
                "model = \"viscous-plastic\"\np_star = -1.0",
                ["p_star", "-1"],
            ),
            (
                "model = \"viscous-plastic\"\ndelta_min = 0.0",
                ["delta_min", "0"],
            ),
            (
                "model = \"viscous-plastic\"\nregularisation = \"foo\"",
                ["foo", "kreyscher"],
            ),
            (
                "model = \"viscous-plastic\"\nevp_subcycles = -2",
                ["evp_subcycles", "-2"],
            ),
            (
                "model = \"viscous-plastic\"\ntau_nf = 3.0",
                ["tau_nf", "viscous-plastic"],
            ),
            (
                "model = \"decohesive\"\np_star = 3.0",
                ["p_star", "viscous-plastic"],
            ),
            (
                "preset = \"table3\"\nmodel = \"viscous-plastic\"",
                ["preset", "hibler"],
            ),
        ] {
            let e = parse(text).unwrap_err().to_string();
            assert!(names.iter().all(|n| e.contains(n)), "{text}: {e}");
            assert!(e.contains("t.toml"), "{e}");
        }
    }
}
