//! Single-point driver: one material point taken along a path of legs with mixed strain/stress
//! control, calling the same [`Material::update`] the MPM calls.
//!
//! # Path file (TOML; every key in `material-tests/README.md`)
//! ```toml
//! name = "uniaxial-tension"   # optional: default the file stem
//! material = "table3"         # preset | material file path | inline table (crate::material::spec)
//! length = 625.0              # regularisation length L of the point (m)
//! compactness = 0.9           # optional, default 1: ice compactness A (-), read by "viscous-plastic"
//! thickness = 2.0             # optional, default 1: ice thickness h (m)
//! [[leg]]
//! duration = 1.0              # s: labels the time axis for the rate-independent models; for the
//!                             # viscous-plastic model it sets the strain rate (de/dt, dt = duration/steps)
//! steps = 200                 # increments in this leg
//! strain = { xx = 1e-3 }      # total strain targets at the leg's end (tensor components, -)
//! stress = { yy = 0.0, xy = 0.0 }   # stress targets at the leg's end (Pa)
//! ```
//! Each of `xx`, `yy`, `xy` is controlled by exactly one of `strain` and `stress` in a leg (giving it in
//! both is an error). A component given in neither is **stress-controlled at 0 Pa** (traction free).
//! Targets are reached linearly over the leg's `steps` increments, starting from the state the previous
//! leg left (strain-controlled components from the current total strain, stress-controlled ones from
//! the current stress).
//!
//! # Mixed control
//! In every increment the strain increments of the strain-controlled components are prescribed; those
//! of the stress-controlled components are the unknowns of `sigma_S(de) = target_S`, where
//! `sigma(de)` is one constitutive update from the state at the start of the increment (a pure
//! function of `de`). It is solved by Newton's method on that sub-block with a forward-difference
//! tangent (as damped least squares, so that a singular tangent gives the minimum-norm step, e.g. on
//! the mechanism a fully open lead leaves under stress control), started from the elastic
//! prediction, with a backtracking line search (a trial increment the constitutive update rejects
//! counts as no improvement); when the Newton direction does not reduce the residual the elastic
//! (chord) sub-block is tried instead. If that does not converge, or its solution makes a cohesive
//! crack fully open, the iteration is repeated from the continuation start (the stress-controlled
//! strain increments of the previous increment of the leg, `continuation`), and its solution is
//! taken if it converges without that jump (the path stays on its branch; a crack that also opens
//! fully from there keeps the elastic start's solution). If neither converges (the first increment
//! of a leg has no continuation start), the increment's size is continued from `2^-6` of it to the
//! whole (`increment_homotopy`; still one update). Tolerance
//! `|sigma_S - target_S| <= 1e-9 Pa + 1e-10 |target|` per component; failing that after
//! [`MAX_MIXED_ITER`] iterations is a typed [`DriverError::MixedControl`].

use crate::error::{SpecError, at_most, finite, read_text};
use crate::material::failure::{self, traction};
use crate::material::substep::{self, SubstepError, Substepping, integrate};
use crate::material::{
    MAX_CRACKS, Material, MaterialError, PointState, decohesive, resolve_material,
};
use crate::tensor::Sym2;
use serde::Deserialize;
use std::path::Path;

/// Iteration limit of the mixed-control solve per increment.
pub const MAX_MIXED_ITER: usize = 60;
/// The mixed-control solve's last resort starts from `2^-HOMOTOPY_HALVINGS` of the increment.
pub const HOMOTOPY_HALVINGS: i32 = 6;

/// Parsed (not yet validated) path file. Unknown keys are errors.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PathSpec {
    pub name: Option<String>,
    pub material: toml::Value,
    pub length: f64,
    pub compactness: Option<f64>,
    pub thickness: Option<f64>,
    pub substep_tolerance: Option<f64>,
    #[serde(default)]
    pub leg: Vec<LegSpec>,
}

/// One leg as written in the file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LegSpec {
    pub duration: f64,
    pub steps: i64,
    pub strain: Option<ComponentsSpec>,
    pub stress: Option<ComponentsSpec>,
}

/// Component targets as written in the file.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ComponentsSpec {
    pub xx: Option<f64>,
    pub yy: Option<f64>,
    pub xy: Option<f64>,
}

/// How one component is driven during a leg, with its target at the leg's end.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Control {
    /// Total strain (tensor component, -).
    Strain(f64),
    /// Stress (Pa).
    Stress(f64),
}

