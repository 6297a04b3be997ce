//! Every shipped path of `material-tests/` through the library driver, with physics assertions
//! against values computed here independently of the model's orientation search (brute-force scans).

use seaice::driver::{self, PointPath, Record};
use seaice::material::failure::{self, line_distance, traction};
use seaice::material::{DecohesiveParams, Material};
use seaice::tensor::{Sym2, wrap_line_angle};
use std::path::{Path, PathBuf};

mod brute;
use brute::{brute_max, brute_strength};

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("material-tests")
}

fn load(name: &str) -> (PointPath, Vec<Record>) {
    let p = PointPath::load(&dir().join(format!("{name}.toml")))
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let h = driver::run(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
    (p, h)
}

fn table3() -> DecohesiveParams {
    DecohesiveParams::table3()
}

/// Checks common to every path: finite CSV rows, F <= 1e-9 after every increment, u_n >= 0.
fn common(name: &str, p: &PointPath, h: &[Record]) {
    for (k, r) in h.iter().enumerate() {
        let row = driver::csv_row(&p.material, r);
        assert_eq!(row.len(), driver::csv_header().len());
        assert!(
            row.iter().all(|v| v.is_finite()),
            "{name}: non-finite value in row {k}: {row:?}"
        );
        assert!(r.f <= 1e-9, "{name}: row {k}: F = {}", r.f);
        for c in r.state.live_cracks() {
            assert!(c.un >= 0.0, "{name}: row {k}: u_n = {}", c.un);
        }
    }
}

/// The increment at which the first crack appears and the crack's angle.
fn onset(h: &[Record]) -> (usize, f64) {
    let k = h
        .iter()
        .position(|r| r.state.n_cracks > 0)
        .expect("no crack formed");
    (k, h[k].state.cracks[0].angle)
}

fn mirror_distance(s: Sym2, a: f64, b: f64) -> f64 {
    let th1 = s.principal().angle;
    line_distance(a, b).min(line_distance(wrap_line_angle(2.0 * th1 - a), b))
}

#[test]
fn uniaxial_tension_fails_at_the_independent_strength() {
    let (p, h) = load("uniaxial-tension");
    common("uniaxial-tension", &p, &h);
    let strength = brute_strength(&table3(), Sym2::new(1.0, 0.0, 0.0));
    let peak = h
        .iter()
        .map(|r| r.state.stress.xx)
        .fold(f64::NEG_INFINITY, f64::max);
    // increments of about 1 Pa: the lead takes the orientation of the trial stress of its increment,
    // slightly past the strength, and the returned stress sits on that lead's surface (a hair inside
    // the envelope): agreement to 1e-5
    assert!(
        (peak - strength).abs() <= 1e-5 * strength,
        "peak {peak} vs strength {strength}"
    );
    let (_, a) = onset(&h);
    let s = Sym2::new(strength, 0.0, 0.0);
    let (_, ab) = brute_max(&table3(), s);
    assert!(
        mirror_distance(s, a, ab) < 0.05f64.to_radians(),
        "lead {} deg, brute {} deg",
        a.to_degrees(),
        ab.to_degrees()
    );
    // the lead ends fully open and traction free, the stress gone
    let end = h.last().unwrap();
    assert!(end.state.cracks[0].broken);
    assert!(end.state.stress.max_abs() < 1e-6, "{:?}", end.state.stress);
    // the fully open lead transmits no traction while it opens
    for r in h
        .iter()
        .filter(|r| r.state.n_cracks > 0 && r.state.cracks[0].broken)
    {
        let t = traction(r.state.stress, r.state.cracks[0].angle);
        assert!(t.tn.abs() < 1e-6 && t.tt.abs() < 1e-6, "{t:?}");
    }
}

#[test]
fn pure_shear_and_uniaxial_compression_fail_at_the_independent_strengths() {
    let (p, h) = load("pure-shear");
    common("pure-shear", &p, &h);
    let strength = brute_strength(&table3(), Sym2::new(0.0, 0.0, 1.0));
    let peak = h
        .iter()
        .map(|r| r.state.stress.xy)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        (peak - strength).abs() <= 1e-5 * strength,
        "pure shear: peak {peak} vs strength {strength}"
    );
    let (_, a) = onset(&h);
    let s = Sym2::new(0.0, 0.0, strength);
    let (_, ab) = brute_max(&table3(), s);
    assert!(
        mirror_distance(s, a, ab) < 0.05f64.to_radians(),
        "pure shear: lead {} deg, brute {} deg",
        a.to_degrees(),
        ab.to_degrees()
    );

    let (p, h) = load("uniaxial-compression");
    common("uniaxial-compression", &p, &h);
    let strength = brute_strength(&table3(), Sym2::new(0.0, -1.0, 0.0));
    let peak = h
        .iter()
        .map(|r| -r.state.stress.yy)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        (peak - strength).abs() <= 1e-5 * strength,
        "uniaxial compression: peak {peak} vs strength {strength}"
    );
    let (_, a) = onset(&h);
    let s = Sym2::new(0.0, -strength, 0.0);
    let (_, ab) = brute_max(&table3(), s);
    assert!(
        mirror_distance(s, a, ab) < 0.05f64.to_radians(),
        "uniaxial compression: lead {} deg, brute {} deg",
        a.to_degrees(),
        ab.to_degrees()
    );
}

