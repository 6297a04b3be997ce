//! Runs that lose nothing: bitwise resume from checkpoint files (library and binary, after SIGKILL
//! and after Ctrl-C), NaN detection naming the point and the step, and no half-written outputs.
mod common;

use common::{model, scene};
use seaice::mpm::MpmError;
use seaice::mpm::checkpoint::{Checkpoint, LoopState, SceneSource};
use seaice::mpm::particles::Particles;
use seaice::scene::CALC2_SCENE;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Coarse calc 2 (decohesive: cracks form) with a wind reversal inside the run.
const SETS: &[&str] = &[
    "grid.cell=2500",
    "forcing.wind.velocity=[0.0, -20.0]",
    "forcing.wind.reverse_at=20000.0",
];

fn assert_bitwise(a: &Particles, b: &Particles) {
    assert_eq!(a.len(), b.len());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (name, x, y) in [
        ("x", &a.x, &b.x),
        ("y", &a.y, &b.y),
        ("vx", &a.vx, &b.vx),
        ("vy", &a.vy, &b.vy),
        ("mass", &a.mass, &b.mass),
        ("area", &a.area, &b.area),
        ("thick", &a.thick, &b.thick),
        ("conc", &a.conc, &b.conc),
        ("len", &a.len, &b.len),
    ] {
        assert!(bits(x) == bits(y), "particle array {name} differs");
    }
    for k in 0..a.len() {
        let (s, t) = (a.stress[k], b.stress[k]);
        assert_eq!(
            [s.xx.to_bits(), s.yy.to_bits(), s.xy.to_bits()],
            [t.xx.to_bits(), t.yy.to_bits(), t.xy.to_bits()],
            "stress of point {k}"
        );
        assert_eq!(a.n_cracks[k], b.n_cracks[k]);
        for (c, d) in a.cracks[k].iter().zip(&b.cracks[k]) {
            assert_eq!(
                [c.angle, c.un, c.ut, c.dissipation].map(f64::to_bits),
                [d.angle, d.un, d.ut, d.dissipation].map(f64::to_bits)
            );
            assert_eq!(c.broken, d.broken);
        }
    }
    assert_eq!(a.mat, b.mat);
    assert_eq!(a.id, b.id);
}

/// Uninterrupted vs checkpoint, drop the model, rebuild from the file's bytes, continue.
#[test]
fn resume_from_checkpoint_bytes_is_bitwise_identical() {
    let s = scene(CALC2_SCENE, SETS);
    let steps = 1400;
    let dt_of = |m: &seaice::mpm::Mpm| m.stable_dt();
    let mut a = model(&s);
    for _ in 0..steps {
        let dt = dt_of(&a);
        a.step(dt).unwrap();
    }
    assert!(
        a.particles().n_cracks.iter().any(|&n| n > 0),
        "the test needs cracked points"
    );
    let mut b = model(&s);
    for _ in 0..steps / 2 {
        let dt = dt_of(&b);
        b.step(dt).unwrap();
    }
    let src = SceneSource {
        file: "test.toml".into(),
        text: CALC2_SCENE.into(),
        overrides: SETS.iter().map(|x| x.to_string()).collect(),
    };
    let bytes = Checkpoint::of(&b, &src, &LoopState::default()).to_bytes();
    drop(b);
    let ck = Checkpoint::from_bytes(&bytes, "mem").unwrap();
    assert_eq!(ck.scene, src);
    let mut c = model(&s);
    ck.restore_into(&mut c).unwrap();
    for _ in 0..steps - steps / 2 {
        let dt = dt_of(&c);
        c.step(dt).unwrap();
    }
    assert_bitwise(a.particles(), c.particles());
    assert_eq!(a.time.to_bits(), c.time.to_bits());
    // everything but the wall-clock phase timings
    let strip = |mut s: seaice::mpm::solver::SolverState| {
        s.counters.sort_seconds = 0.0;
        s.counters.p2g_seconds = 0.0;
        s.counters.grid_seconds = 0.0;
        s.counters.g2p_seconds = 0.0;
        s
    };
    assert_eq!(strip(a.solver_state()), strip(c.solver_state()));
    // a damaged file is an error, not a panic
    for cut in [0, 5, 20, bytes.len() / 2, bytes.len() - 1] {
        assert!(Checkpoint::from_bytes(&bytes[..cut], "cut").is_err());
    }
}

