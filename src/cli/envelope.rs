//! `seaice envelope` and `seaice calibrate`.

use anyhow::{Context, Result, anyhow, bail};
use seaice::calibrate::{self, Param, Ray};
use seaice::envelope::{Strengths, write_envelope};
use seaice::material::spec::material_from_arg;
use seaice::material::viscous_plastic::Ellipse;
use seaice::material::{Material, MaterialSpec};
use seaice::plot::{Chart, Series};
use std::path::{Path, PathBuf};

/// Parses `--ellipse p_star=5e3,k=15,a=0.9,e=2,keep_a=false`. The thickness `h` is refused: the
/// ellipse in stress space is `P/h`, in which it cancels.
pub fn parse_ellipse(arg: Option<&str>) -> Result<Ellipse> {
    let mut el = Ellipse::default();
    if let Some(arg) = arg {
        for kv in arg.split(',').filter(|s| !s.trim().is_empty()) {
            let (k, v) = kv.split_once('=').ok_or_else(|| {
                anyhow!("--ellipse: {kv:?} is not KEY=VALUE (keys: p_star, k, a, e, keep_a)")
            })?;
            let (k, v) = (k.trim(), v.trim());
            if k == "keep_a" {
                el.keep_a = v
                    .parse()
                    .map_err(|_| anyhow!("--ellipse: keep_a = {v:?}: must be true or false"))?;
                continue;
            }
            let x: f64 = v
                .parse()
                .map_err(|_| anyhow!("--ellipse: {k} = {v:?} is not a number"))?;
            match k {
                "p_star" => el.p_star = x,
                "k" => el.k = x,
                "a" => el.a = x,
                "e" => el.e = x,
                "h" => bail!(
                    "--ellipse: h = {v}: the thickness does not change the ellipse in stress space (its strength per unit thickness P/h = P* A exp(-K(1-A)) does not depend on h); omit it. Keys: p_star (N/m2), k, a, e, keep_a"
                ),
                _ => bail!("--ellipse: unknown key {k:?}; allowed: p_star (N/m2), k, a, e, keep_a"),
            }
        }
    }
    el.validate().map_err(|e| anyhow!("--ellipse: {e}"))?;
    Ok(el)
}

fn decohesive(material: &str) -> Result<seaice::material::DecohesiveParams> {
    match material_from_arg(material)? {
        Material::Decohesive { params, .. } => Ok(params),
        Material::Elastic { .. } => bail!(
            "--material {material}: an elastic material has no failure surface; give a decohesive one (e.g. table3)"
        ),
        Material::ViscousPlastic { .. } => bail!(
            "--material {material}: a viscous-plastic material's yield curve is the ellipse (--ellipse); give a decohesive one (e.g. table3)"
        ),
    }
}

pub fn envelope(
    material: &str,
    ellipse: Option<&str>,
    n: usize,
    out: Option<PathBuf>,
) -> Result<()> {
    if !(8..=100_000).contains(&n) {
        bail!("--directions {n}: must lie in 8..=100000");
    }
    let params = decohesive(material)?;
    let el = parse_ellipse(ellipse)?;
    let name = if material.trim_start().starts_with('{') {
        "inline".to_string()
    } else {
        Path::new(material)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| material.into())
    };
    let dir = out.unwrap_or_else(|| PathBuf::from("out/envelope").join(&name));
    let t0 = std::time::Instant::now();
    let rep = write_envelope(&dir, &name, &params, &el, n)?;
    let fmt = |s: Option<f64>| {
        s.map(|v| format!("{v:.2} Pa"))
            .unwrap_or_else(|| "none (surface open)".into())
    };
    println!(
        "failure envelope of {name} ({n} directions, {:.3} s)",
        t0.elapsed().as_secs_f64()
    );
    for (k, s) in rep.strengths.as_array().iter().enumerate() {
        println!("  {:<22} {}", Strengths::NAMES[k], fmt(*s));
    }
    println!(
        "  ellipse uniaxial compressive strength 2P/(1+e^2) = {:.2} Pa ({}); decohesive/ellipse = {}",
        rep.ellipse_ucs,
        if el.keep_a {
            "A kept"
        } else {
            "A dropped as in the seed's eq 11"
        },
        rep.strengths
            .uniaxial_compression
            .map(|c| format!("{:.3}", c / rep.ellipse_ucs))
            .unwrap_or_else(|| "-".into())
    );
    let open = rep.points.iter().filter(|p| !p.in_range).count();
    if open > 0 {
        println!(
            "  {open} directions reach no failure up to r_max = {:.3e} Pa (marked on the figures)",
            rep.r_max
        );
    }
    println!(
        "wrote {}/{{envelope.csv, ellipse.csv, strengths.csv, envelope-seed-window.svg, envelope-full.svg, orientation.svg}}",
        dir.display()
    );
    Ok(())
}

