//! Calibration of the decohesive strengths (`tau_nf`, `tau_sf`, `f'_c`, optionally `s_m`) to a
//! target failure surface, by Levenberg-Marquardt (the `levenberg-marquardt` crate) on the radial
//! misfit in the principal stress plane.
//!
//! Every target reduces to rays: a loading direction `beta`, a target radius `r_t` (Pa) and a weight
//! `w`. The residual of a ray is `sqrt(w) (r_model(beta) - r_t) / r_t`, with `r_model` the distance to
//! `max_n F_n = 0` ([`crate::envelope::failure_radius`]). Every parameter is bounded ([`bounds`]:
//! the strengths to [`STRENGTH_RANGE`] and to within [`TARGET_FACTOR`] of the targets, `s_m` to
//! [`SM_RANGE`]) and fitted as `x` with `ln v = ln lo + (ln hi - ln lo) / (1 + exp(-x))` (for `s_m`,
//! `v = s_m - 1`), so it stays inside its bounds. `kappa` always follows `s_m`
//! (`s_m^2 (1 - exp(-kappa)) = 1`). A fit whose parameter ends at a bound, or that leaves a target
//! of an exactly determined problem unreached, is reported by [`Fit::unreachable`].

use crate::envelope::{Strengths, default_r_max, failure_radius};
use crate::material::DecohesiveParams;
use crate::material::viscous_plastic::Ellipse;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra::{DMatrix, DVector, Dyn, Owned};
use rayon::prelude::*;
use std::path::Path;

/// A parameter that can be fitted.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Param {
    TauNf,
    TauSf,
    Fc,
    Sm,
}

impl Param {
    pub fn parse(s: &str) -> Option<Param> {
        Some(match s.trim() {
            "tau_nf" => Param::TauNf,
            "tau_sf" => Param::TauSf,
            "fc" => Param::Fc,
            "sm" | "s_m" => Param::Sm,
            _ => return None,
        })
    }
    pub fn name(&self) -> &'static str {
        match self {
            Param::TauNf => "tau_nf",
            Param::TauSf => "tau_sf",
            Param::Fc => "fc",
            Param::Sm => "s_m",
        }
    }
    fn get(&self, p: &DecohesiveParams) -> f64 {
        match self {
            Param::TauNf => p.tau_nf,
            Param::TauSf => p.tau_sf,
            Param::Fc => p.fc,
            Param::Sm => p.s_m,
        }
    }
    fn set(&self, p: &mut DecohesiveParams, v: f64) {
        match self {
            Param::TauNf => p.tau_nf = v,
            Param::TauSf => p.tau_sf = v,
            Param::Fc => p.fc = v,
            Param::Sm => {
                p.s_m = v;
                p.kappa = DecohesiveParams::kappa_from_sm(v);
            }
        }
    }
}

/// One target ray.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Ray {
    /// Loading direction (rad).
    pub beta: f64,
    /// Target distance from the origin (Pa).
    pub radius: f64,
    pub weight: f64,
}

impl Ray {
    /// The ray through the principal stress point `(s1, s2)`.
    pub fn through(s1: f64, s2: f64, weight: f64) -> Ray {
        Ray {
            beta: s2.atan2(s1),
            radius: s1.hypot(s2),
            weight,
        }
    }
}

/// Smallest failure-stress magnitude `|(sigma1, sigma2)|` (Pa) a calibration target may have.
/// Sea-ice strengths are of order 1e2..1e6 Pa; below a milli-pascal a target is a unit error or
/// noise, and the relative radial misfit `(r_model - r_t) / r_t` is no longer meaningful.
pub const MIN_TARGET_STRESS: f64 = 1e-3;
/// Largest failure-stress magnitude (Pa) of a calibration target: 1 GPa, far above any ice
/// strength (and above the elastic modulus of Table 1), well inside f64 range for the fit and the
/// figure.
pub const MAX_TARGET_STRESS: f64 = 1e9;

