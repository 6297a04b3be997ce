//! Failure envelope of the decohesive model in the principal stress plane (the seed's Figure 3).
//!
//! For a loading direction `beta` (rad) in the `(sigma_1, sigma_2)` plane the stress is
//! `r (cos beta, sin beta)` on principal axes x and y, and the envelope point is the first `r > 0`
//! at which `F(sigma) = max_n F_n(sigma, n) = 0` (seed eqs 5-6) with `f_n = 1` (no crack yet).
//! Both orderings of the principal values are traced, so the curve is symmetric about
//! `sigma_1 = sigma_2`. A ray on which `F` stays negative up to `r_max` is "out of range": the
//! surface is open (or farther than `r_max`) in that direction and the point is flagged.

use crate::material::DecohesiveParams;
use crate::material::failure::max_over_directions;
use crate::tensor::Sym2;

/// One traced point.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct EnvelopePoint {
    /// Loading direction in the principal plane (rad).
    pub beta: f64,
    /// Distance from the origin (Pa); `r_max` if out of range.
    pub radius: f64,
    pub sigma1: f64,
    pub sigma2: f64,
    /// Whether `F = 0` was reached before `r_max`.
    pub in_range: bool,
    /// Angle (rad) of the crack normal from the sigma_1 axis (x).
    pub normal_angle: f64,
    /// Angle (deg, in [0, 90]) between the crack normal and the direction of the maximum principal
    /// stress; NaN where it is undefined (equibiaxial stress, or `F = 0` not reached), an empty
    /// field in `envelope.csv`.
    pub angle_to_max_principal_deg: f64,
}

/// The stress of loading direction `beta` at distance `r`.
#[inline]
pub fn ray_stress(beta: f64, r: f64) -> Sym2 {
    Sym2::new(r * beta.cos(), r * beta.sin(), 0.0)
}

/// Default search limit along a ray: 20 times the largest strength parameter.
pub fn default_r_max(p: &DecohesiveParams) -> f64 {
    20.0 * p.tau_nf.max(p.tau_sf * p.s_m).max(p.fc)
}

/// First root of `F(r d) = 0` along the ray `beta`, bracketed by a geometric march from the origin
/// and refined by the Illinois (modified regula falsi) method to `1e-14` relative. Returns the
/// radius and the crack normal angle there, or `None` if `F < 0` up to `r_max`.
pub fn failure_radius(p: &DecohesiveParams, beta: f64, r_max: f64) -> Option<(f64, f64)> {
    let g = |r: f64| max_over_directions(p, ray_stress(beta, r), 1.0).0;
    // march: first step a small fraction of the smallest strength, growing by 15%
    let mut h = 0.02 * p.tau_nf.min(p.tau_sf);
    let (mut a, mut ga) = (0.0, g(0.0));
    if ga >= 0.0 {
        return Some((0.0, max_over_directions(p, Sym2::ZERO, 1.0).1));
    }
    loop {
        let b = (a + h).min(r_max);
        let gb = g(b);
        if gb >= 0.0 {
            let r = illinois(&g, a, ga, b, gb);
            return Some((r, max_over_directions(p, ray_stress(beta, r), 1.0).1));
        }
        if b >= r_max {
            return None;
        }
        a = b;
        ga = gb;
        h *= 1.15;
    }
}

/// Illinois root refinement of `g` on `[a, b]` with `g(a) < 0 <= g(b)`.
fn illinois(g: &impl Fn(f64) -> f64, mut a: f64, mut ga: f64, mut b: f64, mut gb: f64) -> f64 {
    let mut side = 0;
    for _ in 0..200 {
        let c = (a * gb - b * ga) / (gb - ga);
        let gc = g(c);
        if gc >= 0.0 {
            b = c;
            gb = gc;
            if side == -1 {
                ga *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            ga = gc;
            if side == 1 {
                gb *= 0.5;
            }
            side = 1;
        }
        if (b - a) <= 1e-14 * b.abs().max(1e-300) || gc == 0.0 {
            break;
        }
    }
    // the smallest r with F >= 0 to the tolerance
    b
}

/// The angle (deg, [0, 90]) between a crack normal at `normal_angle` and the maximum principal
/// direction of the diagonal stress `(s1, s2)` on axes x, y.
pub fn angle_to_max_principal_deg(s1: f64, s2: f64, normal_angle: f64) -> f64 {
    if (s1 - s2).abs() <= 1e-9 * s1.abs().max(s2.abs()) {
        // isotropic stress: every direction is principal, the angle is undefined
        return f64::NAN;
    }
    let principal = if s1 >= s2 {
        0.0
    } else {
        std::f64::consts::FRAC_PI_2
    };
    let d = crate::tensor::wrap_line_angle(normal_angle - principal).abs();
    d.to_degrees()
}

/// Traces `n` loading directions uniformly over the full circle, starting at `beta = 0`.
pub fn trace(p: &DecohesiveParams, n: usize, r_max: f64) -> Vec<EnvelopePoint> {
    use rayon::prelude::*;
    (0..n)
        .into_par_iter()
        .map(|i| {
            let beta = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            point(p, beta, r_max)
        })
        .collect()
}

/// The envelope point in direction `beta`.
pub fn point(p: &DecohesiveParams, beta: f64, r_max: f64) -> EnvelopePoint {
    let (radius, normal_angle, in_range) = match failure_radius(p, beta, r_max) {
        Some((r, a)) => (r, a, true),
        None => (r_max, f64::NAN, false),
    };
    let (s1, s2) = (radius * beta.cos(), radius * beta.sin());
    EnvelopePoint {
        beta,
        radius,
        sigma1: s1,
        sigma2: s2,
        in_range,
        normal_angle,
        angle_to_max_principal_deg: if in_range {
            angle_to_max_principal_deg(s1, s2, normal_angle)
        } else {
            f64::NAN
        },
    }
}

/// Strengths (Pa, positive magnitudes) of the model with `f_n = 1`.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Strengths {
    /// sigma = (T, 0).
    pub uniaxial_tension: Option<f64>,
    /// sigma = (0, -C).
    pub uniaxial_compression: Option<f64>,
    /// sigma = (S, -S): the shear stress S.
    pub pure_shear: Option<f64>,
    /// sigma = (T, T).
    pub equibiaxial_tension: Option<f64>,
}

