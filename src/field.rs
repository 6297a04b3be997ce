//! Prescribed fields of a scene: scalar fields of space (the ice's initial thickness and
//! concentration) and vector fields of space and time (wind, ocean current).
//!
//! Input in two layers: a field is given in the scene as a TOML value (a number or an array for a
//! uniform field, or a table) and validated by [`ScalarField::from_toml`] /
//! [`VectorField::from_toml`] into the typed field; every error names the file, the key, the value
//! and what is allowed. Evaluation is pure and allocation-free: `at(x, y)` / `at(x, y, t)` with x, y
//! in m and t in s (the run's time, from 0).
//!
//! **Scalar fields** (`ScalarField`):
//! - `Constant(c)`: `thickness = 0.3`;
//! - `Sines`: `f(x, y) = mean + sum_k a_k sin(kx_k x + ky_k y + phi_k)`, written
//!   `thickness = { mean = 0.3, sines = [[0.005, 6e-5, 0.0, 0.0], [0.005, 0.0, 3e-5, 0.0]] }`
//!   (`[a (unit of the field), kx (rad/m), ky (rad/m), phi (rad)]`). The Mehlmann et al. (2021)
//!   box-test thickness `h = 0.3 + 0.005 (sin(6e-5 x) + sin(3e-5 y))` m is exactly that example
//!   ([`ScalarField::mehlmann2021_thickness`]); `{ preset = "mehlmann2021-thickness" }` names it.
//!
//! **Vector fields** (`VectorField`, m/s):
//! - `Uniform(v)`: `[vx, vy]`;
//! - `Vortex`: a vortex about a centre moving at a constant velocity,
//!   `c(t) = c_0 + v_c t`, `r = (x, y) - c(t)`, `rho = |r|`,
//!   `u(x, y, t) = S(rho) R(angle) r / rho`, `R(angle)` the counter-clockwise rotation: `angle` =
//!   90 deg is counter-clockwise (cyclonic for f > 0) circulation, -90 deg clockwise, 180 deg pure
//!   inflow, 90 deg < angle < 180 deg an inward (convergent) spiral. Speed profiles `S(rho)`:
//!   `SolidBody { rate }`: `S = rate rho` (rate in 1/s); `PeakedExp { max_speed, radius }`:
//!   `S = max_speed (rho/R) exp(1 - rho/R)`, largest (`max_speed`) at `rho = R`.
//!
//! The Mehlmann et al. (2021) forcing (also neXtSIM-DG's `BenchmarkAtmosphere` /
//! `BenchmarkOcean` and ClimaSeaIce.jl's `ice_advected_by_anticyclone.jl`), L = 512 km:
//! - wind `u_a = -s v_a (cos72 (x-c) + sin72 (y-c))`, `v_a = -s v_a (-sin72 (x-c) + cos72 (y-c))`,
//!   `s = (e/100) exp(-rho/100 km) 1e-3` 1/m, `v_a = 30/e` m/s, `c(t) = 256 km + 51.2 km t/day` on the
//!   diagonal. That is `-s v_a R(-72 deg) r = s v_a rho R(108 deg) r/rho`: a `PeakedExp` vortex with
//!   `max_speed = v_a = 30/e = 11.036 m/s` at `R = 100 km` (`s v_a rho = 30 (rho/R) exp(-rho/R)`),
//!   `angle = 108 deg` (counter-clockwise with 18 deg inflow: a convergent cyclone for f > 0),
//!   centre moving at 51.2 km/day = 0.5926 m/s along x and y ([`VectorField::mehlmann2021_wind`]);
//! - ocean `u_o = v_o (2y/L - 1)`, `v_o = v_o (1 - 2x/L)`, v_o = 0.01 m/s: `(2 v_o/L) R(-90 deg) r`
//!   about the box centre, a clockwise (anticyclonic for f > 0) solid-body gyre of rate
//!   `2 v_o / L = 3.906e-8` 1/s ([`VectorField::mehlmann2021_ocean`]).

