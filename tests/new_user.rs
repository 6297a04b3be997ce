//! Issue 24, what a new user trips over: each item through the real binary. The bad inputs with a
//! one-line error are in tests/error_catalogue.rs; here the answers, warnings, notes and files.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("seaice-user-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn seaice(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_seaice"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The last row of a CSV as a map column -> value.
fn last_row(path: &Path) -> std::collections::HashMap<String, f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let last = lines.last().unwrap();
    head.iter()
        .zip(last.split(','))
        .map(|(h, v)| (h.to_string(), v.parse::<f64>().unwrap_or(f64::NAN)))
        .collect()
}

const TENSION: &str = "material = \"table3\"\nlength = 625.0\n[[leg]]\nduration = 1.0\nsteps = STEPS\nstrain = { xx = 0.05 }\nstress = { yy = 0.0, xy = 0.0 }\n";

/// Item 1: uniaxial tension to e_xx = 0.05 in 1, 10 and 2,000 steps ends at the same stress (0.1 %)
/// and lead normal (0.05 deg): the driver sub-steps every increment to `substep_tolerance`. With
/// sub-stepping off (`substep_tolerance = 0`) one step gives the wrong answer the issue reports
/// (e_yy > 0, two open cracks) and 10 steps fail.
#[test]
fn uniaxial_tension_does_not_depend_on_the_steps() {
    let d = dir("substep");
    let run = |steps: u32, extra: &str| {
        let p = d.join(format!("t{steps}{}.toml", extra.len()));
        std::fs::write(
            &p,
            format!("{extra}{}", TENSION.replace("STEPS", &steps.to_string())),
        )
        .unwrap();
        let out = d.join(format!("o{steps}{}", extra.len()));
        let o = seaice(
            &["point", p.to_str().unwrap(), "--out", out.to_str().unwrap()],
            &d,
        );
        (o, out.join("history.csv"))
    };
    let mut ends = Vec::new();
    for steps in [1, 10, 2000] {
        let (o, h) = run(steps, "");
        assert!(o.status.success(), "{steps} steps: {}", stderr(&o));
        let r = last_row(&h);
        assert_eq!(r["cracks"], 1.0, "{steps} steps: {r:?}");
        assert!(
            r["eyy"] < 0.0,
            "{steps} steps: lateral contraction, e_yy = {}",
            r["eyy"]
        );
        ends.push((r["sxx"], r["crack1_angle_deg"]));
    }
    let (s_ref, a_ref) = ends[2];
    for (k, (s, a)) in ends.iter().enumerate() {
        assert!(
            (s - s_ref).abs() <= 1e-3 * s_ref,
            "{k}: {s} Pa vs {s_ref} Pa"
        );
        assert!((a - a_ref).abs() <= 0.05, "{k}: {a} deg vs {a_ref} deg");
    }
    // the old behaviour without sub-stepping
    let (o, h) = run(1, "substep_tolerance = 0\n");
    assert!(o.status.success());
    let r = last_row(&h);
    assert!(r["eyy"] > 0.1 && r["cracks"] == 2.0, "{r:?}");
    let (o, _) = run(10, "substep_tolerance = 0\n");
    assert!(!o.status.success());
    let _ = std::fs::remove_dir_all(&d);
}

