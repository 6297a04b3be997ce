//! The error catalogue (validation/error-catalogue.md) through the real binary: every kind of bad
//! input exits with a status != 0 and one line on stderr, starting with "error:", naming the file and
//! the key (or line), with no panic.
use std::path::{Path, PathBuf};
use std::process::Command;

const SCENE: &str = include_str!("../mpm/schulkes-calc1.toml");
const PATH: &str = include_str!("../material-tests/uniaxial-tension.toml");

enum Input {
    /// A scene file with this text, and `--set` overrides.
    Scene(String, &'static [&'static str]),
    /// A path file (`seaice point`) with this text.
    Path(String),
    /// Arguments only (after the subcommand); `{dir}` is the case's directory.
    Args(&'static [&'static str]),
    /// A file `{dir}/NAME` with these bytes, then arguments as for `Args`.
    File(&'static str, Vec<u8>, &'static [&'static str]),
}

/// A real checkpoint of the catalogue's scene (format of this build), one byte in its middle
/// flipped: the checksum no longer matches.
fn corrupted_checkpoint() -> Vec<u8> {
    use seaice::mpm::checkpoint::{Checkpoint, LoopState, SceneSource};
    let sets = ["grid.cell=10000".to_string()];
    let s = seaice::scene::load_scene_text(SCENE, Path::new("case.toml"), &sets).unwrap();
    let m = seaice::mpm::run::build(&s, Some(1)).unwrap();
    let src = SceneSource {
        file: "case.toml".into(),
        text: SCENE.into(),
        overrides: sets.to_vec(),
    };
    let mut b = Checkpoint::of(&m, &src, &LoopState::default()).to_bytes();
    assert!(Checkpoint::from_bytes(&b, "intact").is_ok());
    let mid = b.len() / 2;
    b[mid] ^= 0x01;
    b
}

struct Case {
    name: &'static str,
    input: Input,
    /// Every one of these must appear in the message (besides the file name).
    must: &'static [&'static str],
}

fn sub(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from}");
    text.replacen(from, to, 1)
}

fn scene(from: &str, to: &str) -> Input {
    Input::Scene(sub(SCENE, from, to), &[])
}
fn set(s: &'static [&'static str]) -> Input {
    Input::Scene(SCENE.to_string(), s)
}
fn path(from: &str, to: &str) -> Input {
    Input::Path(sub(PATH, from, to))
}