use crate::error::SpecError;

/// One term `a sin(kx x + ky y + phi)` of [`ScalarField::Sines`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct SineTerm {
    /// Amplitude (unit of the field).
    pub amplitude: f64,
    /// Wavenumber along x (rad/m).
    pub kx: f64,
    /// Wavenumber along y (rad/m).
    pub ky: f64,
    /// Phase (rad).
    pub phase: f64,
}

/// A scalar field of space.
#[derive(Clone, Debug, PartialEq)]
pub enum ScalarField {
    Constant(f64),
    /// `mean + sum_k a_k sin(kx_k x + ky_k y + phi_k)`.
    Sines {
        mean: f64,
        terms: Vec<SineTerm>,
    },
}

impl ScalarField {
    /// Value at `(x, y)` (m).
    #[inline]
    pub fn at(&self, x: f64, y: f64) -> f64 {
        match self {
            ScalarField::Constant(c) => *c,
            ScalarField::Sines { mean, terms } => {
                mean + terms
                    .iter()
                    .map(|t| t.amplitude * (t.kx * x + t.ky * y + t.phase).sin())
                    .sum::<f64>()
            }
        }
    }

    /// Bounds `(min, max)` that every value lies in: `mean -+ sum |a_k|` (attained when the
    /// phases line up; a sufficient range check that needs no sampling).
    pub fn bounds(&self) -> (f64, f64) {
        match self {
            ScalarField::Constant(c) => (*c, *c),
            ScalarField::Sines { mean, terms } => {
                let s: f64 = terms.iter().map(|t| t.amplitude.abs()).sum();
                (mean - s, mean + s)
            }
        }
    }

    /// The Mehlmann et al. (2021) box-test thickness `0.3 + 0.005 (sin(6e-5 x) + sin(3e-5 y))` m.
    pub fn mehlmann2021_thickness() -> ScalarField {
        ScalarField::Sines {
            mean: 0.3,
            terms: vec![
                SineTerm {
                    amplitude: 0.005,
                    kx: 6e-5,
                    ky: 0.0,
                    phase: 0.0,
                },
                SineTerm {
                    amplitude: 0.005,
                    kx: 0.0,
                    ky: 3e-5,
                    phase: 0.0,
                },
            ],
        }
    }

