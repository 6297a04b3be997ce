//! `mpirun -np N seaice run` against the serial run (feature `mpi`; needs OpenMPI's `mpirun`, and
//! as root `OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1`, which these tests set):
//! every output file byte for byte the serial run's, `summary.json` in every figure but the wall
//! times and the decomposition's own record. `.ci/run` runs them.
#![cfg(feature = "mpi")]

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_seaice");

/// Seconds a run under mpirun may take before `timeout` ends it (these runs take seconds).
const WATCHDOG: &str = "300";

/// A fresh directory under the system's temporary one.
fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("seaice-mpi-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `seaice run ARGS --out OUT --quiet` on `np` ranks (`None`: without mpirun, one thread).
fn run(np: Option<usize>, args: &[&str], out: &Path) -> std::process::Output {
    let mut c = match np {
        None => {
            let mut c = Command::new(BIN);
            c.args(["run", "--threads", "1"]);
            c
        }
        Some(n) => {
            // a watchdog: a rank left waiting fails the test instead of hanging it
            let mut c = Command::new("timeout");
            c.args([
                WATCHDOG,
                "mpirun",
                "-np",
                &n.to_string(),
                "--oversubscribe",
                BIN,
                "run",
            ]);
            c
        }
    };
    c.args(args)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env_remove("OMPI_COMM_WORLD_SIZE");
    c.output().expect("mpirun (apt-get install openmpi-bin)")
}

/// The processes whose parent is `pid` (Linux `/proc`), running this test's binary.
fn children(pid: u32) -> Vec<u32> {
    let mut v = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Some(p) = e.file_name().to_str().and_then(|s| s.parse::<u32>().ok()) else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{p}/stat")) else {
            continue;
        };
        // `pid (comm) state ppid ...`: the fields after the command's closing parenthesis
        let Some(rest) = stat.rsplit_once(')').map(|r| r.1) else {
            continue;
        };
        let ppid = rest
            .split_whitespace()
            .nth(1)
            .and_then(|s| s.parse::<u32>().ok());
        if ppid == Some(pid) && stat.contains("(seaice)") {
            v.push(p);
        }
    }
    v
}

/// The summary's figures that depend on the machine or the decomposition, not on the answers.
const NOT_ANSWERS: [&str; 10] = [
    "wall_seconds",
    "step_seconds",
    "phase_seconds",
    "particle_steps_per_second",
    "ranks",
    "imbalance",
    "imbalance_max",
    "rebalances",
    "exchange_seconds",
    "parallel_steps",
];

/// Compares every file of `serial` with `dist`'s: bytes, and `summary.json` without
/// [`NOT_ANSWERS`]. Returns the number of files compared.
fn same_outputs(serial: &Path, dist: &Path, what: &str) -> usize {
    let mut names: Vec<String> = std::fs::read_dir(serial)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    let mut other: Vec<String> = std::fs::read_dir(dist)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    other.sort();
    assert_eq!(names, other, "{what}: the same files");
    for n in &names {
        let (a, b) = (
            std::fs::read(serial.join(n)).unwrap(),
            std::fs::read(dist.join(n)).unwrap(),
        );
        if n == "summary.json" {
            let mut a: serde_json::Value = serde_json::from_slice(&a).unwrap();
            let mut b: serde_json::Value = serde_json::from_slice(&b).unwrap();
            assert!(b["ranks"].as_u64().unwrap() > 1, "{what}: ran on ranks");
            assert!(b["imbalance_max"].as_f64().unwrap() >= 1.0);
            for k in NOT_ANSWERS {
                a.as_object_mut().unwrap().remove(k);
                b.as_object_mut().unwrap().remove(k);
            }
            assert_eq!(a, b, "{what}: summary.json");
        } else {
            assert!(a == b, "{what}: {n} differs from the serial run's");
        }
    }
    names.len()
}