/// A validated leg.
#[derive(Clone, Debug, PartialEq)]
pub struct Leg {
    /// Duration (s, > 0).
    pub duration: f64,
    /// Number of increments (>= 1).
    pub steps: usize,
    /// Control of `[xx, yy, xy]`.
    pub control: [Control; 3],
}

/// A validated single-point path.
#[derive(Clone, Debug, PartialEq)]
pub struct PointPath {
    pub name: String,
    pub material: Material,
    /// Regularisation length L of the point (m).
    pub length: f64,
    /// Ice compactness A (-, in (0, 1]) and thickness h (m) of the point (constant).
    pub compactness: f64,
    pub thickness: f64,
    /// Sub-stepping of every increment (`None`: one update per increment, `substep_tolerance = 0`).
    pub substep: Option<Substepping>,
    pub legs: Vec<Leg>,
}

const COMPONENTS: [&str; 3] = ["xx", "yy", "xy"];
/// Largest strain component a leg may prescribe (-): the models are small-strain.
pub const MAX_STRAIN: f64 = 1.0;
/// Largest stress component a leg may prescribe (Pa).
pub const MAX_STRESS: f64 = 1e10;

impl PathSpec {
    /// Validates into a [`PointPath`]; `file` anchors relative material paths and names errors.
    pub fn validate(&self, file: &Path) -> Result<PointPath, SpecError> {
        let fname = file.display().to_string();
        let material = resolve_material(&self.material, file, "material")?;
        let length = crate::error::positive(&fname, "length", self.length)?;
        let compactness = self.compactness.unwrap_or(1.0);
        if !(compactness.is_finite() && compactness > 0.0 && compactness <= 1.0) {
            return Err(SpecError::value(
                &fname,
                "compactness",
                compactness,
                "must lie in (0, 1]",
            ));
        }
        let thickness = crate::error::positive(&fname, "thickness", self.thickness.unwrap_or(1.0))?;
        let substep = match self.substep_tolerance {
            None => Some(Substepping::DRIVER),
            Some(0.0) => None,
            Some(t) if t.is_finite() && (1e-12..=0.1).contains(&t) => Some(Substepping {
                tolerance: t,
                ..Substepping::DRIVER
            }),
            Some(t) => {
                return Err(SpecError::value(
                    &fname,
                    "substep_tolerance",
                    t,
                    "in [1e-12, 0.1] (local error estimate of a sub-increment, default 1e-5), or 0 for one update per increment",
                ));
            }
        };
        if self.leg.is_empty() {
            return Err(SpecError::invalid(
                &fname,
                "no `[[leg]]` table: a path needs at least one leg (`[[leg]]` with duration, steps, strain and/or stress)",
            ));
        }
        let mut legs = Vec::with_capacity(self.leg.len());
        for (i, l) in self.leg.iter().enumerate() {
            let key = |k: &str| format!("leg[{}].{k}", i + 1);
            crate::error::positive(&fname, &key("duration"), l.duration)?;
            if l.steps < 1 || l.steps > 100_000_000 {
                return Err(SpecError::value(
                    &fname,
                    &key("steps"),
                    l.steps,
                    "an integer in 1..=100000000",
                ));
            }
            let strain = l.strain.clone().unwrap_or_default();
            let stress = l.stress.clone().unwrap_or_default();
            let get = |c: &ComponentsSpec, j: usize| [c.xx, c.yy, c.xy][j];
            let mut control = [Control::Stress(0.0); 3];
            for (j, comp) in COMPONENTS.iter().enumerate() {
                control[j] = match (get(&strain, j), get(&stress, j)) {
                    (Some(e), None) => {
                        let k = key(&format!("strain.{comp}"));
                        let e = finite(&fname, &k, e)?;
                        Control::Strain(at_most(
                            &fname,
                            &k,
                            e,
                            MAX_STRAIN,
                            "|strain| <= 1 (the models are small-strain)",
                        )?)
                    }
                    (None, Some(s)) => {
                        let k = key(&format!("stress.{comp}"));
                        let s = finite(&fname, &k, s)?;
                        Control::Stress(at_most(
                            &fname,
                            &k,
                            s,
                            MAX_STRESS,
                            "|stress| <= 1e10 Pa (sea-ice strengths are 1e2-1e6 Pa)",
                        )?)
                    }
                    (None, None) => Control::Stress(0.0),
                    (Some(e), Some(s)) => {
                        return Err(SpecError::value(
                            &fname,
                            &key(comp),
                            format!("strain {e} and stress {s}"),
                            "each component is controlled by exactly one of `strain` and `stress`",
                        ));
                    }
                };
            }
            legs.push(Leg {
                duration: l.duration,
                steps: l.steps as usize,
                control,
            });
        }
        let name = match &self.name {
            Some(n) if !n.trim().is_empty() && !n.contains(['/', '\\']) => n.clone(),
            Some(n) => {
                return Err(SpecError::value(
                    &fname,
                    "name",
                    format!("{n:?}"),
                    "a non-empty name without path separators",
                ));
            }
            None => file
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "point".into()),
        };
        Ok(PointPath {
            name,
            material,
            length,
            compactness,
            thickness,
            substep,
            legs,
        })
    }
}