/// Physical range of a fitted strength `tau_nf`, `tau_sf`, `f'_c` (Pa): from 1 Pa (pack ice
/// weakened by leads fails at 1e2 Pa) to 10 MPa (above laboratory compressive strengths of sea
/// ice, a few MPa).
pub const STRENGTH_RANGE: (f64, f64) = (1.0, 1e7);
/// Range of a fitted shear magnification `s_m` (-): `kappa` from 3.9 down to 1e-4.
pub const SM_RANGE: (f64, f64) = (1.01, 100.0);
/// A fitted strength stays within this factor of the targets' stress magnitudes: a strength 100
/// times beyond every target no longer shapes the surface near them (e.g. `f'_c` so large that the
/// compressive cap is gone), so a fit running there has no finite answer.
pub const TARGET_FACTOR: f64 = 100.0;

/// Bounds `(lo, hi)` of a fitted parameter for the targets `rays`: [`SM_RANGE`] for `s_m`; for a
/// strength [`STRENGTH_RANGE`] narrowed to `[r_min / TARGET_FACTOR, TARGET_FACTOR r_max]` with
/// `r_min`, `r_max` the smallest and largest target stress magnitudes (Pa).
pub fn bounds(prm: Param, rays: &[Ray]) -> (f64, f64) {
    if prm == Param::Sm {
        return SM_RANGE;
    }
    let rmin = rays.iter().map(|r| r.radius).fold(f64::INFINITY, f64::min);
    let rmax = rays.iter().map(|r| r.radius).fold(0.0, f64::max);
    let lo = STRENGTH_RANGE.0.max(rmin / TARGET_FACTOR);
    let hi = STRENGTH_RANGE.1.min(TARGET_FACTOR * rmax);
    if lo < hi { (lo, hi) } else { STRENGTH_RANGE }
}

/// Whether a target stress magnitude `r` (Pa) lies in the accepted physical range.
fn in_target_range(r: f64) -> bool {
    (MIN_TARGET_STRESS..=MAX_TARGET_STRESS).contains(&r)
}

/// Errors of a calibration target.
#[derive(Debug, thiserror::Error)]
pub enum CalibrateError {
    #[error("{0}")]
    Target(String),
    /// The best fit's misfit is NaN or infinite: no usable fit (never reported as converged).
    #[error(
        "the fit failed: its misfit (sum of squared weighted relative radial residuals) is {total}, \
         not finite ({termination}); check the targets' magnitudes (allowed {MIN_TARGET_STRESS:e} \
         to {MAX_TARGET_STRESS:e} Pa) and weights"
    )]
    NonFiniteMisfit { total: f64, termination: String },
    #[error("cannot read {file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
}

fn bad(msg: impl Into<String>) -> CalibrateError {
    CalibrateError::Target(msg.into())
}

/// Rays sampling the ellipse over the loading directions `arc_deg = (from, to)` (deg), `n` of them
/// uniformly; directions whose ray misses the ellipse are skipped.
pub fn ellipse_rays(
    el: &Ellipse,
    arc_deg: (f64, f64),
    n: usize,
) -> Result<Vec<Ray>, CalibrateError> {
    el.validate().map_err(bad)?;
    if n < 2 {
        return Err(bad(format!(
            "ellipse target: {n} sample directions; need at least 2"
        )));
    }
    let (a, b) = arc_deg;
    if !(a.is_finite() && b.is_finite() && b > a) {
        return Err(bad(format!(
            "ellipse target: arc {a}..{b} deg: need finite from < to"
        )));
    }
    let rays: Vec<Ray> = (0..n)
        .filter_map(|i| {
            let beta = (a + (b - a) * i as f64 / (n - 1) as f64).to_radians();
            el.radius(beta).map(|r| Ray {
                beta,
                radius: r,
                weight: 1.0,
            })
        })
        .filter(|r| r.radius > 1e-9 * el.strength())
        .collect();
    if rays.is_empty() {
        return Err(bad(format!(
            "ellipse target: no direction in {a}..{b} deg meets the ellipse (it lies where sigma_1 + sigma_2 < 0)"
        )));
    }
    Ok(rays)
}