/// Coarse calc 2 (GIMP, decohesive, shores): 2 and 3 ranks give the serial run's files, with
/// the netCDF files and gridded fields.
#[test]
fn calc2_on_2_and_3_ranks_writes_the_serial_files() {
    let args = [
        "--set",
        "grid.cell=5000",
        "--set",
        "time.end=43200",
        "--set",
        "output.times=[0,21600,43200]",
        "--set",
        "output.netcdf=true",
    ];
    let serial = tmp("calc2-serial");
    let o = run(None, &args, &serial);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for np in [2, 3] {
        let d = tmp(&format!("calc2-np{np}"));
        let o = run(Some(np), &args, &d);
        assert!(
            o.status.success(),
            "np {np}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let n = same_outputs(&serial, &d, &format!("calc 2 on {np} ranks"));
        assert!(n > 20, "{n} files");
        std::fs::remove_dir_all(&d).unwrap();
    }
    std::fs::remove_dir_all(&serial).unwrap();
}

/// Linear shape functions (calc 1's), on 2 ranks.
#[test]
fn calc1_linear_on_2_ranks_writes_the_serial_files() {
    let args = [
        "mpm/schulkes-calc1.toml",
        "--set",
        "grid.cell=5000",
        "--set",
        "time.end=21600",
        "--set",
        "output.times=[21600]",
        "--set",
        "output.figures=false",
    ];
    let serial = tmp("calc1-serial");
    let o = run(None, &args, &serial);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let d = tmp("calc1-np2");
    let o = run(Some(2), &args, &d);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    same_outputs(&serial, &d, "calc 1 on 2 ranks");
    std::fs::remove_dir_all(&d).unwrap();
    std::fs::remove_dir_all(&serial).unwrap();
}

/// The box test (issue 22) at 32 km for 6 hours, both rheologies: analytic wind and current fields
/// per node, no-slip walls, evolving thickness and concentration; 2 and 3 ranks write the serial
/// run's files.
#[test]
fn box_test_on_2_and_3_ranks_writes_the_serial_files() {
    for scene in ["mpm/mehlmann-box.toml", "mpm/mehlmann-box-vp.toml"] {
        let args = [
            scene,
            "--set",
            "grid.cell=32000",
            "--set",
            "time.end=21600",
            "--set",
            "output.times=[10800, 21600]",
            "--set",
            "output.figures=false",
        ];
        let serial = tmp("box-serial");
        let o = run(None, &args, &serial);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        for np in [2, 3] {
            let d = tmp(&format!("box-np{np}"));
            let o = run(Some(np), &args, &d);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            same_outputs(&serial, &d, &format!("{scene} on {np} ranks"));
            std::fs::remove_dir_all(&d).unwrap();
        }
        std::fs::remove_dir_all(&serial).unwrap();
    }
}

/// A scheme that is not decomposed is refused with one line naming the key.
#[test]
fn an_undecomposed_scheme_is_refused() {
    let d = tmp("musl");
    let o = run(
        Some(2),
        &[
            "--set",
            "grid.cell=5000",
            "--set",
            "time.end=600",
            "--set",
            "output.times=[600]",
            "--set",
            "solver.update=\"musl\"",
        ],
        &d,
    );
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("solver.update") && e.contains("usl"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// Interrupted on 2 ranks (SIGINT to mpirun, which passes it to the ranks: each writes its
/// checkpoint file and rank 0 the slabs file), resumed on 2 ranks: the serial run's files; a
/// resume on another number of ranks is refused.
#[test]
fn an_interrupted_run_on_2_ranks_resumes_to_the_serial_files() {
    let args = [
        "--set",
        "grid.cell=5000",
        "--set",
        "time.end=864000",
        "--set",
        "output.times=[0,864000]",
        "--set",
        "output.figures=false",
    ];
    let d = tmp("resume-np2");
    let mut c = Command::new("mpirun");
    c.args(["-np", "2", "--oversubscribe", BIN, "run"])
        .args(args)
        .arg("--out")
        .arg(&d)
        .args(["--quiet", "--checkpoint-every", "50"])
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .stderr(std::process::Stdio::null());
    let mut child = c.spawn().expect("mpirun");
    // once the run is under way (its first checkpoint written), interrupt it
    let first = d.join("checkpoint.ranks");
    let t0 = std::time::Instant::now();
    while !first.exists() && t0.elapsed().as_secs() < 120 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // SIGINT to the ranks themselves (mpirun would follow a signal of its own with SIGKILL
    // after a few seconds, which a loaded machine may not leave them to write their files)
    let ranks = children(child.id());
    assert_eq!(ranks.len(), 2, "the ranks are mpirun's children: {ranks:?}");
    for pid in ranks {
        // SAFETY: a signal to a process this test started
        unsafe { libc::kill(pid as libc::pid_t, libc::SIGINT) };
    }
    let t1 = std::time::Instant::now();
    let st = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        if t1.elapsed().as_secs() > 300 {
            let _ = child.kill();
            panic!("the interrupted ranks did not stop within 300 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    assert!(
        !st.success(),
        "the run ended before the interrupt: make it longer"
    );
    for f in [
        "checkpoint.rank0.bin",
        "checkpoint.rank1.bin",
        "checkpoint.ranks",
    ] {
        assert!(d.join(f).exists(), "{f} written");
    }
    let resume = |np: usize| {
        Command::new("timeout")
            .args([
                WATCHDOG,
                "mpirun",
                "-np",
                &np.to_string(),
                "--oversubscribe",
                BIN,
                "run",
                "--resume",
            ])
            .arg(&d)
            .arg("--quiet")
            .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
            .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
            .output()
            .unwrap()
    };
    let o = resume(3);
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("mpirun -np 2"), "{e}");
    let o = resume(2);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let serial = tmp("resume-serial");
    let o = run(None, &args, &serial);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    same_outputs(&serial, &d, "resumed on 2 ranks");
    std::fs::remove_dir_all(&d).unwrap();
    std::fs::remove_dir_all(&serial).unwrap();
}
