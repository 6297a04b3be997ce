//! Envelope tracing against an independent evaluation, and calibration round trips.

use seaice::calibrate::{self, Param, Ray};
use seaice::envelope::{self, Strengths, default_r_max, ray_stress};
use seaice::material::DecohesiveParams;
use seaice::material::viscous_plastic::Ellipse;
use seaice::tensor::Sym2;

mod brute;

/// The brute-force maximum of F_n over directions (tests/brute): independent of the library's
/// orientation search.
fn brute_max(p: &DecohesiveParams, s: Sym2) -> f64 {
    brute::brute_max(p, s).0
}

/// Bisection along the ray for the first sign change of the brute-force max (after a fine march).
fn brute_radius(p: &DecohesiveParams, beta: f64) -> Option<f64> {
    let r_max = default_r_max(p);
    let mut a = 0.0;
    let h = 0.01 * p.tau_nf.min(p.tau_sf);
    let mut b = h;
    while brute_max(p, ray_stress(beta, b)) < 0.0 {
        a = b;
        b += h * (1.0 + b / (10.0 * p.tau_nf));
        if b > r_max {
            return None;
        }
    }
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if brute_max(p, ray_stress(beta, m)) < 0.0 {
            a = m
        } else {
            b = m
        }
    }
    Some(0.5 * (a + b))
}

#[test]
fn traced_points_match_bisection_along_rays() {
    for p in [DecohesiveParams::table3(), DecohesiveParams::table2()] {
        for i in 0..12 {
            let beta = 0.1 + 2.0 * std::f64::consts::PI * i as f64 / 12.0;
            let e = envelope::point(&p, beta, default_r_max(&p));
            let b = brute_radius(&p, beta);
            match b {
                Some(r) => {
                    assert!(
                        e.in_range,
                        "beta {beta}: traced out of range, bisection found {r}"
                    );
                    assert!(
                        (e.radius - r).abs() <= 1e-6 * r,
                        "beta {beta}: traced {} vs bisection {r}",
                        e.radius
                    );
                }
                None => assert!(
                    !e.in_range,
                    "beta {beta}: traced {} but bisection found none",
                    e.radius
                ),
            }
        }
    }
}

#[test]
fn equibiaxial_tension_is_exactly_tau_nf_and_seed_ucs_claim() {
    for p in [DecohesiveParams::table3(), DecohesiveParams::table2()] {
        let s = Strengths::of(&p);
        let t = s.equibiaxial_tension.unwrap();
        assert!(
            (t - p.tau_nf).abs() <= 1e-10 * p.tau_nf,
            "equibiaxial {t} vs tau_nf {}",
            p.tau_nf
        );
    }
    // the seed: Table 3 approximates the ellipse's uniaxial compressive strength of "about 450 Pa"
    let s = Strengths::of(&DecohesiveParams::table3());
    let ucs = s.uniaxial_compression.unwrap();
    let ell = Ellipse::default().uniaxial_compressive_strength();
    assert!((ell - 446.26).abs() < 0.01);
    assert!(
        (ucs - ell).abs() / ell < 0.05,
        "decohesive UCS {ucs} vs ellipse {ell}"
    );
}