/// Rays from a CSV of measured failure stresses with header `sigma1,sigma2[,weight]` (Pa). Every
/// row's magnitude `|(sigma1, sigma2)|` must lie in [[`MIN_TARGET_STRESS`], [`MAX_TARGET_STRESS`]]
/// Pa; errors name the file, the line, the column and the value.
pub fn csv_rays(path: &Path) -> Result<Vec<Ray>, CalibrateError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| CalibrateError::Io {
        file: file.clone(),
        source,
    })?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((_, header)) = lines.next() else {
        return Err(bad(format!(
            "{file}: empty file; expected a header `sigma1,sigma2[,weight]` and rows of failure stresses (Pa)"
        )));
    };
    let cols: Vec<&str> = header.split(',').map(|s| s.trim()).collect();
    if cols.len() < 2
        || cols[0] != "sigma1"
        || cols[1] != "sigma2"
        || (cols.len() == 3 && cols[2] != "weight")
        || cols.len() > 3
    {
        return Err(bad(format!(
            "{file}: line 1: header {header:?}; expected `sigma1,sigma2` or `sigma1,sigma2,weight`"
        )));
    }
    let mut rays = Vec::new();
    for (i, line) in lines {
        let f: Vec<&str> = line.split(',').map(|s| s.trim()).collect();
        if f.len() != cols.len() {
            return Err(bad(format!(
                "{file}: line {}: {} fields; the header has {}",
                i + 1,
                f.len(),
                cols.len()
            )));
        }
        let mut v = [0.0, 0.0, 1.0];
        for (k, s) in f.iter().enumerate() {
            v[k] = s.parse::<f64>().map_err(|_| {
                bad(format!(
                    "{file}: line {}: column {}: {s:?} is not a number",
                    i + 1,
                    cols[k]
                ))
            })?;
            if !v[k].is_finite() {
                return Err(bad(format!(
                    "{file}: line {}: column {} = {s}: must be finite",
                    i + 1,
                    cols[k]
                )));
            }
        }
        if v[2] <= 0.0 {
            return Err(bad(format!(
                "{file}: line {}: weight = {}: must be > 0",
                i + 1,
                v[2]
            )));
        }
        let r = v[0].hypot(v[1]);
        if r == 0.0 {
            return Err(bad(format!(
                "{file}: line {}: the point (0, 0) has no loading direction",
                i + 1
            )));
        }
        if !in_target_range(r) {
            // name the column that sets the magnitude
            let k = if v[0].abs() >= v[1].abs() { 0 } else { 1 };
            return Err(bad(format!(
                "{file}: line {}: column {} = {}: the failure stress magnitude \
                 |(sigma1, sigma2)| = {r:e} Pa must lie in [{MIN_TARGET_STRESS:e}, {MAX_TARGET_STRESS:e}] Pa",
                i + 1,
                cols[k],
                f[k]
            )));
        }
        rays.push(Ray::through(v[0], v[1], v[2]));
    }
    if rays.is_empty() {
        return Err(bad(format!("{file}: no data rows after the header")));
    }
    Ok(rays)
}

/// Rays from named strengths (Pa, in [[`MIN_TARGET_STRESS`], [`MAX_TARGET_STRESS`]]): order as
/// [`Strengths::NAMES`]. The uniaxial compressive and the pure-shear strength are magnitudes (a
/// negative value is taken as the signed stress at failure); a negative tensile strength is an
/// error.
pub fn strength_rays(s: [Option<f64>; 4]) -> Result<Vec<Ray>, CalibrateError> {
    let mut rays = Vec::new();
    for (k, v) in s.iter().enumerate() {
        if let Some(v) = *v {
            // compressive and shear strengths may be given as signed stresses (sigma_2 = -600 Pa
            // in uniaxial compression; pure shear is symmetric in the sign)
            let v = if k == 1 || k == 2 { v.abs() } else { v };
            if v < 0.0 {
                return Err(bad(format!(
                    "strength {} = {v} Pa: a tensile strength is the positive stress at failure and must lie in [{MIN_TARGET_STRESS:e}, {MAX_TARGET_STRESS:e}] Pa (a compressive strength is --uniaxial-compression, which takes either sign)",
                    Strengths::NAMES[k]
                )));
            }
            if !(v.is_finite() && in_target_range(v)) {
                return Err(bad(format!(
                    "strength {} = {v}: must lie in [{MIN_TARGET_STRESS:e}, {MAX_TARGET_STRESS:e}] Pa",
                    Strengths::NAMES[k]
                )));
            }
            let (beta, f) = Strengths::RAYS[k];
            rays.push(Ray {
                beta,
                radius: v / f,
                weight: 1.0,
            });
        }
    }
    if rays.is_empty() {
        return Err(bad("no strengths given".to_string()));
    }
    Ok(rays)
}