impl PointPath {
    /// Reads and validates a path file.
    pub fn load(path: &Path) -> Result<PointPath, SpecError> {
        let text = read_text(path)?;
        Self::parse(&text, path)
    }

    /// Parses and validates path-file text; `file` names it (and anchors relative material paths).
    pub fn parse(text: &str, file: &Path) -> Result<PointPath, SpecError> {
        let spec: PathSpec =
            toml::from_str(text).map_err(|e| SpecError::parse(&file.display().to_string(), e))?;
        spec.validate(file)
    }

    /// A path given as a TOML tree (the keys of a path file; e.g. built from a Python dict),
    /// validated as [`PointPath::parse`] does.
    pub fn from_value(value: toml::Value, file: &Path) -> Result<PointPath, SpecError> {
        let spec: PathSpec = value
            .try_into()
            .map_err(|e| SpecError::parse(&file.display().to_string(), e))?;
        spec.validate(file)
    }
}

/// Errors of a driver run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DriverError {
    #[error("leg {leg}, increment {step}: constitutive update failed: {source}")]
    Material {
        leg: usize,
        step: usize,
        #[source]
        source: MaterialError,
    },
    #[error(
        "leg {leg}, increment {step}: the stress-controlled components did not reach their targets in {iterations} iterations (largest residual {residual:e} Pa) at {at} of the increment, with sub-increments down to the smallest; a stress target beyond what the material can carry (its strength, or the failed point's residual strength) cannot be reached: prescribe strain there instead"
    )]
    MixedControl {
        leg: usize,
        step: usize,
        /// Fraction of the increment reached.
        at: f64,
        iterations: usize,
        residual: f64,
    },
    #[error(
        "leg {leg}, increment {step}: more than {substeps} sub-increments needed (at {at} of the increment) to meet substep_tolerance: raise substep_tolerance or give the leg more steps"
    )]
    Substeps {
        leg: usize,
        step: usize,
        at: f64,
        substeps: u32,
    },
}

/// One row of the history: after an increment (or the initial state).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Record {
    /// Time (s).
    pub time: f64,
    /// Total strain (tensor components).
    pub strain: Sym2,
    pub state: PointState,
    /// Largest failure-function value at the point (see [`point_f`]).
    pub f: f64,
}

/// The largest failure-function value at the point (-): over the live cracks (cohesive cracks with
/// their `f_n`, fully open ones with `f_n = 0`) and, while the point can take another crack, over the
/// directions a new crack may take (`f_n = 1`, at least [`decohesive::MIN_SEPARATION`] from the
/// existing cracks). For a fully open crack with an open gap the value reported is `F_n` at its
/// (zero) tractions, `exp(0) - 1 = 0`. An elastic material reports -1; a viscous-plastic one the
/// ellipse's yield value `((s1+s2+P)/P)^2 + ((s1-s2) e/P)^2 - 1` at the point's compactness (0 on
/// the yield curve, < 0 inside).
pub fn point_f(material: &Material, st: &PointState) -> f64 {
    if let Material::ViscousPlastic { vp, .. } = material {
        let p = st.stress.principal();
        return vp
            .ellipse(st.compactness, st.thickness)
            .yield_value(p.s1, p.s2);
    }
    let Material::Decohesive { params: p, .. } = material else {
        return -1.0; // elastic: never fails
    };
    let mut f = f64::NEG_INFINITY;
    let mut ex = [0.0; MAX_CRACKS];
    let live = st.live_cracks();
    for (i, c) in live.iter().enumerate() {
        ex[i] = c.angle;
        f = f.max(failure::f_n(p, st.stress, c.angle, c.softening(p)));
    }
    if live.len() < MAX_CRACKS
        && let Some((g, _)) = failure::max_over_directions_excluding(
            p,
            st.stress,
            1.0,
            &ex[..live.len()],
            decohesive::MIN_SEPARATION,
        )
    {
        f = f.max(g);
    }
    f
}