/// Item 2: a forced CFL factor of 1.0 is stopped by the energy guard; the failed run keeps what it
/// computed: summary.json with the failure, the checkpoint of the step, the last good state.
#[test]
fn an_unstable_run_stops_with_a_summary_and_a_checkpoint() {
    let d = dir("energy");
    let out = d.join("out");
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("mpm/schulkes-calc1.toml");
    let o = seaice(
        &[
            "run",
            scene.to_str().unwrap(),
            "--quiet",
            "--force",
            "--set",
            "time.cfl=1.0",
            "--set",
            "output.figures=false",
            "--out",
            out.to_str().unwrap(),
        ],
        &d,
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("kinetic energy") && e.contains("fastest point id"),
        "{e}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let f = s["failure"].as_str().expect("a failure in summary.json");
    assert!(f.contains("kinetic energy") && f.contains("at step"), "{f}");
    assert!(s["steps"].as_u64().unwrap() > 0);
    let ck = seaice::mpm::checkpoint::Checkpoint::read(&out.join("checkpoint.bin")).unwrap();
    assert_eq!(ck.scene.overrides[0], "time.cfl=1.0");
    assert!(std::fs::read_dir(&out).unwrap().flatten().any(|e| {
        e.file_name()
            .to_string_lossy()
            .starts_with("particles_last_good_t")
    }));
    // a completed run writes no failure
    let o = seaice(
        &[
            "run",
            scene.to_str().unwrap(),
            "--quiet",
            "--set",
            "grid.cell=10000",
            "--set",
            "time.end=3600",
            "--set",
            "output.figures=false",
            "--out",
            out.to_str().unwrap(),
        ],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(s["failure"].is_null());
    let _ = std::fs::remove_dir_all(&d);
}

/// Item 3: the targets stop at the bounds and exit 1 with the best fit written; signed
/// strengths parse (-450 Pa in compression is 450 Pa) and a reachable target still fits exactly.
#[test]
fn calibration_is_bounded_and_takes_signed_strengths() {
    let d = dir("calibrate");
    let o = seaice(
        &[
            "calibrate",
            "strengths",
            "--uniaxial-tension",
            "250",
            "--uniaxial-compression",
            "600",
            "--pure-shear",
            "160",
            "--out",
            "a",
        ],
        &d,
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("cannot reach") && e.contains("fc ran to its upper bound"),
        "{e}"
    );
    let fitted = std::fs::read_to_string(d.join("a/fitted.toml")).unwrap();
    let fc: f64 = fitted
        .lines()
        .find_map(|l| l.strip_prefix("fc = "))
        .unwrap()
        .parse()
        .unwrap();
    assert!(fc <= 100.0 * 600.0 * 1.0001, "fc = {fc} Pa");
    let o = seaice(
        &[
            "calibrate",
            "strengths",
            "--uniaxial-tension",
            "250",
            "--uniaxial-compression",
            "-450",
            "--pure-shear",
            "170",
            "--out",
            "b",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("converged") && !out.contains("NOT reached"),
        "{out}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Item 4: each unit slip gives one warning line naming the key, the value and the usual range;
/// the run goes on.
#[test]
fn unit_slips_warn_and_run() {
    let d = dir("units");
    let o = seaice(
        &[
            "run",
            "--quiet",
            "--set",
            "grid.cell=10000",
            "--set",
            "ice.0.density=0.917",
            "--set",
            "time.end=3",
            "--set",
            "ice.0.length=0.625",
            "--set",
            "ice.0.material={preset=\"table3\", youngs_modulus=1.0}",
            "--set",
            "forcing.wind.velocity=[0.0, -21.5]",
            "--set",
            "output.figures=false",
            "--out",
            "out",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    let warnings: Vec<&str> = e.lines().filter(|l| l.starts_with("warning: ")).collect();
    for key in [
        "`ice.0.density` = 0.917",
        "`time.end` = 3",
        "`ice.0.length` = 0.625",
        "`ice.0.material.youngs_modulus` = 1",
        "`forcing.wind.velocity (speed)` = 21.5",
    ] {
        let w: Vec<&&str> = warnings.iter().filter(|w| w.contains(key)).collect();
        assert_eq!(w.len(), 1, "{key}: {e}");
        assert!(w[0].contains("usual range"), "{}", w[0]);
    }
    assert_eq!(warnings.len(), 5, "{e}");
    // a path file too
    std::fs::write(
        d.join("p.toml"),
        TENSION.replace("STEPS", "5").replace("625.0", "0.625"),
    )
    .unwrap();
    let o = seaice(&["point", "p.toml", "--out", "pt"], &d);
    assert!(o.status.success());
    assert!(
        stderr(&o).contains("warning: p.toml: key `length` = 0.625"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Item 5: the inline material table works for `envelope`; `--set time.end` alone clips the
/// snapshot times with a note; the closing path's comment states the normal the run gives; no file
/// cites documents the repository does not hold.
#[test]
fn the_documented_usage_works() {
    let d = dir("docs");
    let o = seaice(
        &[
            "envelope",
            "--material",
            "{ preset = \"table3\", tau_nf = 400.0 }",
            "--directions",
            "72",
            "--out",
            "env",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("env/envelope-full.png").exists());
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("mpm/schulkes-calc1.toml");
    let o = seaice(
        &[
            "run",
            scene.to_str().unwrap(),
            "--quiet",
            "--set",
            "grid.cell=10000",
            "--set",
            "time.end=86400",
            "--set",
            "output.figures=false",
            "--out",
            "run",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("note: ") && stderr(&o).contains("`output.times` 172800, 259200"));
    assert!(d.join("run/particles_t0000086400s.csv").exists());
    // closing.toml: the normal stated in its comment is the run's
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("material-tests/closing.toml")).unwrap();
    let stated: f64 = text
        .split("normal at ")
        .nth(1)
        .and_then(|s| s.split(" deg").next())
        .unwrap()
        .parse()
        .unwrap();
    let o = seaice(
        &[
            "point",
            root.join("material-tests/closing.toml").to_str().unwrap(),
            "--out",
            "closing",
        ],
        &d,
    );
    assert!(o.status.success());
    let h = std::fs::read_to_string(d.join("closing/history.csv")).unwrap();
    let head: Vec<&str> = h.lines().next().unwrap().split(',').collect();
    let col = head.iter().position(|c| *c == "crack1_angle_deg").unwrap();
    let row = h.lines().nth(500).unwrap(); // the end of leg 1
    let angle: f64 = row.split(',').nth(col).unwrap().parse().unwrap();
    assert!(
        (angle - stated).abs() < 1e-3,
        "stated {stated}, run {angle}"
    );
    // documents cited exist
    for sub in ["src", "tests", "material-tests", "mpm", "validation"] {
        for e in walk(&root.join(sub)) {
            let t = std::fs::read_to_string(&e).unwrap_or_default();
            // the names built here, so that this file does not cite them itself
            for missing in ["PHYSICS", "docs_material"].map(|n| format!("{n}.md")) {
                assert!(!t.contains(&missing), "{} cites {missing}", e.display());
            }
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}

fn walk(d: &Path) -> Vec<PathBuf> {
    let mut v = Vec::new();
    for e in std::fs::read_dir(d).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            if !p.ends_with("report") && !p.ends_with("figures") {
                v.extend(walk(&p));
            }
        } else if matches!(
            p.extension().and_then(|x| x.to_str()),
            Some("rs" | "md" | "toml")
        ) {
            v.push(p);
        }
    }
    v
}

/// Item 6: every figure of a point path, an envelope and a short run is written as SVG and PNG
/// (a PNG drawn with the embedded font, no system font needed), and their tick labels carry no
/// ".0" and no "-0"; a run's progress goes to stderr in lines when stderr is not a terminal.
#[test]
fn figures_come_as_svg_and_png_and_progress_as_lines() {
    let d = dir("figures");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let o = seaice(
        &[
            "point",
            root.join("material-tests/pure-shear.toml")
                .to_str()
                .unwrap(),
            "--out",
            "pt",
        ],
        &d,
    );
    assert!(o.status.success());
    let o = seaice(
        &[
            "run",
            "--set",
            "grid.cell=5000",
            "--set",
            "time.end=21600",
            "--set",
            "output.times=[0, 21600]",
            "--out",
            "run",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let progress: Vec<String> = stderr(&o)
        .lines()
        .filter(|l| l.starts_with("progress: "))
        .map(String::from)
        .collect();
    assert_eq!(progress.len(), 10, "{progress:?}");
    assert!(progress[9].contains("100%"));
    let mut n = 0;
    for sub in ["pt", "run"] {
        for e in std::fs::read_dir(d.join(sub)).unwrap().flatten() {
            let p = e.path();
            if p.extension().and_then(|x| x.to_str()) == Some("svg") {
                let png = std::fs::read(p.with_extension("png"))
                    .unwrap_or_else(|_| panic!("no PNG beside {}", p.display()));
                assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
                let svg = std::fs::read_to_string(&p).unwrap();
                for bad in [">0.0<", ".0<", ">-0<"] {
                    assert!(!svg.contains(bad), "{}: {bad}", p.display());
                }
                n += 1;
            }
        }
    }
    // stress-strain, jumps, failure; syy, velocity, un, ut, leads at 2 times, leads.svg
    assert!(n >= 3 + 11, "{n} figures");
    // the docs' "VTK with the CSV's fields": every column of the particle CSV, cracks included
    let csv = std::fs::read_to_string(d.join("run/particles_t0000021600s.csv")).unwrap();
    let vtp = std::fs::read_to_string(d.join("run/particles_t0000021600s.vtp")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.contains("crack1_un"));
    for col in header
        .split(',')
        .filter(|c| !["x", "y", "vx", "vy"].contains(c))
    {
        assert!(
            vtp.contains(&format!("Name=\"{col}\"")),
            "{col} not in the VTP"
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Item 7: the main job (no scene) is calc 2 with L = 5 km.
#[test]
fn the_main_job_is_the_localising_variant() {
    let d = dir("main");
    let o = seaice(
        &[
            "run",
            "--quiet",
            "--set",
            "time.end=600",
            "--set",
            "output.figures=false",
            "--out",
            "out",
        ],
        &d,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("out/summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["scene"], "schulkes-calc2-L5km");
    let scene = seaice::scene::load_scene_text(
        seaice::scene::MAIN_SCENE,
        Path::new("main.toml"),
        &["time.end=600".into()],
    )
    .unwrap();
    assert_eq!(scene.particles.len(), 3200);
    assert!(scene.particles.len.iter().all(|&l| l == 5000.0));
    let _ = std::fs::remove_dir_all(&d);
}