/// A NaN put into one point's stress is caught the step it enters, naming that point and the step.
#[test]
fn injected_nan_in_stress_names_point_and_step() {
    let s = scene(CALC2_SCENE, &["grid.cell=2500"]);
    let mut m = model(&s);
    for _ in 0..10 {
        let dt = m.stable_dt();
        m.step(dt).unwrap();
    }
    let k = m.particles().len() / 3;
    let id = m.particles().id[k];
    m.particles_mut().stress[k].xy = f64::NAN;
    let dt = m.stable_dt();
    let e = m.step(dt).unwrap_err();
    let msg = e.to_string();
    match e {
        // caught by the stress check, or by the constitutive update of the point (its trial stress)
        MpmError::NonFinite {
            id: got,
            quantity,
            step,
            ..
        } => {
            assert_eq!((got, quantity, step), (id, "stress", 11), "{msg}");
        }
        MpmError::Material { id: got, step, .. } => {
            assert_eq!((got, step), (id, 11), "{msg}");
            assert!(
                msg.contains("non-finite") && msg.contains("stress"),
                "{msg}"
            );
        }
        other => panic!("expected a non-finite stress, got {other:?}"),
    }
    assert!(
        msg.contains(&format!("point {id} ")) && msg.contains("step 11"),
        "{msg}"
    );
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("seaice-ck-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Calc 1 at 1.25 km for half a day: a few thousand steps (a few seconds).
const RUN: &[&str] = &[
    "--set",
    "grid.cell=1250",
    "--set",
    "time.end=43200",
    "--set",
    "output.times=[43200]",
    "--set",
    "output.vtk=false",
    "--set",
    "output.figures=false",
];

fn scene_file(dir: &Path) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let p = dir.join("calc1.toml");
    std::fs::write(&p, seaice::scene::DEFAULT_SCENE).unwrap();
    p
}

fn seaice() -> Command {
    Command::new(env!("CARGO_BIN_EXE_seaice"))
}

fn uninterrupted(scene: &Path, out: &Path) -> String {
    let st = seaice()
        .args(["run", "--quiet", "--threads", "1"])
        .arg(scene)
        .args(RUN)
        .arg("--out")
        .arg(out)
        .status()
        .unwrap();
    assert!(st.success());
    std::fs::read_to_string(out.join("particles_t0000043200s.csv")).unwrap()
}

/// Starts a checkpointing run and waits until its first checkpoint file exists.
fn start_and_wait(scene: &Path, out: &Path) -> std::process::Child {
    let child = seaice()
        .args([
            "run",
            "--quiet",
            "--threads",
            "1",
            "--checkpoint-every",
            "100",
        ])
        .arg(scene)
        .args(RUN)
        .arg("--out")
        .arg(out)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while !out.join("checkpoint.bin").exists() {
        assert!(t0.elapsed() < Duration::from_secs(60), "no checkpoint");
        std::thread::sleep(Duration::from_millis(2));
    }
    child
}

fn resume(out: &Path) -> String {
    let o = seaice()
        .args(["run", "--quiet", "--threads", "1", "--resume"])
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read_to_string(out.join("particles_t0000043200s.csv")).unwrap()
}

#[test]
fn sigkill_then_resume_matches_uninterrupted_run() {
    let d = tmp("kill");
    let sc = scene_file(&d);
    let full = uninterrupted(&sc, &d.join("full"));
    let out = d.join("killed");
    let mut child = start_and_wait(&sc, &out);
    child.kill().unwrap(); // SIGKILL
    let st = child.wait().unwrap();
    assert!(
        !st.success(),
        "the run finished before the kill: lengthen it"
    );
    assert!(!out.join("particles_t0000043200s.csv").exists());
    let resumed = resume(&out);
    assert!(resumed == full, "resumed particle CSV differs");
    assert!(
        !out.join("checkpoint.bin").exists(),
        "the completed run left its checkpoint"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn ctrl_c_writes_checkpoint_and_exits_with_message() {
    let d = tmp("int");
    let sc = scene_file(&d);
    let full = uninterrupted(&sc, &d.join("full"));
    let out = d.join("int");
    let child = start_and_wait(&sc, &out);
    unsafe {
        libc::kill(child.id() as i32, libc::SIGINT);
    }
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("error:")
            && err.contains("interrupted at step")
            && err.contains("--resume"),
        "{err}"
    );
    assert!(!err.contains("panicked"));
    let resumed = resume(&out);
    assert!(resumed == full, "resumed particle CSV differs");
    let _ = std::fs::remove_dir_all(&d);
}

/// Kill runs in the middle of heavy output (a snapshot every few steps): every file with a final
/// name is complete (parses, one row per point, no NaN); temporaries are hidden `.NAME.tmp-PID`.
#[test]
fn killed_during_output_leaves_no_half_written_file() {
    let d = tmp("out");
    let sc = scene_file(&d);
    let times: Vec<String> = (1..400).map(|k| format!("{}", k as f64 * 100.0)).collect();
    let times = format!("output.times=[{}]", times.join(","));
    for (r, wait_ms) in [30u64, 70, 120, 200].into_iter().enumerate() {
        let out = d.join(format!("r{r}"));
        let mut child = seaice()
            .args(["run", "--quiet", "--threads", "1"])
            .arg(&sc)
            .args(["--set", "time.end=40000", "--set", &times])
            .args(["--set", "output.figures=false"])
            .arg("--out")
            .arg(&out)
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(wait_ms));
        child.kill().unwrap();
        child.wait().unwrap();
        let Ok(rd) = std::fs::read_dir(&out) else {
            continue;
        };
        for e in rd {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            if name.starts_with('.') {
                assert!(name.contains(".tmp-"), "{name}");
                continue;
            }
            let p = out.join(&name);
            if name.ends_with(".csv") && name.starts_with("particles_") {
                let mut rdr = csv::Reader::from_path(&p).unwrap();
                let ncol = rdr.headers().unwrap().len();
                let mut rows = 0;
                for rec in rdr.records() {
                    let rec = rec.unwrap_or_else(|e| panic!("{name}: {e}"));
                    assert_eq!(rec.len(), ncol, "{name}");
                    for f in rec.iter() {
                        let v: f64 = f.parse().unwrap_or_else(|_| panic!("{name}: {f}"));
                        assert!(v.is_finite(), "{name}");
                    }
                    rows += 1;
                }
                assert_eq!(rows, 800, "{name}");
            } else if name.ends_with(".vtp") {
                let t = std::fs::read_to_string(&p).unwrap();
                assert!(
                    t.starts_with("<?xml") && t.trim_end().ends_with("</VTKFile>"),
                    "{name}"
                );
                assert!(t.trim_end().lines().count() > 800, "{name}");
            }
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A checkpoint file damaged on disk (one byte flipped in its middle, or 8 bytes overwritten with
/// 0xff) is refused with the checksum message, names the file and does not run; the intact copy
/// of the same file still resumes to the uninterrupted result.
#[test]
fn corrupted_checkpoint_is_refused_and_the_intact_one_resumes() {
    let d = tmp("corrupt");
    let sc = scene_file(&d);
    let full = uninterrupted(&sc, &d.join("full"));
    let out = d.join("killed");
    let mut child = start_and_wait(&sc, &out);
    child.kill().unwrap();
    child.wait().unwrap();
    let ck = out.join("checkpoint.bin");
    let good = std::fs::read(&ck).unwrap();
    assert!(Checkpoint::from_bytes(&good, "intact").is_ok());
    let mid = good.len() / 2;
    let mut flipped = good.clone();
    flipped[mid] ^= 0x01;
    let mut ff = good.clone();
    ff[mid..mid + 8].fill(0xff);
    for bad in [flipped, ff] {
        assert_ne!(bad, good);
        std::fs::write(&ck, &bad).unwrap();
        let o = seaice()
            .args(["run", "--quiet", "--threads", "1", "--resume"])
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.starts_with("error:")
                && err.contains(&format!(
                    "checkpoint {} is corrupted: checksum mismatch",
                    ck.display()
                )),
            "{err}"
        );
        assert!(!err.contains("panicked"));
        assert!(!out.join("particles_t0000043200s.csv").exists());
        assert!(matches!(
            Checkpoint::from_bytes(&bad, "mem"),
            Err(seaice::mpm::checkpoint::CheckpointError::Corrupted { .. })
        ));
    }
    std::fs::write(&ck, &good).unwrap();
    let resumed = resume(&out);
    assert!(resumed == full, "resumed particle CSV differs");
    let _ = std::fs::remove_dir_all(&d);
}

/// A checkpoint of another format version is refused with the version message (before the
/// checksum is looked at).
#[test]
fn other_checkpoint_version_is_refused_by_version() {
    let s = scene(CALC2_SCENE, SETS);
    let m = model(&s);
    let mut bytes = Checkpoint::of(&m, &SceneSource::default(), &LoopState::default()).to_bytes();
    assert!(Checkpoint::from_bytes(&bytes, "mem").is_ok());
    bytes[11..15].copy_from_slice(&3u32.to_le_bytes());
    let e = Checkpoint::from_bytes(&bytes, "mem")
        .unwrap_err()
        .to_string();
    assert!(e.contains("format version 3, this build reads 5"), "{e}");
}