fn comp(s: &Sym2, j: usize) -> f64 {
    [s.xx, s.yy, s.xy][j]
}

fn set_comp(s: &mut Sym2, j: usize, v: f64) {
    match j {
        0 => s.xx = v,
        1 => s.yy = v,
        _ => s.xy = v,
    }
}

/// Solves the `n x n` system `a x = b` (n <= 3) by Gaussian elimination with partial pivoting;
/// `None` if singular.
fn solve_small(mut a: [[f64; 3]; 3], mut b: [f64; 3], n: usize) -> Option<[f64; 3]> {
    let scale = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| a[i][j].abs())
        .fold(0.0, f64::max);
    if !(scale > 0.0) {
        return None;
    }
    for k in 0..n {
        let piv = (k..n).max_by(|&i, &j| a[i][k].abs().total_cmp(&a[j][k].abs()))?;
        if a[piv][k].abs() <= 1e-12 * scale {
            return None;
        }
        a.swap(k, piv);
        b.swap(k, piv);
        for i in k + 1..n {
            let m = a[i][k] / a[k][k];
            for j in k..n {
                a[i][j] -= m * a[k][j];
            }
            b[i] -= m * b[k];
        }
    }
    let mut x = [0.0; 3];
    for k in (0..n).rev() {
        let mut s = b[k];
        for j in k + 1..n {
            s -= a[k][j] * x[j];
        }
        x[k] = s / a[k][k];
    }
    Some(x)
}

/// Runs the path; the history starts with the initial (unstressed) state at time 0.
pub fn run(path: &PointPath) -> Result<Vec<Record>, DriverError> {
    let m = &path.material;
    let el = *m.elastic();
    let cmat = el.matrix();
    let mut st = PointState {
        compactness: path.compactness,
        thickness: path.thickness,
        ..Default::default()
    };
    let mut strain = Sym2::ZERO;
    let mut time = 0.0;
    let total: usize = path.legs.iter().map(|l| l.steps).sum();
    let mut hist = Vec::with_capacity(total + 1);
    hist.push(Record {
        time,
        strain,
        state: st,
        f: point_f(m, &st),
    });
    for (li, leg) in path.legs.iter().enumerate() {
        let start_strain = strain;
        let start_stress = st.stress;
        let t0 = time;
        let stress_idx: Vec<usize> = (0..3)
            .filter(|&j| matches!(leg.control[j], Control::Stress(_)))
            .collect();
        // time of one output increment (s): the rate-dependent (viscous-plastic) model's de/dt is
        // the leg's strain change over its duration, whatever the sub-increments
        let dt = leg.duration / leg.steps as f64;
        // strain increment per unit fraction of the leg of the previous (sub-)increment: the
        // continuation start of the mixed-control solve, scaled to the next sub-increment
        let mut prev: Option<Sym2> = None;
        for k in 1..=leg.steps {
            // total strain targets (strain-controlled components) and stress targets at the
            // fraction `frac` of the leg
            let at = |frac: f64| -> (Sym2, [f64; 3]) {
                let mut e = Sym2::ZERO;
                let mut target = [0.0; 3];
                for j in 0..3 {
                    match leg.control[j] {
                        Control::Strain(x) => {
                            let e0 = comp(&start_strain, j);
                            set_comp(&mut e, j, e0 + (x - e0) * frac);
                        }
                        Control::Stress(s) => {
                            let s0 = comp(&start_stress, j);
                            target[j] = s0 + (s - s0) * frac;
                        }
                    }
                }
                (e, target)
            };
            let frac_of = |x: f64| (k as f64 - 1.0 + x) / leg.steps as f64;
            // one sub-increment from `s` (at the fraction `a` of this output increment) to `b`
            let sub = |s: &SubState, a: f64, b: f64| -> Result<SubState, MixedFail> {
                let (fa, fb) = (frac_of(a), frac_of(b));
                let (e, target) = at(fb);
                let mut de = Sym2::ZERO;
                for j in 0..3 {
                    if matches!(leg.control[j], Control::Strain(_)) {
                        set_comp(&mut de, j, comp(&e, j) - comp(&s.strain, j));
                    }
                }
                let w = fb - fa;
                let dts = dt * (b - a);
                if !stress_idx.is_empty() {
                    de = solve_mixed(
                        m,
                        &s.state,
                        de,
                        &stress_idx,
                        &target,
                        dts,
                        path.length,
                        &cmat,
                        s.prev.map(|p| p * w),
                    )?;
                }
                let mut n = s.state;
                m.update(&mut n, de, dts, path.length)
                    .map_err(MixedFail::Material)?;
                if !(n.stress.is_finite() && de.is_finite()) {
                    return Err(MixedFail::Material(MaterialError::NonFinite {
                        what: "stress or strain increment",
                    }));
                }
                Ok(SubState {
                    state: n,
                    strain: s.strain + de,
                    prev: Some(de * (1.0 / w)),
                })
            };
            let start = SubState {
                state: st,
                strain,
                prev,
            };
            let done = match path.substep {
                None => sub(&start, 0.0, 1.0).map_err(|e| (e, 0.0)),
                Some(ctl) => integrate(&start, &ctl, sub, |s0, x, y, _| {
                    let de = y.strain - s0.strain;
                    let mut e =
                        substep::state_error(m, path.length, &s0.state, &x.state, &y.state, de);
                    // the strains of the stress-controlled components, relative to the strain
                    // that changes the stress by the material's stress scale
                    let e_scale = substep::stress_scale(m) / el.e;
                    for &j in &stress_idx {
                        let (a, b) = (comp(&x.strain, j), comp(&y.strain, j));
                        e = e.max((a - b).abs() / (e_scale + b.abs()));
                    }
                    e
                })
                .map(|(s, _)| s)
                .map_err(|e| match e {
                    SubstepError::Update { at, error } => (error, at),
                    SubstepError::TooMany { at, substeps } => (MixedFail::TooMany(substeps), at),
                }),
            };
            let done = done.map_err(|(e, at)| {
                let (leg, step) = (li + 1, k);
                match e {
                    MixedFail::Material(source) => DriverError::Material { leg, step, source },
                    MixedFail::NoConvergence {
                        iterations,
                        residual,
                    } => DriverError::MixedControl {
                        leg,
                        step,
                        at,
                        iterations,
                        residual,
                    },
                    MixedFail::TooMany(substeps) => DriverError::Substeps {
                        leg,
                        step,
                        at,
                        substeps,
                    },
                }
            })?;
            st = done.state;
            strain = done.strain;
            prev = done.prev;
            time = t0 + leg.duration * (k as f64 / leg.steps as f64);
            hist.push(Record {
                time,
                strain,
                state: st,
                f: point_f(m, &st),
            });
        }
    }
    Ok(hist)
}