#[test]
fn tracing_is_closed_for_the_seed_tables() {
    let p = DecohesiveParams::table3();
    let pts = envelope::trace(&p, 360, default_r_max(&p));
    assert!(pts.iter().all(|q| q.in_range));
    // the hydrostatic-compression tip: -X/tau_nf + X^2/fc^2 - 1 = 0 (tau_t = 0, sigma_tt = tau_n = -X)
    let tip = pts
        .iter()
        .find(|q| (q.beta - 1.25 * std::f64::consts::PI).abs() < 1e-9)
        .unwrap();
    let x = tip.radius / 2f64.sqrt();
    let (a, b) = (1.0 / (p.fc * p.fc), -1.0 / p.tau_nf);
    let exact = (-b + (b * b + 4.0 * a).sqrt()) / (2.0 * a);
    assert!((x - exact).abs() < 1e-8 * exact, "tip {x} vs {exact}");
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn calibration_recovers_parameters_from_envelope_points() {
    let truth = DecohesiveParams::table3();
    let rays: Vec<Ray> = (0..14)
        .map(|i| {
            let beta = 0.2 + 2.0 * std::f64::consts::PI * i as f64 / 14.0;
            let e = envelope::point(&truth, beta, default_r_max(&truth));
            assert!(e.in_range);
            Ray::through(e.sigma1, e.sigma2, 1.0)
        })
        .collect();
    let mut start = truth;
    start.tau_nf *= 1.5;
    start.tau_sf *= 0.5;
    start.fc *= 1.5;
    let fit =
        calibrate::calibrate(&start, &[Param::TauNf, Param::TauSf, Param::Fc], &rays).unwrap();
    assert!(fit.converged, "{}", fit.termination);
    assert!(
        rel(fit.params.tau_nf, truth.tau_nf) < 1e-4,
        "{:?}",
        fit.params
    );
    assert!(
        rel(fit.params.tau_sf, truth.tau_sf) < 1e-4,
        "{:?}",
        fit.params
    );
    assert!(rel(fit.params.fc, truth.fc) < 1e-4, "{:?}", fit.params);
}

#[test]
fn calibration_recovers_parameters_from_strengths() {
    let truth = DecohesiveParams::table2();
    let rays = calibrate::strength_rays(Strengths::of(&truth).as_array()).unwrap();
    for factor in [0.5, 1.5] {
        let mut start = truth;
        start.tau_nf *= factor;
        start.tau_sf *= 2.0 - factor;
        start.fc *= factor;
        let fit =
            calibrate::calibrate(&start, &[Param::TauNf, Param::TauSf, Param::Fc], &rays).unwrap();
        assert!(fit.converged, "{}", fit.termination);
        for (a, b) in [
            (fit.params.tau_nf, truth.tau_nf),
            (fit.params.tau_sf, truth.tau_sf),
            (fit.params.fc, truth.fc),
        ] {
            assert!(
                rel(a, b) < 1e-4,
                "start x{factor}: fitted {a} vs truth {b}: {:?}",
                fit.params
            );
        }
    }
}

#[test]
fn calibration_recovers_sm_from_envelope_points() {
    let mut truth = DecohesiveParams::table3();
    truth.s_m = 3.0;
    truth.kappa = DecohesiveParams::kappa_from_sm(3.0);
    let rays: Vec<Ray> = (0..24)
        .map(|i| {
            let e = envelope::point(
                &truth,
                0.05 + 2.0 * std::f64::consts::PI * i as f64 / 24.0,
                default_r_max(&truth),
            );
            Ray::through(e.sigma1, e.sigma2, 1.0)
        })
        .collect();
    let mut start = truth;
    start.tau_nf *= 1.5;
    start.tau_sf *= 0.5;
    start.fc *= 1.5;
    start.s_m = 1.0 + (truth.s_m - 1.0) * 1.5;
    let fit = calibrate::calibrate(
        &start,
        &[Param::TauNf, Param::TauSf, Param::Fc, Param::Sm],
        &rays,
    )
    .unwrap();
    assert!(fit.converged, "{}", fit.termination);
    for (a, b) in [
        (fit.params.tau_nf, truth.tau_nf),
        (fit.params.tau_sf, truth.tau_sf),
        (fit.params.fc, truth.fc),
        (fit.params.s_m, truth.s_m),
    ] {
        assert!(
            rel(a, b) < 1e-4,
            "fitted {a} vs truth {b}: {:?}",
            fit.params
        );
    }
    assert!((fit.params.kappa - DecohesiveParams::kappa_from_sm(fit.params.s_m)).abs() < 1e-15);
}

#[test]
fn bad_targets_give_clear_errors() {
    let dir = std::env::temp_dir().join(format!("seaice-cal-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    let e = calibrate::csv_rays(&write("empty.csv", ""))
        .unwrap_err()
        .to_string();
    assert!(e.contains("empty.csv") && e.contains("empty"), "{e}");
    let e = calibrate::csv_rays(&write("nan.csv", "sigma1,sigma2\n-100,NaN\n"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("nan.csv") && e.contains("line 2") && e.contains("sigma2"),
        "{e}"
    );
    let e = calibrate::csv_rays(&write("hdr.csv", "s1,s2\n1,2\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("header"), "{e}");
    let e = calibrate::csv_rays(&write("w.csv", "sigma1,sigma2,weight\n-1,-2,-1\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("weight"), "{e}");
    let e = calibrate::csv_rays(&dir.join("missing.csv"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.csv"), "{e}");
    let e = calibrate::strength_rays([Some(-5.0), None, None, None])
        .unwrap_err()
        .to_string();
    assert!(e.contains("uniaxial_tension") && e.contains("-5"), "{e}");
    let rays = calibrate::strength_rays([Some(250.0), Some(450.0), None, None]).unwrap();
    let e = calibrate::calibrate(
        &DecohesiveParams::table3(),
        &[Param::TauNf, Param::TauSf, Param::Fc],
        &rays,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("2 target point(s) for 3 parameter(s)"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A scratch directory of this test process.
fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("seaice-env-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs the binary with `args`, killing it after 60 s: (exit code, stdout, stderr).
fn seaice_within(args: &[&std::ffi::OsStr]) -> (Option<i32>, String, String) {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_seaice"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > std::time::Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("seaice {args:?} still running after 60 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let o = child.wait_with_output().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn out_of_range_target_stresses_are_refused_naming_file_line_column_value() {
    let dir = scratch("range");
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    };
    for (name, text, line, col, value) in [
        (
            "big.csv",
            "sigma1,sigma2\n1e308,1e308\n-1e308,0\n1e308,-1e308\n",
            "line 2",
            "sigma1",
            "1e308",
        ),
        (
            "tiny.csv",
            "sigma1,sigma2\n1e-300,0\n0,-1e-300\n-1e-300,-1e-300\n",
            "line 2",
            "sigma1",
            "1e-300",
        ),
        (
            "late.csv",
            "sigma1,sigma2\n# measured\n-300,0\n0,-2e9\n",
            "line 4",
            "sigma2",
            "-2e9",
        ),
    ] {
        let e = calibrate::csv_rays(&write(name, text))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with(&dir.join(name).display().to_string())
                && e.contains(&format!("{name}: {line}: "))
                && e.contains(&format!("column {col} = {value}:"))
                && e.contains("[1e-3, 1e9] Pa"),
            "{e}"
        );
    }
    // the limits themselves are accepted
    let rays = calibrate::csv_rays(&write("edge.csv", "sigma1,sigma2\n1e-3,0\n0,-1e9\n")).unwrap();
    assert_eq!(rays.len(), 2);
    let e = calibrate::strength_rays([Some(1e308), None, None, None])
        .unwrap_err()
        .to_string();
    assert!(e.contains("uniaxial_tension") && e.contains("1e9"), "{e}");
    // rays given directly to the fit are checked too
    let p3 = [Param::TauNf, Param::TauSf, Param::Fc];
    let tiny = [Ray::through(1e-300, 0.0, 1.0); 3];
    let e = calibrate::calibrate(&DecohesiveParams::table3(), &p3, &tiny)
        .unwrap_err()
        .to_string();
    assert!(e.contains("target point 1") && e.contains("1e-300"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_fit_with_infinite_misfit_is_an_error_not_converged() {
    // weights so large that the weighted squared residuals overflow: milli-pascal targets, which
    // the strengths (bounded below by 1 Pa) miss by a factor of about 1000
    let rays = [
        Ray::through(1e-3, 0.0, 1e308),
        Ray::through(0.0, 1e-3, 1e308),
        Ray::through(-1e-3, -1e-3, 1e308),
    ];
    let r = calibrate::calibrate(
        &DecohesiveParams::table3(),
        &[Param::TauNf, Param::TauSf, Param::Fc],
        &rays,
    );
    match r {
        Err(calibrate::CalibrateError::NonFiniteMisfit { total, .. }) => {
            assert!(!total.is_finite())
        }
        other => panic!("expected NonFiniteMisfit, got {other:?}"),
    }
}

#[test]
fn calibrate_cli_refuses_bad_files_quickly_with_one_named_line() {
    let dir = scratch("cli");
    let cases = [
        (
            "big.csv",
            "sigma1,sigma2\n1e308,1e308\n-1e308,0\n1e308,-1e308\n",
            "line 2: column sigma1 = 1e308:",
        ),
        (
            "tiny.csv",
            "sigma1,sigma2\n1e-300,0\n0,-1e-300\n-1e-300,-1e-300\n",
            "line 2: column sigma1 = 1e-300:",
        ),
        (
            "two.csv",
            "sigma1,sigma2\n-300,0\n0,-300\n",
            "2 target point(s) for 3 parameter(s)",
        ),
        (
            "weights.csv",
            "sigma1,sigma2,weight\n1e-3,0,1e308\n0,1e-3,1e308\n-1e-3,-1e-3,1e308\n",
            "the fit failed: its misfit",
        ),
    ];
    for (name, text, must) in cases {
        let f = dir.join(name);
        std::fs::write(&f, text).unwrap();
        let out = dir.join(format!("out-{name}"));
        let (code, stdout, err) = seaice_within(&[
            "calibrate".as_ref(),
            f.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        assert_eq!(code, Some(1), "{name}: {err}");
        assert_eq!(err.lines().count(), 1, "{name}: {err}");
        let file = f.display().to_string();
        assert!(
            err.starts_with(&format!("error: {file}: ")) && err.contains(must),
            "{name}: {err}"
        );
        assert!(!stdout.contains("converged"), "{name}: {stdout}");
        assert!(!out.join("fitted.toml").exists(), "{name}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn default_envelope_csv_holds_no_nan_or_inf() {
    let dir = scratch("csv");
    let (code, _, err) = seaice_within(&["envelope".as_ref(), "--out".as_ref(), dir.as_os_str()]);
    assert_eq!(code, Some(0), "{err}");
    for f in ["envelope.csv", "ellipse.csv", "strengths.csv"] {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        let lower = text.to_lowercase();
        assert!(
            !lower.contains("nan") && !lower.contains("inf"),
            "{f} holds NaN or inf"
        );
    }
    // the equibiaxial points keep their row, with an empty angle field
    let mut rdr = csv::Reader::from_path(dir.join("envelope.csv")).unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (s1, s2, ang) = (
        col("sigma1"),
        col("sigma2"),
        col("angle_to_max_principal_deg"),
    );
    let (mut empty, mut rows) = (0, 0);
    for rec in rdr.records() {
        let rec = rec.unwrap();
        rows += 1;
        let a: f64 = rec[s1].parse().unwrap();
        let b: f64 = rec[s2].parse().unwrap();
        if rec[ang].is_empty() {
            empty += 1;
        } else {
            let v: f64 = rec[ang].parse().unwrap();
            assert!((0.0..=90.0).contains(&v), "{v}");
            // a defined angle is never at an equibiaxial point
            assert!((a - b).abs() > 1e-9 * a.abs().max(b.abs()), "{a} {b}");
        }
    }
    assert!(
        rows > 100 && empty >= 1,
        "{rows} rows, {empty} empty angles"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