/// Model radius along each ray (Pa), `None` if the model surface is not reached by `r_max`.
pub fn model_radii(p: &DecohesiveParams, rays: &[Ray]) -> Vec<Option<f64>> {
    rays.par_iter()
        .map(|ray| {
            let r_max = default_r_max(p).max(4.0 * ray.radius);
            failure_radius(p, ray.beta, r_max).map(|(r, _)| r)
        })
        .collect()
}

struct Problem<'a> {
    base: DecohesiveParams,
    /// `ln lo`, `ln hi` of each fitted parameter (of `s_m - 1` for `s_m`).
    log_bounds: Vec<(f64, f64)>,
    fit: &'a [Param],
    rays: &'a [Ray],
    x: DVector<f64>,
}

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

impl Problem<'_> {
    /// The bounded parameter's value at `x` (of `s_m - 1` for `s_m`).
    fn value(&self, k: usize, x: f64) -> f64 {
        let (a, b) = self.log_bounds[k];
        let v = (a + (b - a) * sigmoid(x)).exp();
        if self.fit[k] == Param::Sm { 1.0 + v } else { v }
    }
    /// `x` of a parameter value, kept 1e-6 of the log range inside the bounds.
    fn x_of(&self, k: usize, v: f64) -> f64 {
        let (a, b) = self.log_bounds[k];
        let v = if self.fit[k] == Param::Sm { v - 1.0 } else { v };
        let f = ((v.max(1e-300).ln() - a) / (b - a)).clamp(1e-6, 1.0 - 1e-6);
        (f / (1.0 - f)).ln()
    }
    fn params_at(&self, x: &DVector<f64>) -> DecohesiveParams {
        let mut p = self.base;
        for (k, prm) in self.fit.iter().enumerate() {
            prm.set(&mut p, self.value(k, x[k]));
        }
        p
    }
    fn residuals_at(&self, x: &DVector<f64>) -> DVector<f64> {
        let p = self.params_at(x);
        let radii = model_radii(&p, self.rays);
        DVector::from_iterator(
            self.rays.len(),
            self.rays.iter().zip(radii).map(|(ray, r)| {
                let r = r.unwrap_or(default_r_max(&p).max(4.0 * ray.radius));
                ray.weight.sqrt() * (r - ray.radius) / ray.radius
            }),
        )
    }
}

impl LeastSquaresProblem<f64, Dyn, Dyn> for Problem<'_> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.x.copy_from(x);
    }
    fn params(&self) -> DVector<f64> {
        self.x.clone()
    }
    fn residuals(&self) -> Option<DVector<f64>> {
        let r = self.residuals_at(&self.x);
        r.iter().all(|v| v.is_finite()).then_some(r)
    }
    fn jacobian(&self) -> Option<DMatrix<f64>> {
        // central differences in the bounded coordinate x; the radii are resolved to 1e-14 relative
        let h = 1e-6;
        let mut j = DMatrix::zeros(self.rays.len(), self.fit.len());
        for k in 0..self.fit.len() {
            let mut xp = self.x.clone();
            let mut xm = self.x.clone();
            xp[k] += h;
            xm[k] -= h;
            let col = (self.residuals_at(&xp) - self.residuals_at(&xm)) / (2.0 * h);
            j.set_column(k, &col);
        }
        j.iter().all(|v| v.is_finite()).then_some(j)
    }
}