/// The state [`run`] integrates over an output increment: the point, its total strain and the
/// previous sub-increment's strain increment per unit fraction of the leg.
#[derive(Copy, Clone, Debug)]
struct SubState {
    state: PointState,
    strain: Sym2,
    prev: Option<Sym2>,
}

enum MixedFail {
    Material(MaterialError),
    NoConvergence { iterations: usize, residual: f64 },
    TooMany(u32),
}

/// Finds the strain increments of the stress-controlled components `idx` so that one update from
/// `st` reaches `target` on them; the other components of `de` are prescribed; `dt` (s) is the
/// increment's time step. `prev`: the strain increment of the previous increment of the same leg
/// (its stress-controlled components are the continuation start, see `continuation`).
#[allow(clippy::too_many_arguments)]
fn solve_mixed(
    m: &Material,
    st: &PointState,
    de: Sym2,
    idx: &[usize],
    target: &[f64; 3],
    dt: f64,
    len: f64,
    cmat: &[[f64; 3]; 3],
    prev: Option<Sym2>,
) -> Result<Sym2, MixedFail> {
    let n = idx.len();
    let eval = |de: Sym2| -> Result<[f64; 3], MixedFail> {
        let mut s = *st;
        m.update(&mut s, de, dt, len).map_err(MixedFail::Material)?;
        let mut r = [0.0; 3];
        for (a, &j) in idx.iter().enumerate() {
            r[a] = comp(&s.stress, j) - target[j];
        }
        Ok(r)
    };
    // elastic sub-block C_SS
    let mut css = [[0.0; 3]; 3];
    for (a, &i) in idx.iter().enumerate() {
        for (b, &j) in idx.iter().enumerate() {
            css[a][b] = cmat[i][j];
        }
    }
    // elastic prediction: sigma_S(start) + C_S: de = target_S
    let mut de_el = de;
    {
        let mut rhs = [0.0; 3];
        for (a, &i) in idx.iter().enumerate() {
            let mut s = comp(&st.stress, i);
            for j in 0..3 {
                if !idx.contains(&j) {
                    s += cmat[i][j] * comp(&de, j);
                }
            }
            rhs[a] = target[i] - s;
        }
        if let Some(x) = solve_small(css, rhs, n) {
            for (a, &j) in idx.iter().enumerate() {
                set_comp(&mut de_el, j, x[a]);
            }
        }
    }
    // a crack cohesive at the start of the increment that the update `de` makes fully open
    let breaks = |de: Sym2| -> bool {
        let mut s = *st;
        m.update(&mut s, de, dt, len).is_ok()
            && (0..st.live_cracks().len()).any(|i| !st.cracks[i].broken && s.cracks[i].broken)
    };
    let solve_from = |start: Sym2| -> Result<Sym2, MixedFail> {
        let r = eval(start)?;
        mixed_newton(&eval, start, r, idx, target, &css)
    };
    let from_el = solve_from(de_el);
    let cont = match prev {
        Some(p) if from_el.as_ref().map_or(true, |&d| breaks(d)) => continuation(de_el, p, idx),
        _ => None,
    };
    let res = match cont {
        None => from_el,
        Some(cont) => match (from_el, solve_from(cont)) {
            (Ok(d), Ok(c)) => Ok(if breaks(c) { d } else { c }),
            (Ok(d), Err(_)) => Ok(d),
            (Err(_), Ok(c)) => Ok(c),
            (Err(e), Err(_)) => Err(e),
        },
    };
    res.or_else(|e| increment_homotopy(m, st, de, de_el, idx, target, dt, len, &css).ok_or(e))
}

