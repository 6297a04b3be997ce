//! `seaice run`: outputs, overrides, exit status.
use std::process::Command;

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("seaice-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn run_writes_snapshots_vtk_figures_and_summary() {
    let out = tmp("ok");
    let st = Command::new(env!("CARGO_BIN_EXE_seaice"))
        .args([
            "run",
            "--quiet",
            "--set",
            "grid.cell=5000",
            "--set",
            "time.end=86400",
            "--set",
            "output.times=[0, 43200, 86400]",
            "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let csv = std::fs::read_to_string(out.join("particles_t0000086400s.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "x",
        "y",
        "vx",
        "vy",
        "sxx",
        "syy",
        "sxy",
        "mass",
        "area",
        "n_cracks",
        "crack1_angle_deg",
        "crack1_un",
        "crack1_ut",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "missing column {col} in {header}"
        );
    }
    assert_eq!(csv.lines().count(), 1 + 200);
    assert!(!csv.contains("NaN") && !csv.contains("inf"));
    let vtk = std::fs::read_to_string(out.join("particles_t0000043200s.vtp")).unwrap();
    assert!(
        vtk.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\"")
            && vtk.contains("NumberOfPoints=\"200\"")
            && vtk.contains("Name=\"syy\"")
            && vtk.contains("Name=\"crack1_ut\"")
    );
    let pvd = std::fs::read_to_string(out.join("particles.pvd")).unwrap();
    assert!(
        pvd.contains(
            "timestep=\"43200\" group=\"\" part=\"0\" file=\"particles_t0000043200s.vtp\""
        )
    );
    let fields = std::fs::read_to_string(out.join("fields_t0000043200s.csv")).unwrap();
    assert!(fields.starts_with("x,y,u,v,h,A,div,shear\n"));
    assert!(out.join("fields_t0000043200s.vti").exists() && out.join("fields.pvd").exists());
    assert!(
        out.join("syy_t0000000000s.svg").exists() && out.join("velocity_t0000086400s.svg").exists()
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for k in [
        "steps",
        "dt_min",
        "dt_mean",
        "dt_max",
        "simulated_time",
        "wall_seconds",
        "particle_steps_per_second",
        "kinetic_energy",
        "elastic_energy",
        "max_speed",
    ] {
        assert!(s[k].is_number(), "summary lacks {k}");
    }
    assert_eq!(s["simulated_time"].as_f64().unwrap(), 86400.0);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_fresh_run_replaces_an_earlier_runs_outputs_and_keeps_other_files() {
    let out = tmp("rerun");
    let run = |times: &str| {
        let st = Command::new(env!("CARGO_BIN_EXE_seaice"))
            .args([
                "run",
                "mpm/schulkes-calc1.toml",
                "--quiet",
                "--set",
                "grid.cell=5000",
                "--set",
                "time.end=86400",
                "--set",
                times,
                "--out",
            ])
            .arg(&out)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .status()
            .unwrap();
        assert!(st.success());
    };
    run("output.times=[0.0, 86400.0]");
    assert!(out.join("particles_t0000000000s.csv").exists());
    assert!(out.join("particles_t0000086400s.vtp").exists());
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::write(out.join("particles_of_mine.csv"), "mine").unwrap();
    run("output.times=[43200.0]");
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert!(
        names.iter().any(|n| n == "particles_t0000043200s.csv"),
        "{names:?}"
    );
    assert!(
        !names
            .iter()
            .any(|n| n.contains("t0000000000s") || n.contains("t0000086400s")),
        "stale snapshots left: {names:?}"
    );
    assert!(names.iter().any(|n| n == "notes.txt"));
    assert!(names.iter().any(|n| n == "particles_of_mine.csv"));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn thread_and_step_counts_out_of_range_are_usage_errors() {
    for (args, must) in [
        (&["run", "--threads", "5000"][..], "1024"),
        (&["bench", "--threads", "2000"][..], "1024"),
        (
            &["bench", "--particles", "3200", "--steps", "0"][..],
            "--steps",
        ),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_seaice"))
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(must) && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn bad_scene_exits_nonzero_with_a_named_error() {
    let out = tmp("bad");
    let o = Command::new(env!("CARGO_BIN_EXE_seaice"))
        .args(["run", "--quiet", "--set", "grid.cell=-1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("grid.cell") && e.contains("-1"), "{e}");
}

#[test]
fn failed_run_writes_the_last_good_state_and_exits_nonzero() {
    // the ice drifts off an open grid edge after ~1.2 days
    let out = tmp("fail");
    let o = Command::new(env!("CARGO_BIN_EXE_seaice"))
        .args([
            "run",
            "--quiet",
            "--set",
            "grid.cell=5000",
            "--set",
            "grid.boundary.bottom=\"open\"",
            "--set",
            "output.figures=false",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("left the grid") && e.contains("step") && e.contains("last good state"),
        "{e}"
    );
    let good: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|d| d.ok())
        .filter(|d| {
            d.file_name()
                .to_string_lossy()
                .starts_with("particles_last_good")
        })
        .collect();
    assert!(!good.is_empty());
    // named by its time to the millisecond (the last good state's time is any step's)
    for d in &good {
        let n = d.file_name().to_string_lossy().into_owned();
        let t = n
            .strip_prefix("particles_last_good_t")
            .and_then(|r| r.split_once("s."))
            .map(|(t, _)| t.to_string())
            .unwrap_or_default();
        let frac = t.split_once('.').map(|(_, f)| f.len()).unwrap_or(0);
        assert!(t.parse::<f64>().is_ok() && frac >= 3, "{n}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

/// Runs the default scene with `args`, returns the output directory's file names and the
/// summary's snapshot tags.
fn run_tags(name: &str, args: &[&str]) -> (std::path::PathBuf, Vec<String>, Vec<String>) {
    let out = tmp(name);
    let o = Command::new(env!("CARGO_BIN_EXE_seaice"))
        .args(["run", "--quiet"])
        .args(args)
        .args(["--set", "output.vtk=false", "--set", "output.figures=false"])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|d| d.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("particles_"))
        .collect();
    files.sort();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let tags = s["snapshots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap().to_string())
        .collect();
    (out, files, tags)
}

#[test]
fn sub_second_snapshot_times_get_distinct_names() {
    let (out, files, tags) = run_tags(
        "subsec",
        &[
            "mpm/bench-block.toml",
            "--set",
            "grid.cell=0.02",
            "--set",
            "output.times=[0.001,0.002,0.003]",
            "--set",
            "output.csv=true",
        ],
    );
    assert_eq!(
        files,
        [
            "particles_t0000000000.001s.csv",
            "particles_t0000000000.002s.csv",
            "particles_t0000000000.003s.csv"
        ]
    );
    assert_eq!(
        tags,
        ["t0000000000.001s", "t0000000000.002s", "t0000000000.003s"]
    );
    // each file holds its own state (the block moves between the snapshots)
    let a = std::fs::read_to_string(out.join(&files[0])).unwrap();
    let b = std::fs::read_to_string(out.join(&files[2])).unwrap();
    assert_ne!(a, b);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn a_snapshot_time_a_tiny_fraction_of_a_step_away_is_reached_without_a_step() {
    // 1e-300 s after the start: a step that short would overflow the nodal m / dt of the ice
    // (node masses ~1e10 kg), and the run failed with a non-finite trial stress
    let (out, files, tags) = run_tags(
        "tinystep",
        &[
            "--set",
            "grid.cell=5000",
            "--set",
            "time.end=3600",
            "--set",
            "output.times=[1e-300, 3600]",
        ],
    );
    assert_eq!(
        files,
        [
            "particles_t0000000000.000000000s.csv",
            "particles_t0000003600.000000000s.csv"
        ]
    );
    assert_eq!(tags.len(), 2);
    // the first is the initial state (at rest), the second has moved
    let csv = |f: &str| std::fs::read_to_string(out.join(f)).unwrap();
    let (a, b) = (csv(&files[0]), csv(&files[1]));
    assert!(!a.contains("NaN") && !b.contains("NaN"));
    assert_ne!(a, b);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn fractional_times_of_large_runs_do_not_round_to_the_same_name() {
    let (out, files, tags) = run_tags(
        "frac",
        &[
            "--set",
            "grid.cell=5000",
            "--set",
            "time.end=43200.4",
            "--set",
            "output.times=[43200, 43200.2, 43200.4]",
        ],
    );
    assert_eq!(
        files,
        [
            "particles_t0000043200.0s.csv",
            "particles_t0000043200.2s.csv",
            "particles_t0000043200.4s.csv"
        ]
    );
    assert_eq!(tags, ["t0000043200.0s", "t0000043200.2s", "t0000043200.4s"]);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn whole_second_runs_keep_their_names() {
    let (out, files, tags) = run_tags(
        "whole",
        &[
            "--set",
            "grid.cell=5000",
            "--set",
            "time.end=86400",
            "--set",
            "output.times=[0, 43200, 86400]",
        ],
    );
    assert_eq!(
        files,
        [
            "particles_t0000000000s.csv",
            "particles_t0000043200s.csv",
            "particles_t0000086400s.csv"
        ]
    );
    assert_eq!(tags, ["t0000000000s", "t0000043200s", "t0000086400s"]);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn snapshot_times_closer_than_a_nanosecond_are_an_error_naming_both() {
    let out = tmp("nsclash");
    let o = Command::new(env!("CARGO_BIN_EXE_seaice"))
        .args([
            "run",
            "mpm/bench-block.toml",
            "--set",
            "output.times=[0.002, 0.0010000000001, 0.001]",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.starts_with("error: mpm/bench-block.toml:")
            && e.contains("`output.times[1]` = 0.0010000000001")
            && e.contains("`output.times[2]` = 0.001 ")
            && e.contains("1e-9 s"),
        "{e}"
    );
    assert!(!out.exists());
}

#[test]
fn bench_takes_several_sizes_in_turn_and_reports_each_against_the_first() {
    let o = Command::new(env!("CARGO_BIN_EXE_seaice"))
        .args([
            "bench",
            "--particles",
            "3200,12800",
            "--steps",
            "3",
            "--repeats",
            "2",
            "--warmup",
            "1",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let cases = v.as_array().expect("one object per size");
    assert_eq!(cases.len(), 2);
    assert_eq!(cases[0]["particles"], 3200);
    assert_eq!(cases[1]["particles"], 12800);
    // each size: 1 warm-up + 2 blocks of 3 steps
    for c in cases {
        assert_eq!(c["steps_with_warmup"], 7);
        assert!(c["particle_steps_per_s"].as_f64().unwrap() > 0.0);
    }
    let r = cases[1]["ratio_to_first_blocks"].as_array().unwrap();
    let (a, b) = (
        cases[0]["particle_steps_per_s_blocks"].as_array().unwrap(),
        cases[1]["particle_steps_per_s_blocks"].as_array().unwrap(),
    );
    for k in 0..2 {
        let want = b[k].as_f64().unwrap() / a[k].as_f64().unwrap();
        assert!((r[k].as_f64().unwrap() - want).abs() <= 1e-12 * want);
    }
    assert!(cases[0].get("ratio_to_first_median").is_none());

    // a bad size among several is named
    let o = Command::new(env!("CARGO_BIN_EXE_seaice"))
        .args(["bench", "--particles", "3200,5000", "--steps", "1"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("--particles 5000") && !err.contains("panicked"),
        "{err}"
    );
}