    /// Names accepted by `preset = "..."`.
    pub const PRESETS: &'static [&'static str] = &["mehlmann2021-thickness"];

    /// Validates a scene value (`key` names it in errors): a number, or a table
    /// `{ mean = M, sines = [[a, kx, ky, phi], ...] }` or `{ preset = NAME }`. Every value the field
    /// can take (its [`ScalarField::bounds`]) must pass `ok`; `range` says what is allowed (e.g.
    /// "in (0, 1]") and `unit` names the unit in errors.
    pub fn from_toml(
        file: &str,
        key: &str,
        v: &toml::Value,
        ok: impl Fn(f64) -> bool,
        range: &str,
        unit: &str,
    ) -> Result<ScalarField, SpecError> {
        let allowed = format!(
            "a number {range}, or a table {{ mean = M, sines = [[a, kx, ky, phase], ...] }} (a in {unit}, kx and ky in rad/m, phase in rad) or {{ preset = \"mehlmann2021-thickness\" }}"
        );
        let field = match v {
            toml::Value::Float(x) => ScalarField::Constant(*x),
            toml::Value::Integer(i) => ScalarField::Constant(*i as f64),
            toml::Value::Table(t) => {
                for k in t.keys() {
                    if !["mean", "sines", "preset"].contains(&k.as_str()) {
                        return Err(SpecError::value(
                            file,
                            &format!("{key}.{k}"),
                            t[k].to_string(),
                            format!(
                                "unknown key; a field table has `mean` and `sines`, or `preset` ({allowed})"
                            ),
                        ));
                    }
                }
                if let Some(p) = t.get("preset") {
                    if t.len() > 1 {
                        return Err(SpecError::value(
                            file,
                            &format!("{key}.preset"),
                            p.to_string(),
                            "a preset stands alone (no `mean` or `sines` beside it)",
                        ));
                    }
                    match p.as_str() {
                        Some("mehlmann2021-thickness") => ScalarField::mehlmann2021_thickness(),
                        _ => {
                            return Err(SpecError::value(
                                file,
                                &format!("{key}.preset"),
                                p.to_string(),
                                format!("one of {:?}", ScalarField::PRESETS),
                            ));
                        }
                    }
                } else {
                    let mean = match t.get("mean") {
                        Some(m) => number(file, &format!("{key}.mean"), m)?,
                        None => {
                            return Err(SpecError::value(
                                file,
                                key,
                                v.to_string(),
                                format!("missing `mean`: {allowed}"),
                            ));
                        }
                    };
                    let mut terms = Vec::new();
                    if let Some(s) = t.get("sines") {
                        let arr = s.as_array().ok_or_else(|| {
                            SpecError::value(
                                file,
                                &format!("{key}.sines"),
                                s.to_string(),
                                "an array of [amplitude, kx (rad/m), ky (rad/m), phase (rad)]",
                            )
                        })?;
                        for (i, term) in arr.iter().enumerate() {
                            let k = format!("{key}.sines[{i}]");
                            let nums = numbers(file, &k, term, 4)?;
                            terms.push(SineTerm {
                                amplitude: nums[0],
                                kx: nums[1],
                                ky: nums[2],
                                phase: nums[3],
                            });
                        }
                    }
                    ScalarField::Sines { mean, terms }
                }
            }
            other => {
                return Err(SpecError::value(
                    file,
                    key,
                    other.to_string(),
                    format!("invalid type: expected {allowed}"),
                ));
            }
        };
        let (a, b) = field.bounds();
        if !(a.is_finite() && b.is_finite() && ok(a) && ok(b)) {
            let what = if a == b {
                format!("must be {range}")
            } else {
                format!("the field's values (from {a:e} to {b:e} {unit}) must all be {range}")
            };
            return Err(SpecError::value(file, key, v.to_string(), what));
        }
        Ok(field)
    }
}

/// Radial speed profile of a [`Vortex`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum VortexProfile {
    /// `S = rate rho` (rate in 1/s, >= 0).
    SolidBody { rate: f64 },
    /// `S = max_speed (rho/R) exp(1 - rho/R)`: 0 at the centre, `max_speed` (m/s) at `rho = R` (m).
    PeakedExp { max_speed: f64, radius: f64 },
}

/// A vortex about a moving centre (see the module docs).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Vortex {
    /// Centre at t = 0 (m).
    pub centre: [f64; 2],
    /// Velocity of the centre (m/s).
    pub centre_velocity: [f64; 2],
    pub profile: VortexProfile,
    /// Direction of the flow: the outward radius rotated counter-clockwise by this angle (rad).
    pub angle: f64,
}

impl Vortex {
    /// Velocity (m/s) at `(x, y)` (m) and time `t` (s).
    #[inline]
    pub fn at(&self, x: f64, y: f64, t: f64) -> [f64; 2] {
        let rx = x - (self.centre[0] + self.centre_velocity[0] * t);
        let ry = y - (self.centre[1] + self.centre_velocity[1] * t);
        // S(rho)/rho, finite at the centre
        let g = match self.profile {
            VortexProfile::SolidBody { rate } => rate,
            VortexProfile::PeakedExp { max_speed, radius } => {
                let rho = rx.hypot(ry);
                max_speed / radius * (1.0 - rho / radius).exp()
            }
        };
        let (s, c) = self.angle.sin_cos();
        [g * (c * rx - s * ry), g * (s * rx + c * ry)]
    }

    /// Largest speed anywhere (m/s), `None` if unbounded (solid body).
    pub fn max_speed(&self) -> Option<f64> {
        match self.profile {
            VortexProfile::SolidBody { rate } => (rate == 0.0).then_some(0.0),
            VortexProfile::PeakedExp { max_speed, .. } => Some(max_speed),
        }
    }
}