/// Result of a calibration.
#[derive(Clone, Debug)]
pub struct Fit {
    pub params: DecohesiveParams,
    pub start: DecohesiveParams,
    pub fitted: Vec<Param>,
    /// Residual per ray (dimensionless, weighted relative radial misfit).
    pub residuals: Vec<f64>,
    /// Model radius per ray (Pa).
    pub model_radii: Vec<Option<f64>>,
    /// Sum of squared residuals.
    pub total: f64,
    pub converged: bool,
    pub termination: String,
    pub evaluations: usize,
    /// Bounds `(lo, hi)` of each fitted parameter ([`bounds`]).
    pub bounds: Vec<(f64, f64)>,
}

/// Which side of its bounds a fitted parameter ended on.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Side {
    Lower,
    Upper,
}

/// A target the fit does not reach ([`Fit::unreachable`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Unreached {
    /// Index of the ray.
    pub ray: usize,
    /// Target and best-fit radius along the ray (Pa; the model radius `None` if the surface is not
    /// reached along it).
    pub target: f64,
    pub model: Option<f64>,
}

/// Largest relative radial misfit of a target of an exactly determined fit (no more targets than
/// parameters) that still counts as reached.
pub const REACH_TOL: f64 = 1e-6;

impl Fit {
    /// The fitted parameters that ended within 0.1 % of the log range of a bound: the fit wanted to
    /// go beyond the physical range ([`bounds`]).
    pub fn at_bounds(&self) -> Vec<(Param, Side, f64)> {
        self.fitted
            .iter()
            .zip(&self.bounds)
            .filter_map(|(p, &(lo, hi))| {
                let v = p.get(&self.params);
                let (v, lo, hi) = if *p == Param::Sm {
                    (v - 1.0, lo - 1.0, hi - 1.0)
                } else {
                    (v, lo, hi)
                };
                let f = (v.ln() - lo.ln()) / (hi.ln() - lo.ln());
                if f < 1e-3 {
                    Some((*p, Side::Lower, p.get(&self.params)))
                } else if f > 1.0 - 1e-3 {
                    Some((*p, Side::Upper, p.get(&self.params)))
                } else {
                    None
                }
            })
            .collect()
    }

    /// The targets the fit cannot reach: if a parameter ended at a bound, or the problem is
    /// exactly determined (no more rays than parameters), every ray whose relative misfit exceeds
    /// [`REACH_TOL`] (at a bound, 1e-4); empty otherwise (a least-squares fit of more targets than
    /// parameters leaves residuals by design).
    pub fn unreachable(&self, rays: &[Ray]) -> Vec<Unreached> {
        let bound = !self.at_bounds().is_empty();
        if !bound && rays.len() > self.fitted.len() {
            return Vec::new();
        }
        let tol = if bound { 1e-4 } else { REACH_TOL };
        rays.iter()
            .zip(&self.model_radii)
            .enumerate()
            .filter(|(_, (r, m))| m.is_none_or(|m| ((m - r.radius) / r.radius).abs() > tol))
            .map(|(k, (r, m))| Unreached {
                ray: k,
                target: r.radius,
                model: *m,
            })
            .collect()
    }
}