#[allow(clippy::too_many_arguments)]
pub fn calibrate_cmd(
    target: &str,
    fit: &str,
    material: &str,
    ellipse: Option<&str>,
    arc: &str,
    samples: usize,
    strengths: [Option<f64>; 4],
    out: Option<PathBuf>,
) -> Result<()> {
    let fit: Vec<Param> = fit
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|s| {
            Param::parse(s).ok_or_else(|| {
                anyhow!("--fit: unknown parameter {s:?}; allowed: tau_nf, tau_sf, fc, sm")
            })
        })
        .collect::<Result<_>>()?;
    let start_material = material_from_arg(material)?;
    let Material::Decohesive {
        elastic,
        params: start,
    } = start_material
    else {
        bail!(
            "--material {material}: calibration needs a decohesive starting material (e.g. table3)"
        );
    };
    let el = parse_ellipse(ellipse)?;
    let mut csv_file: Option<String> = None;
    let (rays, label): (Vec<Ray>, String) = match target {
        "ellipse" => {
            let (a, b) = arc.split_once(':').ok_or_else(|| {
                anyhow!("--arc {arc:?}: expected FROM:TO in degrees, e.g. 180:270")
            })?;
            let a: f64 = a
                .trim()
                .parse()
                .map_err(|_| anyhow!("--arc: {a:?} is not a number"))?;
            let b: f64 = b
                .trim()
                .parse()
                .map_err(|_| anyhow!("--arc: {b:?} is not a number"))?;
            (
                calibrate::ellipse_rays(&el, (a, b), samples)?,
                format!("ellipse over loading directions {a}..{b} deg"),
            )
        }
        "strengths" => (
            calibrate::strength_rays(strengths)?,
            "named strengths".into(),
        ),
        path => {
            csv_file = Some(path.to_string());
            let p = Path::new(path);
            if !p.exists() {
                bail!(
                    "calibration target {path:?}: not `ellipse`, not `strengths`, and no such file"
                );
            }
            (
                calibrate::csv_rays(p)?,
                format!("failure stresses in {path}"),
            )
        }
    };
    // what each ray is, in the user's terms: (name, the target's value, factor from the ray radius)
    let ray_name = |k: usize| -> (String, f64) {
        if target == "strengths" {
            let i = (0..4)
                .filter(|&i| strengths[i].is_some())
                .nth(k)
                .unwrap_or(0);
            (Strengths::NAMES[i].to_string(), Strengths::RAYS[i].1)
        } else {
            let r = rays[k];
            (
                format!(
                    "point {} (sigma1, sigma2) = ({:.6e}, {:.6e}) Pa",
                    k + 1,
                    r.radius * r.beta.cos(),
                    r.radius * r.beta.sin()
                ),
                1.0,
            )
        }
    };
    let t0 = std::time::Instant::now();
    // errors of a file's targets name the file
    let fitres = calibrate::calibrate(&start, &fit, &rays).map_err(|e| match &csv_file {
        Some(f) => anyhow!("{f}: {e}"),
        None => anyhow!(e),
    })?;
    let dir = out.unwrap_or_else(|| PathBuf::from("out/calibrate"));
    seaice::output::ensure_dir(&dir)?;
    println!(
        "calibration to {label}: {} target points, {} parameters, {:.2} s",
        rays.len(),
        fit.len(),
        t0.elapsed().as_secs_f64()
    );
    println!("  {:<8} {:>14} {:>14}", "param", "start", "fitted");
    for p in &fit {
        let (a, b) = match p {
            Param::TauNf => (start.tau_nf, fitres.params.tau_nf),
            Param::TauSf => (start.tau_sf, fitres.params.tau_sf),
            Param::Fc => (start.fc, fitres.params.fc),
            Param::Sm => (start.s_m, fitres.params.s_m),
        };
        println!("  {:<8} {:>14.6} {:>14.6}", p.name(), a, b);
    }
    println!(
        "  total squared residual {:.4e}, rms relative radial misfit {:.4e}; {} ({}, {} evaluations)",
        fitres.total,
        (fitres.total / rays.len() as f64).sqrt(),
        if fitres.converged {
            "converged"
        } else {
            "NOT converged"
        },
        fitres.termination,
        fitres.evaluations
    );
    let start_rms = {
        let radii = calibrate::model_radii(&start, &rays);
        let ss: f64 = rays
            .iter()
            .zip(&radii)
            .map(|(r, m)| r.weight * ((m.unwrap_or(f64::INFINITY) - r.radius) / r.radius).powi(2))
            .sum();
        (ss / rays.len() as f64).sqrt()
    };
    println!("  the starting material ({material}) misfits the same target by rms {start_rms:.4e}");
    let at_bounds = fitres.at_bounds();
    let unreached = fitres.unreachable(&rays);
    for (p, side, v) in &at_bounds {
        let (lo, hi) = fitres.bounds[fitres.fitted.iter().position(|q| q == p).unwrap_or(0)];
        println!(
            "  {} ended at its {} bound {v:.6e} (bounds [{lo:.4e}, {hi:.4e}])",
            p.name(),
            if *side == calibrate::Side::Upper {
                "upper"
            } else {
                "lower"
            }
        );
    }
    for u in &unreached {
        let (name, f) = ray_name(u.ray);
        println!(
            "  NOT reached: {name}: target {:.6e} Pa, best fit within bounds {}",
            u.target * f,
            u.model
                .map(|m| format!(
                    "{:.6e} Pa ({:+.2} %)",
                    m * f,
                    100.0 * (m - u.target) / u.target
                ))
                .unwrap_or_else(|| "no failure along the ray".into())
        );
    }
    let fitted = Material::Decohesive {
        elastic,
        params: fitres.params,
    };
    let toml_text = format!(
        "# fitted by `seaice calibrate {target}` to {label}\n# rms relative radial misfit {:.4e}; converged: {}; targets not reached: {}; parameters at a bound: {}\n{}",
        (fitres.total / rays.len() as f64).sqrt(),
        fitres.converged,
        fitres.unreachable(&rays).len(),
        fitres.at_bounds().len(),
        toml::to_string(&MaterialSpec::from_material(&fitted))
            .context("serialising the fitted material")?
    );
    seaice::output::write_atomic(&dir.join("fitted.toml"), toml_text.as_bytes())?;
    seaice::output::write_csv(
        &dir.join("residuals.csv"),
        &[
            "beta_deg",
            "sigma1_target",
            "sigma2_target",
            "radius_target",
            "radius_model",
            "residual",
        ],
        rays.iter()
            .zip(&fitres.residuals)
            .zip(&fitres.model_radii)
            .map(|((r, res), m)| {
                vec![
                    r.beta.to_degrees(),
                    r.radius * r.beta.cos(),
                    r.radius * r.beta.sin(),
                    r.radius,
                    m.unwrap_or(f64::NAN),
                    *res,
                ]
            }),
    )?;
    let trace = |p: &seaice::material::DecohesiveParams| -> Vec<(f64, f64)> {
        let pts = seaice::envelope::trace(p, 360, seaice::envelope::default_r_max(p));
        let mut v: Vec<(f64, f64)> = pts
            .iter()
            .filter(|q| q.in_range)
            .map(|q| (q.sigma1, q.sigma2))
            .collect();
        if let Some(&f) = v.first() {
            v.push(f);
        }
        v
    };
    let mut chart = Chart::new(
        "Calibrated decohesive surface",
        "\u{3c3}\u{2081} (Pa)",
        "\u{3c3}\u{2082} (Pa)",
    )
    .with(Series::line("fitted F = 0", trace(&fitres.params)))
    .with(Series::dashed("start F = 0", trace(&start)))
    .with(Series::points(
        "targets",
        rays.iter()
            .map(|r| (r.radius * r.beta.cos(), r.radius * r.beta.sin()))
            .collect(),
    ));
    if target == "ellipse" {
        chart = chart.with(Series::dashed(
            "ellipse",
            (0..=360)
                .map(|i| el.point((i as f64).to_radians()))
                .collect(),
        ));
    }
    chart = chart
        .note(format!(
            "fitted: tau_nf {:.2} Pa, tau_sf {:.2} Pa, f'c {:.2} Pa, s_m {:.4}",
            fitres.params.tau_nf, fitres.params.tau_sf, fitres.params.fc, fitres.params.s_m
        ))
        .note(format!(
            "rms relative radial misfit {:.3e}",
            (fitres.total / rays.len() as f64).sqrt()
        ));
    // framed on the targets and the fitted surface (the start may lie far outside)
    let framed = chart.series[0]
        .points
        .iter()
        .chain(&chart.series[2].points)
        .copied()
        .collect::<Vec<_>>();
    let span = |f: fn(&(f64, f64)) -> f64| {
        let lo = framed.iter().map(f).fold(f64::INFINITY, f64::min);
        let hi = framed.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
        let m = 0.08 * (hi - lo).max(1e-3 * hi.abs().max(lo.abs())).max(1e-6);
        (lo - m, hi + m)
    };
    if framed.iter().all(|p| p.0.is_finite() && p.1.is_finite()) && !framed.is_empty() {
        chart.x_range = Some(span(|p| p.0));
        chart.y_range = Some(span(|p| p.1));
    }
    chart.equal_aspect = true;
    chart.legend_below = true;
    chart.size = (900, 900);
    chart.save(&dir.join("calibration.svg"))?;
    println!(
        "wrote {}/{{fitted.toml, residuals.csv, calibration.svg, calibration.png}}",
        dir.display()
    );
    if !(at_bounds.is_empty() && unreached.is_empty()) {
        let which: Vec<String> = unreached
            .iter()
            .map(|u| {
                let (name, f) = ray_name(u.ray);
                format!(
                    "{name} = {} Pa (best fit within bounds {})",
                    fmt_pa(u.target * f),
                    u.model
                        .map(|m| format!("{} Pa", fmt_pa(m * f)))
                        .unwrap_or_else(|| "no failure".into())
                )
            })
            .collect();
        let why: Vec<String> = at_bounds
            .iter()
            .map(|(p, side, v)| match (p, side) {
                    (calibrate::Param::Sm, _) => format!(
                        "s_m at its {} bound {v:.4} (allowed [{}, {}])",
                        if *side == calibrate::Side::Upper { "upper" } else { "lower" },
                        calibrate::SM_RANGE.0,
                        calibrate::SM_RANGE.1
                    ),
                    (_, side) => format!(
                        "{} ran to its {} bound {} Pa (strengths are bounded to [{}, {}] Pa and to within {} times the targets: {})",
                        p.name(),
                        if *side == calibrate::Side::Upper { "upper" } else { "lower" },
                        fmt_pa(*v),
                        fmt_pa(calibrate::STRENGTH_RANGE.0),
                        fmt_pa(calibrate::STRENGTH_RANGE.1),
                        calibrate::TARGET_FACTOR,
                        if *side == calibrate::Side::Upper {
                            "even without that term the surface does not reach the targets"
                        } else {
                            "even that weak a term does not bring the surface down to the targets"
                        }
                    ),
            })
            .collect();
        let mut why = why;
        for u in &unreached {
            let (name, f) = ray_name(u.ray);
            let v = u.target * f;
            let (lo, hi) = calibrate::STRENGTH_RANGE;
            if !(lo..=hi).contains(&v) {
                why.insert(
                    0,
                    format!(
                        "{name} = {} Pa lies outside the range the strengths are fitted in, [{}, {}] Pa (sea-ice strengths are 1e2 to 1e6 Pa: check the unit)",
                        fmt_pa(v),
                        fmt_pa(lo),
                        fmt_pa(hi)
                    ),
                );
            }
        }
        let why = if why.is_empty() {
            "the elastic-decohesive surface cannot pass through all of these targets at once (its strengths are coupled through F_n)".to_string()
        } else {
            why.join("; ")
        };
        bail!(
            "calibration to {label}: {}; why: {why}; the best fit within bounds is in {}",
            if which.is_empty() {
                "the fit ends at a bound of the physical range".to_string()
            } else {
                format!("cannot reach {}", which.join(", "))
            },
            dir.join("fitted.toml").display()
        );
    }
    if !fitres.converged {
        bail!(
            "the optimiser did not converge ({}); the best parameters found were written",
            fitres.termination
        );
    }
    Ok(())
}

/// A stress in Pa for a message: shortest of plain and exponent form, no trailing ".0".
fn fmt_pa(v: f64) -> String {
    if v != 0.0 && (v.abs() >= 1e6 || v.abs() < 1e-2) {
        let s = format!("{v:.4e}");
        let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
        let m = m.trim_end_matches('0').trim_end_matches('.');
        format!("{m}e{e}")
    } else {
        let s = format!("{v:.2}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}