impl Strengths {
    pub const NAMES: [&'static str; 4] = [
        "uniaxial_tension",
        "uniaxial_compression",
        "pure_shear",
        "equibiaxial_tension",
    ];

    /// Directions (rad) and the factor from the ray radius to the named strength.
    pub const RAYS: [(f64, f64); 4] = [
        (0.0, 1.0),
        (-std::f64::consts::FRAC_PI_2, 1.0),
        (
            -std::f64::consts::FRAC_PI_4,
            std::f64::consts::FRAC_1_SQRT_2,
        ),
        (std::f64::consts::FRAC_PI_4, std::f64::consts::FRAC_1_SQRT_2),
    ];

    pub fn of(p: &DecohesiveParams) -> Strengths {
        let r_max = default_r_max(p);
        let s: Vec<Option<f64>> = Self::RAYS
            .iter()
            .map(|&(b, f)| failure_radius(p, b, r_max).map(|(r, _)| r * f))
            .collect();
        Strengths {
            uniaxial_tension: s[0],
            uniaxial_compression: s[1],
            pure_shear: s[2],
            equibiaxial_tension: s[3],
        }
    }

    pub fn as_array(&self) -> [Option<f64>; 4] {
        [
            self.uniaxial_tension,
            self.uniaxial_compression,
            self.pure_shear,
            self.equibiaxial_tension,
        ]
    }
}

/// What `seaice envelope` writes and prints.
#[derive(Clone, Debug)]
pub struct EnvelopeReport {
    pub points: Vec<EnvelopePoint>,
    pub strengths: Strengths,
    pub ellipse_ucs: f64,
    pub r_max: f64,
}