fn cases() -> Vec<Case> {
    let c = |name, input, must| Case { name, input, must };
    vec![
        // malformed TOML
        c(
            "unclosed table",
            scene("[grid]", "[grid"),
            &["line ", "unclosed table"],
        ),
        c(
            "missing value",
            scene("cell = 2500.0", "cell ="),
            &["line ", "cell"],
        ),
        c(
            "duplicate key",
            scene("cell = 2500.0", "cell = 2500.0\ncell = 1.0"),
            &["line ", "duplicate"],
        ),
        c("missing section", scene("[time]", "[timex]"), &["timex"]),
        // unknown keys
        c(
            "unknown key in grid",
            set(&["grid.cel=100"]),
            &["`grid`", "cel"],
        ),
        c(
            "unknown top-level key",
            scene("[grid]", "speed = 3\n[grid]"),
            &["speed", "unknown"],
        ),
        c(
            "unknown key in wind",
            set(&["forcing.wind.speed=3"]),
            &["forcing.wind", "speed"],
        ),
        c(
            "unknown material key",
            set(&["ice.0.material={preset=\"table2\", foo=1.0}"]),
            &["ice.0.material", "foo"],
        ),
        // wrong types
        c(
            "string for a number",
            set(&["grid.cell=\"abc\""]),
            &["grid.cell", "invalid type"],
        ),
        c(
            "bool for a number",
            set(&["ice.0.thickness=true"]),
            &["ice.0.thickness", "invalid type"],
        ),
        c(
            "short vector",
            set(&["forcing.wind.velocity=[1.0]"]),
            &["forcing.wind.velocity", "length"],
        ),
        c(
            "table for a preset",
            set(&["ice.0.material=3"]),
            &["ice.0.material"],
        ),
        // non-positive moduli, density, thickness, strengths, u_0
        c(
            "zero Young's modulus",
            set(&["ice.0.material={preset=\"table2\", youngs_modulus=0.0}"]),
            &["youngs_modulus", "0"],
        ),
        c(
            "negative shear modulus",
            set(&["ice.0.material={model=\"elastic\", bulk_modulus=1e6, shear_modulus=-1e5}"]),
            &["shear_modulus"],
        ),
        c(
            "zero density",
            set(&["ice.0.density=0"]),
            &["ice.0.density", "> 0"],
        ),
        c(
            "negative thickness",
            set(&["ice.0.thickness=-2"]),
            &["ice.0.thickness", "-2", "> 0"],
        ),
        c(
            "zero tau_nf",
            set(&["ice.0.material={preset=\"table2\", tau_nf=0.0}"]),
            &["tau_nf", "> 0"],
        ),
        c(
            "negative tau_sf",
            set(&["ice.0.material={preset=\"table2\", tau_sf=-9e3}"]),
            &["tau_sf"],
        ),
        c(
            "zero f'_c",
            set(&["ice.0.material={preset=\"table2\", fc=0.0}"]),
            &["fc"],
        ),
        c(
            "zero u_0",
            set(&["ice.0.material={preset=\"table2\", u0=0.0}"]),
            &["u0", "> 0"],
        ),
        c(
            "negative cell",
            set(&["grid.cell=-2500"]),
            &["grid.cell", "-2500", "> 0"],
        ),
        c("zero end time", set(&["time.end=0"]), &["time.end"]),
        // nu out of range, kappa vs s_m
        c(
            "nu above 1/2",
            set(&["ice.0.material={preset=\"table2\", poisson_ratio=0.7}"]),
            &["poisson_ratio", "0.7"],
        ),
        c(
            "nu below -1",
            set(&["ice.0.material={preset=\"table2\", poisson_ratio=-1.5}"]),
            &["poisson_ratio", "-1.5"],
        ),
        c(
            "kappa inconsistent with s_m",
            set(&["ice.0.material={preset=\"table2\", kappa=0.1}"]),
            &["kappa", "s_m"],
        ),
        c(
            "unknown flow rule",
            set(&["ice.0.material={preset=\"table3\", flow=\"associated\"}"]),
            &["flow", "associated", "printed", "dissipative"],
        ),
        c(
            "flow rule on an elastic material",
            set(&["ice.0.material={model=\"elastic\", flow=\"printed\"}"]),
            &["elastic", "flow"],
        ),
        c(
            "linear shapes at one point per cell with the default mass guard",
            set(&["ice.0.points_per_cell=1"]),
            &["points_per_cell", "mass_guard", "4 or more", "below 0.250"],
        ),
        // CFL
        c(
            "CFL above 1",
            set(&["time.cfl=1.5"]),
            &["time.cfl", "1.5", "(0, 1]"],
        ),
        c("CFL zero", set(&["time.cfl=0"]), &["time.cfl"]),
        // geometry
        c(
            "ice outside the grid",
            set(&["ice.0.x1=60000"]),
            &["ice.0.x1", "60000", "inside the grid"],
        ),
        c("ice region inverted", set(&["ice.0.x1=-1"]), &["ice.0.x1"]),
        c(
            "overlapping regions",
            Input::Scene(
                format!(
                    "{SCENE}\n[[ice]]\nx0 = 20000.0\nx1 = 30000.0\ny0 = 40000.0\ny1 = 60000.0\nmaterial = \"elastic\"\nthickness = 1.0\ndensity = 900.0\n"
                ),
                &[],
            ),
            &["regions 0", "overlap"],
        ),
        c(
            "lead outside the ice",
            set(&["lead=[{region=[1e5, 2e5, 0.0, 1.0], normal_deg=45.0}]"]),
            &["lead.0.region"],
        ),
        c(
            "lead offset far from the grid",
            set(&[
                "lead=[{region=[0.0, 25000.0, 0.0, 50000.0], normal_deg=0.0, spacing=10000.0, offset=[1e20, 0.0]}]",
            ]),
            &["lead.0.offset", "1e20", "within"],
        ),
        c(
            "lead opening beyond the grid",
            set(&["lead=[{region=[0.0, 25000.0, 0.0, 50000.0], normal_deg=0.0, opening=1e308}]"]),
            &["lead.0.opening", "1e308", "extent"],
        ),
        c(
            "cell larger than the grid",
            set(&["grid.cell=1e308"]),
            &["grid.cell", "1e308", "width and height"],
        ),
        c(
            "point mass overflows",
            set(&["ice.0.density=1e308"]),
            &["ice.0.density", "point mass", "inf"],
        ),
        c(
            "thickness out of range",
            set(&["ice.0.thickness=1e-308"]),
            &["ice.0.thickness", "1e-308", "[1e-6, 1e4] m"],
        ),
        c(
            "regularisation length beyond the grid",
            set(&["ice.0.length=1e308"]),
            &["ice.0.length", "1e308", "extent"],
        ),
        c(
            "s_m too large (kappa underflows)",
            set(&["ice.0.material={ preset = \"table3\", s_m = 1e9 }"]),
            &["ice.0.material.s_m", "1000000000", "<= 1000"],
        ),
        c(
            "astronomical step count (density 1e-300)",
            set(&["ice.0.density=1e-300"]),
            &["steps", "time.end", "density"],
        ),
        c(
            "astronomical step count (dt_max)",
            set(&["time.dt_max=1e-9"]),
            &["steps", "time.dt_max"],
        ),
        c(
            "bad points per cell",
            set(&["ice.0.points_per_cell=3"]),
            &["ice.0.points_per_cell", "3"],
        ),
        c(
            "unknown shape",
            set(&["solver.shape=\"cubic\""]),
            &["solver.shape", "cubic"],
        ),
        c(
            "snapshot before the start",
            set(&["output.times=[-1.0]"]),
            &["output.times[0]", "[0, time.end"],
        ),
        c(
            "wind schedule not increasing",
            set(&["forcing.wind.schedule=[[100.0, 0.0, 1.0], [50.0, 0.0, 1.0]]"]),
            &["forcing.wind.schedule[1]", "increasing"],
        ),
        c(
            "negative wind spin-up time",
            set(&["forcing.wind.ramp=-3600.0"]),
            &["forcing.wind.ramp", "-3600", ">= 0"],
        ),
        c(
            "bad override syntax",
            set(&["grid.cell"]),
            &["--set", "KEY=VALUE"],
        ),
        // files
        c(
            "missing scene file",
            Input::Args(&["run", "{dir}/no-such-scene.toml"]),
            &["no-such-scene.toml", "cannot read"],
        ),
        c(
            "scene is a directory",
            Input::Args(&["run", "{dir}"]),
            &["cannot read"],
        ),
        c(
            "missing material file",
            set(&["ice.0.material=\"no-such-material.toml\""]),
            &["ice.0.material", "no-such-material.toml"],
        ),
        c(
            "unwritable output directory",
            Input::Args(&["run", "{dir}/case.toml", "--out", "{dir}/case.toml/out"]),
            &["--out", "case.toml/out"],
        ),
        c(
            "missing checkpoint",
            Input::Args(&["run", "--resume", "{dir}/nothing"]),
            &["checkpoint.bin", "cannot read"],
        ),
        // path files (seaice point)
        c("path: malformed", path("[[leg]]", "[[leg]"), &["line "]),
        c(
            "path: unknown component",
            path("strain = { xx = 5e-4 }", "strain = { xx = 5e-4, zz = 1.0 }"),
            &["line ", "zz"],
        ),
        c(
            "path: wrong type",
            path("duration = 1.0", "duration = \"one\""),
            &["line ", "invalid type"],
        ),
        c(
            "path: zero steps",
            path("steps = 500", "steps = 0"),
            &["steps", "0"],
        ),
        c(
            "path: negative length",
            path("length = 625.0", "length = -1.0"),
            &["length", "-1"],
        ),
        c(
            "path: strain beyond small strain",
            path("strain = { xx = 5e-4 }", "strain = { xx = 1e300 }"),
            &["leg[1].strain.xx", "1e300", "small-strain"],
        ),
        c(
            "path: stress target beyond 1e10 Pa",
            path(
                "stress = { yy = 0.0, xy = 0.0 }",
                "stress = { yy = 1e12, xy = 0.0 }",
            ),
            &["leg[1].stress.yy", "1000000000000", "1e10 Pa"],
        ),
        c(
            "path: zero u_0",
            path(
                "material = \"table3\"",
                "material = { preset = \"table3\", u0 = 0.0 }",
            ),
            &["material.u0"],
        ),
        c(
            "path: doubly controlled component",
            path(
                "stress = { yy = 0.0, xy = 0.0 }",
                "stress = { xx = 0.0, yy = 0.0, xy = 0.0 }",
            ),
            &["xx", "exactly one"],
        ),
        c(
            "path: missing file",
            Input::Args(&["point", "{dir}/no-such-path.toml"]),
            &["no-such-path.toml", "cannot read"],
        ),
        // appended cases (keep new ones at the end)
        c(
            "snapshot times closer than 1 ns",
            set(&["output.times=[86400.0, 86400.0000000001]"]),
            &[
                "`output.times[0]` = 86400",
                "`output.times[1]` = 86400.0000000001",
                "same snapshot name",
            ],
        ),
        c(
            "corrupted checkpoint",
            Input::File(
                "checkpoint.bin",
                corrupted_checkpoint(),
                &["run", "--resume", "{dir}"],
            ),
            &["checkpoint.bin is corrupted: checksum mismatch"],
        ),
        c(
            "calibrate: target stress too large",
            Input::File(
                "targets.csv",
                b"sigma1,sigma2\n1e308,1e308\n-1e308,0\n1e308,-1e308\n".to_vec(),
                &["calibrate", "{dir}/targets.csv", "--out", "{dir}/out"],
            ),
            &["line 2", "column sigma1 = 1e308", "[1e-3, 1e9] Pa"],
        ),
        c(
            "calibrate: target stress too small",
            Input::File(
                "targets.csv",
                b"sigma1,sigma2\n-300,0\n0,-1e-300\n".to_vec(),
                &["calibrate", "{dir}/targets.csv", "--out", "{dir}/out"],
            ),
            &["line 3", "column sigma2 = -1e-300", "[1e-3, 1e9] Pa"],
        ),
        c(
            "calibrate: fewer points than parameters",
            Input::File(
                "targets.csv",
                b"sigma1,sigma2\n-300,0\n0,-300\n".to_vec(),
                &["calibrate", "{dir}/targets.csv", "--out", "{dir}/out"],
            ),
            &["targets.csv: 2 target point(s) for 3 parameter(s)"],
        ),
        c(
            "calibrate: infinite misfit",
            Input::File(
                "targets.csv",
                b"sigma1,sigma2,weight\n1e-3,0,1e308\n0,1e-3,1e308\n-1e-3,-1e-3,1e308\n".to_vec(),
                &["calibrate", "{dir}/targets.csv", "--out", "{dir}/out"],
            ),
            &["the fit failed", "inf, not finite"],
        ),
        // issue 24: what a new user trips over
        c(
            "CFL above the measured stability limit",
            set(&["time.cfl=0.95"]),
            &["time.cfl", "0.95", "stability limit 0.9", "--force"],
        ),
        c(
            "CFL 1.0 forced: the energy guard stops the run",
            Input::File(
                "c1.toml",
                SCENE.as_bytes().to_vec(),
                &[
                    "run",
                    "{dir}/c1.toml",
                    "--quiet",
                    "--force",
                    "--set",
                    "time.cfl=1.0",
                    "--set",
                    "output.figures=false",
                    "--out",
                    "{dir}/out",
                ],
            ),
            &[
                "kinetic energy",
                "at step",
                "fastest point id",
                "checkpoint of this step written to",
                "solver.energy_limit",
            ],
        ),
        c(
            "a --set typo",
            set(&["time.ends=86400"]),
            &["`--set` = time.ends=86400", "unknown field `ends`"],
        ),
        c(
            "path: no legs",
            Input::Path("material = \"table3\"\nlength = 625.0\n".into()),
            &["no `[[leg]]`", "at least one leg"],
        ),
        c(
            "calibrate: strengths the surface cannot reach",
            Input::Args(&[
                "calibrate",
                "strengths",
                "--uniaxial-tension",
                "250",
                "--uniaxial-compression",
                "600",
                "--pure-shear",
                "160",
                "--out",
                "{dir}/out",
            ]),
            &[
                "cannot reach",
                "fc ran to its upper bound",
                "best fit within bounds",
            ],
        ),
        c(
            "calibrate: a strength in the wrong unit",
            Input::Args(&[
                "calibrate",
                "strengths",
                "--uniaxial-tension",
                "1e9",
                "--uniaxial-compression",
                "600",
                "--pure-shear",
                "160",
                "--out",
                "{dir}/out",
            ]),
            &[
                "uniaxial_tension = 1e9 Pa",
                "outside the range",
                "check the unit",
            ],
        ),
        c(
            "calibrate: negative tensile strength",
            Input::Args(&["calibrate", "strengths", "--uniaxial-tension", "-200"]),
            &["uniaxial_tension = -200 Pa", "positive"],
        ),
        c(
            "envelope: ellipse thickness",
            Input::Args(&["envelope", "--ellipse", "h=1"]),
            &["--ellipse", "h = 1", "does not change the ellipse"],
        ),
        c(
            "path: sub-step tolerance out of range",
            path("length = 625.0", "length = 625.0\nsubstep_tolerance = 0.5"),
            &["substep_tolerance", "0.5", "[1e-12, 0.1]"],
        ),
    ]
}

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("seaice-errcat-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run_case(d: &Path, k: usize, case: &Case) -> Result<String, String> {
    let cd = d.join(format!("c{k:02}"));
    std::fs::create_dir_all(&cd).unwrap();
    // a valid scene next to every case (the unwritable-output case runs it)
    let good = cd.join("case.toml");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_seaice"));
    cmd.current_dir(&cd);
    let file_name;
    match &case.input {
        Input::Scene(text, sets) => {
            std::fs::write(&good, text).unwrap();
            cmd.args(["run", "--quiet", "--out"])
                .arg(cd.join("out"))
                .arg(&good);
            for s in *sets {
                cmd.args(["--set", s]);
            }
            file_name = "case.toml".to_string();
        }
        Input::Path(text) => {
            let p = cd.join("path.toml");
            std::fs::write(&p, text).unwrap();
            cmd.args(["point", "--out"]).arg(cd.join("out")).arg(&p);
            file_name = "path.toml".to_string();
        }
        Input::File(..) | Input::Args(..) => {
            let args = match &case.input {
                Input::File(name, bytes, args) => {
                    std::fs::write(cd.join(name), bytes).unwrap();
                    args
                }
                Input::Args(args) => args,
                _ => unreachable!(),
            };
            let short = SCENE
                .replace("end = 259200.0", "end = 1000.0")
                .replace("times = [86400.0, 172800.0, 259200.0]", "times = [1000.0]");
            std::fs::write(&good, short).unwrap();
            let ds = cd.display().to_string();
            let args: Vec<String> = args.iter().map(|a| a.replace("{dir}", &ds)).collect();
            file_name = args
                .iter()
                .skip(1)
                .find(|a| a.contains(&ds))
                .cloned()
                .unwrap_or_default();
            cmd.args(&args);
        }
    }
    let o = cmd.output().map_err(|e| e.to_string())?;
    // warnings on plausible but unusual values (src/plausible.rs) and notes may precede the error
    let err: String = String::from_utf8_lossy(&o.stderr)
        .lines()
        .filter(|l| !l.starts_with("warning: ") && !l.starts_with("note: "))
        .map(|l| format!("{l}\n"))
        .collect();
    let mut problems = Vec::new();
    if o.status.success() {
        problems.push("exit status 0".to_string());
    }
    if err.contains("panicked") {
        problems.push("panicked".into());
    }
    if !err.starts_with("error:") {
        problems.push("does not start with error:".into());
    }
    if err.trim_end().lines().count() != 1 || !err.ends_with('\n') {
        problems.push(format!("{} lines", err.trim_end().lines().count()));
    }
    if !err.contains(&file_name) {
        problems.push(format!("no file name {file_name}"));
    }
    for m in case.must {
        if !err.contains(m) {
            problems.push(format!("missing {m:?}"));
        }
    }
    if problems.is_empty() {
        Ok(err.trim_end().replace(&format!("{}/", cd.display()), ""))
    } else {
        Err(format!("{}: {}: {err}", case.name, problems.join(", ")))
    }
}