/// Fits `fit` (the other parameters stay as in `start`) to `rays` (radii in
/// [[`MIN_TARGET_STRESS`], [`MAX_TARGET_STRESS`]] Pa). A best fit whose misfit is not finite is
/// [`CalibrateError::NonFiniteMisfit`], never a converged [`Fit`].
pub fn calibrate(
    start: &DecohesiveParams,
    fit: &[Param],
    rays: &[Ray],
) -> Result<Fit, CalibrateError> {
    if fit.is_empty() {
        return Err(bad(
            "nothing to fit: give at least one of tau_nf, tau_sf, fc, sm",
        ));
    }
    for (i, a) in fit.iter().enumerate() {
        if fit[..i].contains(a) {
            return Err(bad(format!("parameter {} named twice in --fit", a.name())));
        }
    }
    if rays.len() < fit.len() {
        return Err(bad(format!(
            "{} target point(s) for {} parameter(s) ({}): need at least as many points as parameters",
            rays.len(),
            fit.len(),
            fit.iter().map(|p| p.name()).collect::<Vec<_>>().join(", ")
        )));
    }
    for (k, r) in rays.iter().enumerate() {
        if !(r.beta.is_finite() && r.weight.is_finite() && r.weight > 0.0) {
            return Err(bad(format!(
                "bad target ray {k} {r:?}: direction and weight must be finite, weight > 0"
            )));
        }
        if !in_target_range(r.radius) {
            return Err(bad(format!(
                "target point {} (direction {:.3} deg): stress magnitude {:e} Pa must lie in \
                 [{MIN_TARGET_STRESS:e}, {MAX_TARGET_STRESS:e}] Pa",
                k + 1,
                r.beta.to_degrees(),
                r.radius
            )));
        }
    }
    if fit.contains(&Param::Sm) && start.s_m <= 1.0 {
        return Err(bad(format!("start s_m = {}: must be > 1", start.s_m)));
    }
    // Levenberg-Marquardt from the given start; if that does not fit the target exactly (rms
    // relative misfit > 1e-8), also from starts with one fitted parameter halved or doubled, keeping
    // the best: the radial misfit has local minima (e.g. tau_sf so large that shear never governs).
    let bnds: Vec<(f64, f64)> = fit.iter().map(|p| bounds(*p, rays)).collect();
    let log_bounds: Vec<(f64, f64)> = fit
        .iter()
        .zip(&bnds)
        .map(|(p, &(lo, hi))| {
            if *p == Param::Sm {
                ((lo - 1.0).ln(), (hi - 1.0).ln())
            } else {
                (lo.ln(), hi.ln())
            }
        })
        .collect();
    let run = |from: &DecohesiveParams| {
        let mut problem = Problem {
            base: *from,
            log_bounds: log_bounds.clone(),
            fit,
            rays,
            x: DVector::zeros(fit.len()),
        };
        for (k, p) in fit.iter().enumerate() {
            problem.x[k] = problem.x_of(k, p.get(from));
        }
        let (problem, report) = LevenbergMarquardt::new()
            .with_tol(1e-14)
            .with_patience(200)
            .minimize(problem);
        let params = problem.params_at(&problem.x);
        let residuals: Vec<f64> = problem.residuals_at(&problem.x).iter().copied().collect();
        let total: f64 = residuals.iter().map(|r| r * r).sum();
        (
            params,
            residuals,
            if total.is_finite() {
                total
            } else {
                f64::INFINITY
            },
            report,
        )
    };
    let mut best = run(start);
    let mut evaluations = best.3.number_of_evaluations;
    if (best.2 / rays.len() as f64).sqrt() > 1e-8 {
        for prm in fit {
            for f in [0.5, 2.0] {
                let mut from = *start;
                let v = prm.get(start);
                prm.set(
                    &mut from,
                    if *prm == Param::Sm {
                        1.0 + (v - 1.0) * f
                    } else {
                        v * f
                    },
                );
                let r = run(&from);
                evaluations += r.3.number_of_evaluations;
                if r.2 < best.2 && r.3.termination.was_successful() {
                    best = r;
                }
            }
        }
    }
    let (params, residuals, total, report) = best;
    if !(total.is_finite() && residuals.iter().all(|r| r.is_finite())) {
        return Err(CalibrateError::NonFiniteMisfit {
            total,
            termination: format!("{:?}", report.termination),
        });
    }
    Ok(Fit {
        params,
        start: *start,
        fitted: fit.to_vec(),
        model_radii: model_radii(&params, rays),
        residuals,
        total,
        converged: report.termination.was_successful(),
        termination: format!("{:?}", report.termination),
        evaluations,
        bounds: bnds,
    })
}