fn runs(points: &[EnvelopePoint]) -> Vec<Vec<(f64, f64)>> {
    // contiguous in-range runs of the closed curve, as polylines
    let n = points.len();
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let all = points.iter().all(|p| p.in_range);
    if all {
        let mut v: Vec<(f64, f64)> = points.iter().map(|p| (p.sigma1, p.sigma2)).collect();
        if let Some(&f) = v.first() {
            v.push(f);
        }
        return vec![v];
    }
    // start after an out-of-range point so runs do not wrap
    let start = (0..n).find(|&i| !points[i].in_range).unwrap_or(0);
    let mut cur = Vec::new();
    for k in 1..=n {
        let p = &points[(start + k) % n];
        if p.in_range {
            cur.push((p.sigma1, p.sigma2));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Traces the envelope of `params` (with `n` directions) and Hibler's `ellipse`, writes
/// `envelope.csv`, `ellipse.csv`, `strengths.csv`, `envelope-seed-window.svg`, `envelope-full.svg`
/// and `orientation.svg` into `dir`.
pub fn write_envelope(
    dir: &std::path::Path,
    name: &str,
    params: &DecohesiveParams,
    ellipse: &crate::material::viscous_plastic::Ellipse,
    n: usize,
) -> std::io::Result<EnvelopeReport> {
    use crate::output::{ensure_dir, write_csv};
    use crate::plot::{Chart, Series, Style};
    ensure_dir(dir)?;
    let r_max = default_r_max(params);
    let points = trace(params, n, r_max);
    let strengths = Strengths::of(params);
    write_csv(
        &dir.join("envelope.csv"),
        &[
            "sigma1",
            "sigma2",
            "beta_deg",
            "in_range",
            "normal_angle_deg",
            "angle_to_max_principal_deg",
        ],
        points.iter().map(|p| {
            vec![
                p.sigma1,
                p.sigma2,
                p.beta.to_degrees(),
                if p.in_range { 1.0 } else { 0.0 },
                if p.in_range {
                    p.normal_angle.to_degrees()
                } else {
                    f64::NAN
                },
                p.angle_to_max_principal_deg,
            ]
        }),
    )?;
    let ell: Vec<(f64, f64)> = (0..=n)
        .map(|i| ellipse.point(2.0 * std::f64::consts::PI * i as f64 / n as f64))
        .collect();
    write_csv(
        &dir.join("ellipse.csv"),
        &["sigma1", "sigma2"],
        ell.iter().map(|p| vec![p.0, p.1]),
    )?;
    let ucs = ellipse.uniaxial_compressive_strength();
    let names = Strengths::NAMES;
    write_csv(
        &dir.join("strengths.csv"),
        &[
            "uniaxial_tension",
            "uniaxial_compression",
            "pure_shear",
            "equibiaxial_tension",
            "ellipse_uniaxial_compression",
        ],
        std::iter::once(
            strengths
                .as_array()
                .iter()
                .map(|s| s.unwrap_or(f64::NAN))
                .chain(std::iter::once(ucs))
                .collect(),
        ),
    )?;
    let fmt = |s: Option<f64>| {
        s.map(|v| format!("{v:.1} Pa"))
            .unwrap_or_else(|| "none (open)".into())
    };
    let a_note = if ellipse.keep_a {
        "A kept: P/h = P* A exp(-K(1-A))"
    } else {
        "A dropped as in seed eq 11: P* exp(-K(1-A))"
    };
    let notes = vec![
        format!(
            "decohesive {name}: tau_nf {} Pa, tau_sf {} Pa, f'c {} Pa, s_m {}",
            params.tau_nf, params.tau_sf, params.fc, params.s_m
        ),
        format!(
            "uniaxial tension {}, uniaxial compression {}",
            fmt(strengths.uniaxial_tension),
            fmt(strengths.uniaxial_compression)
        ),
        format!(
            "pure shear {}, equibiaxial tension {}",
            fmt(strengths.pure_shear),
            fmt(strengths.equibiaxial_tension)
        ),
        format!(
            "ellipse (dashed): P* {} N/m2, K {}, A {}, e {}; {a_note}",
            ellipse.p_star, ellipse.k, ellipse.a, ellipse.e
        ),
        format!("ellipse uniaxial compression 2P/(1+e^2) = {ucs:.1} Pa"),
    ];
    let mut envelope_series: Vec<Series> = runs(&points)
        .into_iter()
        .enumerate()
        .map(|(i, r)| Series {
            label: if i == 0 {
                format!("decohesive F = 0 ({name})")
            } else {
                String::new()
            },
            points: r,
            style: Style::Line,
        })
        .collect();
    let out: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| !p.in_range)
        .map(|p| (p.sigma1, p.sigma2))
        .collect();
    let mut base = Chart::new(
        "Failure surfaces in principal stress space",
        "\u{3c3}\u{2081} (Pa)",
        "\u{3c3}\u{2082} (Pa)",
    );
    base.legend_below = true;
    base.series.append(&mut envelope_series);
    base.series.push(Series::dashed(
        "viscous-plastic ellipse (Hibler)",
        ell.clone(),
    ));
    if !out.is_empty() {
        base.series.push(Series::points(
            format!("no failure up to r_max = {r_max:.3e} Pa (open branch)"),
            out,
        ));
    }
    base.notes = notes;
    base.equal_aspect = true;
    let mut seed = base.clone();
    seed.x_range = Some((-1500.0, 0.0));
    seed.y_range = Some((-1500.0, 200.0));
    seed.size = (820, 1000);
    seed.title = "Failure surfaces, the seed's Figure 3 window".into();
    seed.save(&dir.join("envelope-seed-window.svg"))?;
    base.size = (900, 1000);
    base.save(&dir.join("envelope-full.svg"))?;
    let orient = Chart::new(
        "Lead orientation along the envelope",
        "loading direction \u{3b2} in the (\u{3c3}\u{2081}, \u{3c3}\u{2082}) plane (deg)",
        "crack normal to \u{3c3}\u{2081} direction (deg)",
    )
    .with(Series::line(
        name.to_string(),
        points
            .iter()
            .map(|p| (p.beta.to_degrees(), p.angle_to_max_principal_deg))
            .collect(),
    ))
    .note(
        "0 deg: the lead opens across the most tensile direction (brittle); 45 deg: shear faulting",
    )
    .note("gaps: isotropic stress (every direction principal) or no failure in range");
    orient.save(&dir.join("orientation.svg"))?;
    let _ = names;
    Ok(EnvelopeReport {
        points,
        strengths,
        ellipse_ucs: ucs,
        r_max,
    })
}