/// Last resort of the mixed-control solve (neither start converged; e.g. the first increment of a
/// leg, which has no continuation start, when it is large): continuation in the size of the
/// increment. The same single update from `st`, for the fraction `lam` of the prescribed strain
/// increments `de` and of the change of the stress targets, is solved for
/// `lam = 2^-HOMOTOPY_HALVINGS, ..., 1/2, 1`, the first from the elastic prediction (`lam de_el`,
/// linear in `lam`), each further one from the previous fraction's solution scaled by 2. The
/// increment is still one update (the history does not depend on the fractions); `None` if a
/// fraction does not converge.
#[allow(clippy::too_many_arguments)]
fn increment_homotopy(
    m: &Material,
    st: &PointState,
    de: Sym2,
    de_el: Sym2,
    idx: &[usize],
    target: &[f64; 3],
    dt: f64,
    len: f64,
    css: &[[f64; 3]; 3],
) -> Option<Sym2> {
    let mut sol: Option<(f64, Sym2)> = None;
    for k in (0..=HOMOTOPY_HALVINGS).rev() {
        let lam = 0.5f64.powi(k);
        let mut tl = *target;
        let mut start = de * lam;
        for &j in idx {
            if k > 0 {
                let s0 = comp(&st.stress, j);
                tl[j] = s0 + lam * (target[j] - s0);
            }
            let x = match sol {
                Some((l0, s)) => comp(&s, j) * (lam / l0),
                None => comp(&de_el, j) * lam,
            };
            set_comp(&mut start, j, x);
        }
        let eval = |d: Sym2| -> Result<[f64; 3], MixedFail> {
            let mut s = *st;
            m.update(&mut s, d, dt, len).map_err(MixedFail::Material)?;
            let mut r = [0.0; 3];
            for (a, &j) in idx.iter().enumerate() {
                r[a] = comp(&s.stress, j) - tl[j];
            }
            Ok(r)
        };
        let r = eval(start).ok()?;
        sol = Some((lam, mixed_newton(&eval, start, r, idx, &tl, css).ok()?));
    }
    sol.map(|(_, s)| s)
}

/// The continuation start of the mixed-control Newton iteration: the elastic prediction `de_el` with
/// the stress-controlled components `idx` of the previous increment's strain increment `prev`
/// (`None` if that is the elastic prediction itself).
///
/// The elastic prediction ignores the compliance of the cracks. Once a lead carries most of the
/// deformation it lies far from the solution (uniaxial tension of Table 3 near full opening: lateral
/// increment `-nu de_xx` against the solution's `+0.2 de_xx`), in a region where the response need
/// not be smooth or monotone. With [`decohesive::Flow::Dissipative`] a trial that would compress the
/// lead opens it only to `tau_n = 0`, and the rest of the flow rule softens it (`u_c`): `tau_t` then
/// sits near its sliding limit, a nearly perfectly plastic plateau on which the residual norm has a
/// local minimum that is not a root (Newton's method from the elastic start converges to it), or,
/// with little shear, softening without opening raises `F_n` and the lead loses its cohesion, a
/// second solution of the mixed problem (all stresses zero) that is not on the branch the path
/// follows. Within a leg the prescribed increments and the stress-target increments are the same in
/// every increment, so the previous increment's solution is within the change of the tangent over
/// one increment of the new one.
fn continuation(de_el: Sym2, prev: Sym2, idx: &[usize]) -> Option<Sym2> {
    let mut d = de_el;
    for &j in idx {
        set_comp(&mut d, j, comp(&prev, j));
    }
    (d != de_el).then_some(d)
}