/// A vector field of space and time (m/s).
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum VectorField {
    Uniform([f64; 2]),
    Vortex(Vortex),
}

/// One day (s).
pub const DAY: f64 = 86_400.0;
/// Side of the Mehlmann et al. (2021) box (m).
pub const MEHLMANN_L: f64 = 512_000.0;

impl VectorField {
    /// Value (m/s) at `(x, y)` (m) and time `t` (s).
    #[inline]
    pub fn at(&self, x: f64, y: f64, t: f64) -> [f64; 2] {
        match self {
            VectorField::Uniform(v) => *v,
            VectorField::Vortex(w) => w.at(x, y, t),
        }
    }

    /// Does the field change with time?
    pub fn is_steady(&self) -> bool {
        match self {
            VectorField::Uniform(_) => true,
            VectorField::Vortex(w) => w.centre_velocity == [0.0; 2],
        }
    }

    /// Does the field change with position?
    pub fn is_uniform(&self) -> bool {
        matches!(self, VectorField::Uniform(_))
    }

    /// The Mehlmann et al. (2021) wind: centre `(256, 256) km + 51.2 km/day t`, peak speed
    /// `30/e` m/s at 100 km, angle 108 deg (= `-R(-72 deg)`).
    pub fn mehlmann2021_wind() -> VectorField {
        let vc = 0.1 * MEHLMANN_L / DAY;
        VectorField::Vortex(Vortex {
            centre: [0.5 * MEHLMANN_L; 2],
            centre_velocity: [vc, vc],
            profile: VortexProfile::PeakedExp {
                max_speed: 30.0 / std::f64::consts::E,
                radius: 100_000.0,
            },
            angle: 108f64.to_radians(),
        })
    }

    /// The Mehlmann et al. (2021) ocean: `v_o (2y/L - 1, 1 - 2x/L)`, v_o = 0.01 m/s, L = 512 km.
    pub fn mehlmann2021_ocean() -> VectorField {
        VectorField::Vortex(Vortex {
            centre: [0.5 * MEHLMANN_L; 2],
            centre_velocity: [0.0; 2],
            profile: VortexProfile::SolidBody {
                rate: 2.0 * 0.01 / MEHLMANN_L,
            },
            angle: -std::f64::consts::FRAC_PI_2,
        })
    }