#[test]
fn equibiaxial_tension_fails_exactly_at_tau_nf() {
    let (p, h) = load("biaxial-tension");
    common("biaxial-tension", &p, &h);
    let k = onset(&h).0;
    // last elastic state below tau_nf, the cracked state on the surface: s1 = tau_nf (B_n = 0, tau_t = 0)
    // the crack forms in the first increment whose elastic trial passes s1 = tau_nf
    let s1_prev = h[k - 1].state.stress.principal().s1;
    let el = p.material.elastic();
    let de = h[k].strain - h[k - 1].strain;
    let s1_trial = (h[k - 1].state.stress + el.stress(de)).principal().s1;
    assert!(s1_prev < 300.0 && s1_trial > 300.0, "{s1_prev} {s1_trial}");
    let peak = h
        .iter()
        .map(|r| r.state.stress.principal().s1)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!((peak - 300.0).abs() < 1e-5 * 300.0, "peak {peak}");
    // every direction fails at once: the second crack follows in the same increment
    assert_eq!(h[k].state.n_cracks, 2);
}

#[test]
fn rotating_path_forms_a_second_crack() {
    let (p, h) = load("rotating");
    common("rotating", &p, &h);
    let k1 = onset(&h).0;
    let k2 = h
        .iter()
        .position(|r| r.state.n_cracks == 2)
        .expect("no second crack");
    assert!(k2 > k1, "second crack at {k2}, first at {k1}");
    let end = h.last().unwrap();
    let (a, b) = (end.state.cracks[0].angle, end.state.cracks[1].angle);
    assert!(line_distance(a, b) >= seaice::material::decohesive::MIN_SEPARATION - 1e-12);
    // the first crack formed in the first leg (uniaxial tension), the second only after it
    let leg1 = p.legs[0].steps;
    assert!(k1 <= leg1 && k2 > leg1, "k1 {k1} k2 {k2}");
}

#[test]
fn closing_path_ends_closed_with_compression() {
    let (p, h) = load("closing");
    common("closing", &p, &h);
    let pm = table3();
    let end = h.last().unwrap();
    let c = end.state.cracks[0];
    assert!(c.broken, "the lead never opened fully");
    assert_eq!(c.un, 0.0);
    let t = traction(end.state.stress, c.angle);
    assert!(t.tn < -10.0, "normal traction {t:?}");
    // F_n <= tol throughout (fully open: f_n = 0), the open lead traction free, u_n shrinking on closing
    // the last leg reverses the load
    let reverse_start: usize = p.legs[..p.legs.len() - 1].iter().map(|l| l.steps).sum();
    let mut last_un = f64::INFINITY;
    for (k, r) in h.iter().enumerate().filter(|(_, r)| r.state.n_cracks > 0) {
        let c = r.state.cracks[0];
        let f = failure::f_n(&pm, r.state.stress, c.angle, c.softening(&pm));
        assert!(f <= 1e-9, "row {k}: F_n = {f}");
        if c.broken && c.un > 0.0 {
            let t = traction(r.state.stress, c.angle);
            assert!(t.tn.abs() < 1e-6 && t.tt.abs() < 1e-6, "row {k}: {t:?}");
        }
        if k > reverse_start {
            assert!(c.un <= last_un + 1e-12, "row {k}: u_n grew on closing");
            last_un = c.un;
        }
    }
}