/// Newton's method on the stress-controlled sub-block from `de` (residual `r` there): forward-
/// difference tangent as damped least squares, backtracking line search on the largest residual,
/// elastic (chord) sub-block `css` when the Newton direction does not reduce it.
fn mixed_newton(
    eval: &dyn Fn(Sym2) -> Result<[f64; 3], MixedFail>,
    mut de: Sym2,
    mut r: [f64; 3],
    idx: &[usize],
    target: &[f64; 3],
    css: &[[f64; 3]; 3],
) -> Result<Sym2, MixedFail> {
    let n = idx.len();
    let css = *css;
    let norm = |r: &[f64; 3]| r[..n].iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let tol = |r: &[f64; 3]| (0..n).all(|a| r[a].abs() <= 1e-9 + 1e-10 * target[idx[a]].abs());
    let scale_e = |de: &Sym2| de.max_abs().max(1e-9);
    for it in 0..MAX_MIXED_ITER {
        if tol(&r) {
            return Ok(de);
        }
        let r0 = norm(&r);
        // forward-difference tangent of the sub-block
        let h = 1e-7 * scale_e(&de);
        let mut jac = [[0.0; 3]; 3];
        let mut jac_ok = true;
        for (b, &j) in idx.iter().enumerate() {
            let mut d2 = de;
            set_comp(&mut d2, j, comp(&de, j) + h);
            match eval(d2) {
                Ok(r2) => {
                    for a in 0..n {
                        jac[a][b] = (r2[a] - r[a]) / h;
                    }
                }
                Err(_) => jac_ok = false,
            }
        }
        let mut neg = [0.0; 3];
        for a in 0..n {
            neg[a] = -r[a];
        }
        let mut improved = false;
        // Newton direction by damped least squares (J^T J + mu I) dx = -J^T r with a tiny mu: the
        // Newton step where J is well conditioned, the minimum-norm step where it is (nearly)
        // singular (e.g. a fully open lead under stress control leaves a mechanism: the split of the
        // strain between the jumps is then not unique, and the step adds no motion along it)
        let mut jtj = [[0.0; 3]; 3];
        let mut jtr = [0.0; 3];
        let mut trace = 0.0;
        for a in 0..n {
            for b in 0..n {
                jtj[a][b] = (0..n).map(|c| jac[c][a] * jac[c][b]).sum();
            }
            jtr[a] = (0..n).map(|c| jac[c][a] * neg[c]).sum();
            trace += jtj[a][a];
        }
        for a in 0..n {
            jtj[a][a] += 1e-12 * trace / n as f64;
        }
        for (k, (mat, rhs)) in [(jtj, jtr), (css, neg)].into_iter().enumerate() {
            if k == 0 && !(jac_ok && trace > 0.0 && trace.is_finite()) {
                continue;
            }
            let Some(dx) = solve_small(mat, rhs, n) else {
                continue;
            };
            let mut lam = 1.0;
            for _ in 0..30 {
                let mut trial = de;
                for (a, &j) in idx.iter().enumerate() {
                    set_comp(&mut trial, j, comp(&de, j) + lam * dx[a]);
                }
                // a trial the update rejects (e.g. a wild Newton step) counts as no improvement
                let Ok(rt) = eval(trial) else {
                    lam *= 0.5;
                    continue;
                };
                if norm(&rt) < r0 || tol(&rt) {
                    de = trial;
                    r = rt;
                    improved = true;
                    break;
                }
                lam *= 0.5;
            }
            if improved {
                break;
            }
        }
        if !improved {
            return Err(MixedFail::NoConvergence {
                iterations: it + 1,
                residual: r0,
            });
        }
    }
    if tol(&r) {
        Ok(de)
    } else {
        Err(MixedFail::NoConvergence {
            iterations: MAX_MIXED_ITER,
            residual: norm(&r),
        })
    }
}