    /// Names accepted by `type = "..."`.
    pub const TYPES: &'static [&'static str] = &[
        "uniform",
        "vortex",
        "mehlmann2021-wind",
        "mehlmann2021-ocean",
    ];

    /// Validates a scene value (`key` names it in errors): `[vx, vy]` (uniform), or a table with
    /// `type`: `"uniform"` (`value = [vx, vy]`), `"vortex"` (`centre = [x, y]` m,
    /// `centre_velocity = [u, v]` m/s (default 0), `angle_deg`, and either `rate` (1/s, solid body)
    /// or `max_speed` (m/s) with `radius` (m)), `"mehlmann2021-wind"`, `"mehlmann2021-ocean"`.
    pub fn from_toml(file: &str, key: &str, v: &toml::Value) -> Result<VectorField, SpecError> {
        let allowed = "[vx, vy] (m/s), or a table with `type` = \"uniform\" (value = [vx, vy]), \"vortex\" (centre = [x, y] m, centre_velocity = [u, v] m/s, angle_deg, and rate (1/s) or max_speed (m/s) with radius (m)), \"mehlmann2021-wind\" or \"mehlmann2021-ocean\"";
        let t = match v {
            toml::Value::Array(_) => {
                let n = numbers(file, key, v, 2)?;
                return Ok(VectorField::Uniform([n[0], n[1]]));
            }
            toml::Value::Table(t) => t,
            other => return Err(SpecError::value(file, key, other.to_string(), allowed)),
        };
        let kind = match t.get("type").and_then(|x| x.as_str()) {
            Some(s) => s,
            None => {
                return Err(SpecError::value(
                    file,
                    &format!("{key}.type"),
                    t.get("type")
                        .map_or("(missing)".to_string(), |x| x.to_string()),
                    format!("one of {:?}", VectorField::TYPES),
                ));
            }
        };
        let keys: &[&str] = match kind {
            "uniform" => &["type", "value"],
            "vortex" => &[
                "type",
                "centre",
                "centre_velocity",
                "angle_deg",
                "rate",
                "max_speed",
                "radius",
            ],
            "mehlmann2021-wind" | "mehlmann2021-ocean" => &["type"],
            other => {
                return Err(SpecError::value(
                    file,
                    &format!("{key}.type"),
                    format!("{other:?}"),
                    format!("one of {:?}", VectorField::TYPES),
                ));
            }
        };
        for k in t.keys() {
            if !keys.contains(&k.as_str()) {
                return Err(SpecError::value(
                    file,
                    &format!("{key}.{k}"),
                    t[k].to_string(),
                    format!("unknown key for type = {kind:?}; allowed: {keys:?}"),
                ));
            }
        }
        let get = |k: &str| t.get(k).map(|x| (format!("{key}.{k}"), x));
        let need = |k: &str| {
            get(k).ok_or_else(|| {
                SpecError::value(
                    file,
                    &format!("{key}.{k}"),
                    "(missing)",
                    format!("required for type = {kind:?}"),
                )
            })
        };
        Ok(match kind {
            "uniform" => {
                let (k, x) = need("value")?;
                let n = numbers(file, &k, x, 2)?;
                VectorField::Uniform([n[0], n[1]])
            }
            "mehlmann2021-wind" => VectorField::mehlmann2021_wind(),
            "mehlmann2021-ocean" => VectorField::mehlmann2021_ocean(),
            _ => {
                let (k, x) = need("centre")?;
                let c = numbers(file, &k, x, 2)?;
                let vc = match get("centre_velocity") {
                    Some((k, x)) => numbers(file, &k, x, 2)?,
                    None => vec![0.0, 0.0],
                };
                let (k, x) = need("angle_deg")?;
                let angle = number(file, &k, x)?.to_radians();
                let profile = match (get("rate"), get("max_speed"), get("radius")) {
                    (Some((k, x)), None, None) => {
                        let rate = number(file, &k, x)?;
                        if rate < 0.0 {
                            return Err(SpecError::value(
                                file,
                                &k,
                                rate,
                                "must be >= 0 (1/s): the sense of rotation is set by angle_deg",
                            ));
                        }
                        VortexProfile::SolidBody { rate }
                    }
                    (None, Some((km, m)), Some((kr, r))) => {
                        let max_speed = number(file, &km, m)?;
                        if max_speed < 0.0 {
                            return Err(SpecError::value(
                                file,
                                &km,
                                max_speed,
                                "must be >= 0 (m/s): the direction is set by angle_deg",
                            ));
                        }
                        let radius = crate::error::positive(file, &kr, number(file, &kr, r)?)?;
                        VortexProfile::PeakedExp { max_speed, radius }
                    }
                    _ => {
                        return Err(SpecError::value(
                            file,
                            key,
                            v.to_string(),
                            "a vortex needs either `rate` (1/s, solid body) or both `max_speed` (m/s) and `radius` (m)",
                        ));
                    }
                };
                VectorField::Vortex(Vortex {
                    centre: [c[0], c[1]],
                    centre_velocity: [vc[0], vc[1]],
                    profile,
                    angle,
                })
            }
        })
    }
}

/// A finite number (float or integer) at `key`.
fn number(file: &str, key: &str, v: &toml::Value) -> Result<f64, SpecError> {
    let x = match v {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(i) => *i as f64,
        other => {
            return Err(SpecError::value(file, key, other.to_string(), "a number"));
        }
    };
    crate::error::finite(file, key, x)
}