#[test]
fn confined_compression_runs_and_stays_admissible() {
    let (p, h) = load("confined-compression");
    common("confined-compression", &p, &h);
    assert!(h.last().unwrap().state.n_cracks >= 1);
    // while elastic, sigma_xx = nu sigma_yy (e_xx = 0)
    let nu = p.material.elastic().nu;
    for r in h.iter().take_while(|r| r.state.n_cracks == 0).skip(1) {
        assert!(
            (r.state.stress.xx - nu * r.state.stress.yy).abs() < 1e-9 * r.state.stress.yy.abs()
        );
    }
}

#[test]
fn outputs_are_written() {
    let (p, h) = load("uniaxial-tension");
    let out = std::env::temp_dir().join(format!("seaice-point-{}", std::process::id()));
    driver::write_outputs(&p, &h, &out).unwrap();
    let csv = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with(
        "time,exx,eyy,exy,sxx,syy,sxy,s1,s2,F,cracks,crack1_angle_deg,crack1_un,crack1_ut,crack1_fn"
    ));
    assert!(header.contains("crack2_angle_deg") && header.ends_with("dissipation"));
    assert_eq!(csv.lines().count(), h.len() + 1);
    for f in ["stress-strain.svg", "jumps.svg", "failure.svg"] {
        let svg = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(svg.contains("<svg"), "{f}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

fn parse_err(text: &str) -> String {
    PointPath::parse(text, Path::new("p.toml"))
        .unwrap_err()
        .to_string()
}

#[test]
fn path_file_errors_name_file_key_and_value() {
    let base = "material = \"table3\"\nlength = 625.0\n";
    let e = parse_err(&format!(
        "{base}[[leg]]\nduration = 1.0\nsteps = 10\nstrain = {{ xx = 1e-3 }}\nstress = {{ xx = 5.0 }}\n"
    ));
    assert!(
        e.contains("p.toml") && e.contains("leg[1].xx") && e.contains("exactly one"),
        "{e}"
    );
    let e = parse_err(&format!("{base}[[leg]]\nduration = 1.0\nsteps = 0\n"));
    assert!(e.contains("leg[1].steps") && e.contains('0'), "{e}");
    let e = parse_err(&format!("{base}[[leg]]\nduration = -1.0\nsteps = 3\n"));
    assert!(e.contains("leg[1].duration") && e.contains("-1"), "{e}");
    let e = parse_err(&format!(
        "{base}[[leg]]\nduration = 1.0\nsteps = 3\nstrian = {{ xx = 1.0 }}\n"
    ));
    assert!(e.contains("strian"), "{e}");
    let e = parse_err(&format!(
        "{base}[[leg]]\nduration = 1.0\nsteps = 3\nstrain = {{ zz = 1.0 }}\n"
    ));
    assert!(e.contains("zz"), "{e}");
    let e =
        parse_err("material = \"table9\"\nlength = 625.0\n[[leg]]\nduration = 1.0\nsteps = 3\n");
    assert!(e.contains("table9") && e.contains("material"), "{e}");
    let e = parse_err("material = \"table3\"\nlength = 0.0\n[[leg]]\nduration = 1.0\nsteps = 3\n");
    assert!(e.contains("length"), "{e}");
    let e = parse_err(base);
    assert!(e.contains("leg"), "{e}");
    // inline material table
    let p = PointPath::parse(
        "material = { preset = \"table3\", tau_nf = 250.0 }\nlength = 100.0\n[[leg]]\nduration = 1.0\nsteps = 2\nstrain = { xx = 1e-5 }\n",
        Path::new("p.toml"),
    )
    .unwrap();
    assert!(matches!(p.material, Material::Decohesive { params, .. } if params.tau_nf == 250.0));
    assert_eq!(p.name, "p");
}

/// Increments of `closing.toml`: every leg in `n` increments, n = 10, 100, 1000, against
/// n = 10000. With sub-stepping (the default) the end state (closed lead in compression) is the
/// same to 0.1 % of the stress for every n (6e-4 at n = 100: the onset of flow on the second lead
/// in the last increment is not a located event); without it (`substep_tolerance = 0`, one update per
/// increment) the error is first order and decreases with n (validation/point-increments.md).
#[test]
fn closing_path_converges_with_increment_size() {
    let base = PointPath::load(&dir().join("closing.toml")).unwrap();
    for substep in [true, false] {
        let with_steps = |n: usize| {
            let mut p = base.clone();
            if !substep {
                p.substep = None;
            }
            for l in &mut p.legs {
                l.steps = n;
            }
            p
        };
        let t0 = std::time::Instant::now();
        let fine = *driver::run(&with_steps(10000)).unwrap().last().unwrap();
        eprintln!(
            "sub-stepping {substep}: n = 10000 (reference): {:?}",
            t0.elapsed()
        );
        let scale = fine.state.stress.max_abs();
        let mut errs = Vec::new();
        for n in [10usize, 100, 1000] {
            let h = driver::run(&with_steps(n)).unwrap();
            let end = *h.last().unwrap();
            let es = (end.state.stress - fine.state.stress).max_abs() / scale;
            assert_eq!(
                end.state.cracks[0].un, 0.0,
                "n = {n}: the lead did not close"
            );
            eprintln!(
                "n = {n}: stress error {es:.3e} (relative to max |sigma| = {scale:.1} Pa), cracks {}",
                end.state.n_cracks
            );
            errs.push(es);
        }
        if substep {
            assert!(errs.iter().all(|&e| e < 1e-3), "{errs:?}");
        } else {
            assert!(errs[1] < errs[0] && errs[2] < errs[1], "{errs:?}");
        }
    }
}

/// Every shipped Table 3 path also runs with `flow = "dissipative"` (the path file with
/// `material = "table3"` replaced by `material = { preset = "table3", flow = "dissipative" }`):
/// the common checks (finite rows, `F <= 1e-9` after every increment, `u_n >= 0`), `u_c >= 0`, and
/// the dissipated energy density never decreasing (to round-off, 1e-12 Pa). While every crack of the
/// printed path's history carries tension (`tau_n >= 0`) the two flows give the same increments
/// (tests/decohesive.rs), so the histories agree up to that row: stresses to 1e-7 Pa, jumps to
/// 1e-7 m, dissipation to 1e-7 Pa, the same cracks with the same fully-open flags (the mixed
/// control is solved to 1e-9 Pa per increment; the flows may converge from different starts).
/// Every path also runs with 37 increments per leg (same checks but the comparison).
/// Regression: the dissipative uniaxial-tension path stopped at leg 2, increment 945 (the mixed
/// solve from the elastic start converged to a local minimum of the residual that is not a root)
/// and, past that, took the solution where the lead loses its cohesion (increment 989).
#[test]
fn every_table3_path_runs_with_the_dissipative_flow() {
    let mut names: Vec<String> = std::fs::read_dir(dir())
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension().is_some_and(|x| x == "toml"))
                .then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    names.sort();
    let mut ran = Vec::new();
    for name in &names {
        let file = dir().join(format!("{name}.toml"));
        let text = std::fs::read_to_string(&file).unwrap();
        if !text.lines().any(|l| l == "material = \"table3\"") {
            continue;
        }
        let text_d = text
            .lines()
            .map(|l| {
                if l == "material = \"table3\"" {
                    "material = { preset = \"table3\", flow = \"dissipative\" }"
                } else {
                    l
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        let pd = PointPath::parse(&text_d, &file).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            matches!(pd.material, Material::Decohesive { params, .. }
                if params.flow == seaice::material::decohesive::Flow::Dissipative),
            "{name}: not the dissipative flow"
        );
        let (_, hp) = load(name);
        let hd = driver::run(&pd).unwrap_or_else(|e| panic!("{name} (dissipative): {e}"));
        common(&format!("{name} (dissipative)"), &pd, &hd);
        assert_eq!(hd.len(), hp.len(), "{name}");
        let mut last = 0.0f64;
        for (k, r) in hd.iter().enumerate() {
            for c in r.state.live_cracks() {
                assert!(c.uc >= 0.0, "{name}: row {k}: u_c = {}", c.uc);
            }
            let d = r.state.dissipation();
            assert!(
                d >= last - 1e-12,
                "{name}: row {k}: dissipation {d} < {last}"
            );
            last = last.max(d);
        }
        // rows while every crack of the printed history is cohesive and in tension (once a crack
        // is fully open, a free surface, the mixed-control state is not unique: with the stress
        // targets met its jumps and the free strains form a one-parameter family, which each
        // run's iteration picks from, and its tractions are zero to rounding, of either sign)
        let tension = hp
            .iter()
            .position(|r| {
                r.state
                    .live_cracks()
                    .iter()
                    .any(|c| c.broken || traction(r.state.stress, c.angle).tn < 0.0)
            })
            .unwrap_or(hp.len());
        for k in 0..tension {
            let (a, b) = (&hp[k].state, &hd[k].state);
            assert_eq!(a.n_cracks, b.n_cracks, "{name}: row {k}");
            let ds = (a.stress - b.stress).max_abs();
            assert!(ds <= 1e-7, "{name}: row {k}: stresses differ by {ds:e} Pa");
            for (ca, cb) in a.live_cracks().iter().zip(b.live_cracks()) {
                assert_eq!(ca.broken, cb.broken, "{name}: row {k}");
                let dj = (ca.un - cb.un).abs().max((ca.ut - cb.ut).abs());
                assert!(dj <= 1e-7, "{name}: row {k}: jumps differ by {dj:e} m");
                assert_eq!(cb.uc, 0.0, "{name}: row {k}: u_c = {} in tension", cb.uc);
            }
            let dd = (a.dissipation() - b.dissipation()).abs();
            assert!(dd <= 1e-7, "{name}: row {k}: dissipation differs by {dd:e}");
        }
        eprintln!(
            "{name}: {} rows, printed lead in tension through row {}",
            hp.len(),
            tension as i64 - 1
        );
        if name == "uniaxial-tension" {
            // the printed lead stays in tension until it is fully open (the increment after the
            // last cohesive row), so the whole cohesive part of the path is compared
            let open = hp
                .iter()
                .position(|r| r.state.n_cracks > 0 && r.state.cracks[0].broken)
                .unwrap();
            assert!(tension >= open, "tension until {tension}, open at {open}");
            assert!(open > 500 + 989, "{open}");
            let end = hd.last().unwrap();
            assert!(end.state.cracks[0].broken);
            assert!(end.state.stress.max_abs() < 1e-6, "{:?}", end.state.stress);
        }
        // coarse increments (every leg in 37): the first increment of a leg after the lead formed
        // has no continuation start and is large (pure shear: leg 2, increment 1 did not converge
        // from the elastic start; the solve falls back to a continuation in the increment's size)
        let mut coarse = pd.clone();
        for l in &mut coarse.legs {
            l.steps = 37;
        }
        let hc = driver::run(&coarse).unwrap_or_else(|e| panic!("{name} (dissipative, 37): {e}"));
        common(&format!("{name} (dissipative, 37 per leg)"), &coarse, &hc);
        for w in hc.windows(2) {
            assert!(w[1].state.dissipation() >= w[0].state.dissipation() - 1e-12);
        }
        ran.push(name.clone());
    }
    assert!(ran.len() >= 7, "{ran:?}");
}