/// Column names of `history.csv`.
pub fn csv_header() -> Vec<String> {
    let mut h: Vec<String> = [
        "time", "exx", "eyy", "exy", "sxx", "syy", "sxy", "s1", "s2", "F", "cracks",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for i in 1..=MAX_CRACKS {
        for c in ["angle_deg", "un", "ut", "fn", "tn", "tt", "open"] {
            h.push(format!("crack{i}_{c}"));
        }
    }
    h.push("dissipation".into());
    h
}

/// One CSV row of `rec` (columns of [`csv_header`]). Absent cracks are written as zeros.
pub fn csv_row(material: &Material, rec: &Record) -> Vec<f64> {
    let s = rec.state.stress;
    let pr = s.principal();
    let mut row = vec![
        rec.time,
        rec.strain.xx,
        rec.strain.yy,
        rec.strain.xy,
        s.xx,
        s.yy,
        s.xy,
        pr.s1,
        pr.s2,
        if rec.f.is_finite() { rec.f } else { -1.0 },
        rec.state.n_cracks as f64,
    ];
    let p = match material {
        Material::Decohesive { params, .. } => Some(*params),
        _ => None,
    };
    for i in 0..MAX_CRACKS {
        if i < rec.state.n_cracks as usize {
            let c = rec.state.cracks[i];
            let t = traction(s, c.angle);
            let f = p.map(|p| c.softening(&p)).unwrap_or(1.0);
            let open = p.map(|p| c.is_broken(&p)).unwrap_or(false);
            row.extend([
                c.angle.to_degrees(),
                c.un,
                c.ut,
                f,
                t.tn,
                t.tt,
                open as u8 as f64,
            ]);
        } else {
            row.extend([0.0; 7]);
        }
    }
    row.push(rec.state.dissipation());
    row
}

/// Errors of writing the outputs.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// Writes `history.csv` and the figures `stress-strain`, `jumps`, `failure` (SVG and PNG) into `dir`.
pub fn write_outputs(path: &PointPath, hist: &[Record], dir: &Path) -> Result<(), OutputError> {
    use crate::plot::{Chart, Series, lines};
    crate::output::ensure_dir(dir)?;
    let header = csv_header();
    let hdr: Vec<&str> = header.iter().map(|s| s.as_str()).collect();
    crate::output::write_csv(
        &dir.join("history.csv"),
        &hdr,
        hist.iter().map(|r| csv_row(&path.material, r)),
    )?;
    let pts = |f: &dyn Fn(&Record) -> (f64, f64)| hist.iter().map(f).collect::<Vec<_>>();
    lines(
        &dir.join("stress-strain.svg"),
        &format!(
            "{}: stress against strain (L = {} m)",
            path.name, path.length
        ),
        "strain (tensor component, -)",
        "stress (Pa)",
        &[
            Series::line(
                "\u{3c3}_xx against e_xx",
                pts(&|r| (r.strain.xx, r.state.stress.xx)),
            ),
            Series::line(
                "\u{3c3}_yy against e_yy",
                pts(&|r| (r.strain.yy, r.state.stress.yy)),
            ),
            Series::line(
                "\u{3c3}_xy against e_xy",
                pts(&|r| (r.strain.xy, r.state.stress.xy)),
            ),
        ],
    )?;
    let mut jumps = Vec::new();
    for i in 0..MAX_CRACKS {
        if hist.iter().any(|r| r.state.n_cracks as usize > i) {
            let get = |r: &Record, f: fn(&crate::material::Crack) -> f64| {
                if (r.state.n_cracks as usize) > i {
                    f(&r.state.cracks[i])
                } else {
                    0.0
                }
            };
            jumps.push(Series::line(
                format!("crack {} u_n", i + 1),
                pts(&|r| (r.time, get(r, |c| c.un))),
            ));
            jumps.push(Series::line(
                format!("crack {} u_t", i + 1),
                pts(&|r| (r.time, get(r, |c| c.ut))),
            ));
        }
    }
    if jumps.is_empty() {
        jumps.push(Series::line("no crack", pts(&|r| (r.time, 0.0))));
    }
    lines(
        &dir.join("jumps.svg"),
        &format!("{}: displacement jumps", path.name),
        "time (s)",
        "jump (m)",
        &jumps,
    )?;
    let f = Chart::new("", "", "F (-)").with(Series::line(
        "F, the largest at the point",
        pts(&|r| (r.time, if r.f.is_finite() { r.f } else { -1.0 })),
    ));
    let d = Chart::new("", "time (s)", "energy density (J/m\u{b3})").with(Series::line(
        "dissipated by the cracks",
        pts(&|r| (r.time, r.state.dissipation())),
    ));
    crate::plot::Stack {
        title: format!("{}: failure function and dissipation", path.name),
        panels: vec![f, d],
        size: (900, 760),
    }
    .save(&dir.join("failure.svg"))?;
    Ok(())
}