/// An array of exactly `n` finite numbers at `key`.
fn numbers(file: &str, key: &str, v: &toml::Value, n: usize) -> Result<Vec<f64>, SpecError> {
    let arr = v.as_array().filter(|a| a.len() == n).ok_or_else(|| {
        SpecError::value(file, key, v.to_string(), format!("an array of {n} numbers"))
    })?;
    arr.iter()
        .enumerate()
        .map(|(i, x)| number(file, &format!("{key}[{i}]"), x))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn val(s: &str) -> toml::Value {
        toml::from_str::<toml::Table>(&format!("v = {s}")).unwrap()["v"].clone()
    }

    /// The issue's formulas, written out independently of the vortex form.
    fn issue_wind(x: f64, y: f64, t: f64) -> [f64; 2] {
        let e = std::f64::consts::E;
        let c = 256e3 + 51.2e3 * t / 86400.0;
        let r = ((x - c).powi(2) + (y - c).powi(2)).sqrt();
        let s = e / 100.0 * (-r / 100e3).exp() * 1e-3;
        let va = 30.0 / e;
        let (c72, s72) = (72f64.to_radians().cos(), 72f64.to_radians().sin());
        [
            -s * va * (c72 * (x - c) + s72 * (y - c)),
            -s * va * (-s72 * (x - c) + c72 * (y - c)),
        ]
    }

    fn issue_ocean(x: f64, y: f64) -> [f64; 2] {
        let (vo, l) = (0.01, 512e3);
        [vo * (2.0 * y / l - 1.0), vo * (1.0 - 2.0 * x / l)]
    }

    #[test]
    fn mehlmann_fields_match_the_issue_formulas() {
        let w = VectorField::mehlmann2021_wind();
        let o = VectorField::mehlmann2021_ocean();
        let pts = [
            (0.0, 0.0),
            (256e3, 256e3),
            (356e3, 256e3),
            (100e3, 400e3),
            (512e3, 512e3),
            (300e3, 17e3),
        ];
        for &(x, y) in &pts {
            for t in [0.0, 3600.0, 86400.0, 172800.0] {
                let (a, b) = (w.at(x, y, t), issue_wind(x, y, t));
                for k in 0..2 {
                    assert!(
                        (a[k] - b[k]).abs() <= 1e-12 * (1.0 + b[k].abs()),
                        "{x} {y} {t}"
                    );
                }
            }
            let (a, b) = (o.at(x, y, 1e5), issue_ocean(x, y));
            for k in 0..2 {
                assert!((a[k] - b[k]).abs() <= 1e-15, "{x} {y}");
            }
        }
        // the wind's peak: 30/e m/s, 100 km from the centre, at any time
        let t = 86400.0;
        let c = 256e3 + 51.2e3;
        let peak = w.at(c + 100e3, c, t);
        assert!((peak[0].hypot(peak[1]) - 30.0 / std::f64::consts::E).abs() < 1e-12);
        // east of the centre the wind blows north and slightly west: counter-clockwise, inflow
        assert!(peak[1] > 0.0 && peak[0] < 0.0);
        // the centre is calm; the ocean turns clockwise (north of the centre it flows east)
        assert_eq!(w.at(c, c, t), [0.0, 0.0]);
        assert!(o.at(256e3, 400e3, 0.0)[0] > 0.0);
        assert!(!w.is_steady() && o.is_steady());
    }

    #[test]
    fn vector_fields_parse_and_refuse_bad_input_by_key() {
        let f = "s.toml";
        assert_eq!(
            VectorField::from_toml(f, "k", &val("[1.0, -2]")).unwrap(),
            VectorField::Uniform([1.0, -2.0])
        );
        assert_eq!(
            VectorField::from_toml(f, "k", &val("{ type = \"mehlmann2021-wind\" }")).unwrap(),
            VectorField::mehlmann2021_wind()
        );
        // the Mehlmann ocean written as a generic vortex
        let o = VectorField::from_toml(
            f,
            "k",
            &val("{ type = \"vortex\", centre = [256e3, 256e3], angle_deg = -90, rate = 3.90625e-8 }"),
        )
        .unwrap();
        let (a, b) = (o.at(10e3, 70e3, 0.0), issue_ocean(10e3, 70e3));
        assert!((a[0] - b[0]).abs() < 1e-15 && (a[1] - b[1]).abs() < 1e-15);
        for (text, key) in [
            ("[1.0]", "k"),
            ("\"west\"", "k"),
            ("{ type = \"tornado\" }", "k.type"),
            ("{ type = \"uniform\", value = [1.0, nan] }", "k.value[1]"),
            ("{ type = \"uniform\" }", "k.value"),
            (
                "{ type = \"vortex\", centre = [0, 0], angle_deg = 90 }",
                "k",
            ),
            (
                "{ type = \"vortex\", centre = [0, 0], angle_deg = 90, max_speed = 5, radius = 0 }",
                "k.radius",
            ),
            (
                "{ type = \"vortex\", centre = [0, 0], angle_deg = 90, rate = -1 }",
                "k.rate",
            ),
            ("{ type = \"mehlmann2021-wind\", speed = 3 }", "k.speed"),
        ] {
            let e = VectorField::from_toml(f, "k", &val(text))
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("s.toml: key `") && e.contains(&format!("`{key}`")),
                "{text}: {e}"
            );
            assert!(!e.contains('\n'), "{e}");
        }
    }

    #[test]
    fn scalar_fields_evaluate_and_check_their_range() {
        let f = "s.toml";
        let h = ScalarField::from_toml(
            f,
            "ice.0.thickness",
            &val("{ mean = 0.3, sines = [[0.005, 6e-5, 0.0, 0.0], [0.005, 0, 3e-5, 0]] }"),
            |v| (1e-6..=1e4).contains(&v),
            "in [1e-6, 1e4] m",
            "m",
        )
        .unwrap();
        assert_eq!(h, ScalarField::mehlmann2021_thickness());
        for (x, y) in [(0.0f64, 0.0f64), (1e4, 2e5), (5.12e5, 3.3e5)] {
            let want = 0.3 + 0.005 * ((6e-5 * x).sin() + (3e-5 * y).sin());
            assert!((h.at(x, y) - want).abs() < 1e-15);
        }
        assert_eq!(h.bounds(), (0.29, 0.31));
        assert_eq!(
            ScalarField::from_toml(f, "k", &val("2"), |v| v >= 0.0, "in [0, inf) m", "m").unwrap(),
            ScalarField::Constant(2.0)
        );
        assert_eq!(
            ScalarField::from_toml(
                f,
                "k",
                &val("{ preset = \"mehlmann2021-thickness\" }"),
                |v| v >= 0.0,
                "in [0, inf) m",
                "m"
            )
            .unwrap(),
            h
        );
        // a field that can leave the range, wrong keys and wrong types are errors naming the key
        for (text, key) in [
            ("{ mean = 0.5, sines = [[0.6, 1e-5, 0, 0]] }", "k"),
            ("-1.0", "k"),
            ("{ mean = 0.5, cosines = [] }", "k.cosines"),
            ("{ sines = [] }", "k"),
            ("{ mean = 0.5, sines = [[0.1, 1e-5, 0]] }", "k.sines[0]"),
            ("{ preset = \"flat\" }", "k.preset"),
            (
                "{ preset = \"mehlmann2021-thickness\", mean = 1 }",
                "k.preset",
            ),
            ("[0.3]", "k"),
        ] {
            let e = ScalarField::from_toml(
                f,
                "k",
                &val(text),
                |v| v > 0.0 && v <= 1.0,
                "in (0, 1]",
                "-",
            )
            .unwrap_err()
            .to_string();
            assert!(
                e.starts_with("s.toml: key `") && e.contains(&format!("`{key}`")),
                "{text}: {e}"
            );
        }
    }
}