#[test]
fn every_catalogued_error_is_one_clear_line() {
    let d = dir();
    let cases = cases();
    assert!(cases.len() >= 30);
    let res: Vec<Result<String, String>> = cases
        .iter()
        .enumerate()
        .map(|(k, c)| run_case(&d, k, c))
        .collect();
    let fails: Vec<String> = res.iter().filter_map(|r| r.clone().err()).collect();
    let _ = std::fs::remove_dir_all(&d);
    // SEAICE_CATALOGUE=FILE writes the table of validation/error-catalogue.md
    if let Ok(p) = std::env::var("SEAICE_CATALOGUE") {
        let mut md = String::from(
            "| # | bad input | message (stderr, one line; exit status 1) |\n|---|---|---|\n",
        );
        for (k, (c, r)) in cases.iter().zip(&res).enumerate() {
            let m = r.clone().unwrap_or_else(|e| e);
            md.push_str(&format!(
                "| {} | {} | `{}` |\n",
                k + 1,
                c.name,
                m.replace('|', "\\|").replace('`', "'")
            ));
        }
        std::fs::write(p, md).unwrap();
    }
    assert!(
        fails.is_empty(),
        "{} of {} cases:\n{}",
        fails.len(),
        cases.len(),
        fails.join("\n")
    );
}
