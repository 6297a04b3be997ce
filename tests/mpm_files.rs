//! Inputs from files: wind and currents from netCDF, coastlines from a land mask, initial ice
//! fields; the round trips against the built-in uniform forcing and straight shores (calc 1), and
//! the one-line errors of bad files.
use seaice::io::nc::{OutFile, Values};
use seaice::mpm::Particles;
use seaice::mpm::run::{RunOptions, run};
use seaice::scene::{DEFAULT_SCENE, Scene, load_scene_text};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("seaice-files-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A netCDF file of variables `names` on `(time, y, x)` (or `(y, x)` with no times), values
/// `f(var, t, x, y)`.
#[allow(clippy::too_many_arguments)]
fn field_file(
    path: &Path,
    xs: &[f64],
    ys: &[f64],
    ts: &[f64],
    t_units: &str,
    names: &[&str],
    f: impl Fn(usize, f64, f64, f64) -> f64,
) {
    let mut o = OutFile {
        dims: vec![("y".into(), ys.len()), ("x".into(), xs.len())],
        ..Default::default()
    };
    if !ts.is_empty() {
        o.record = Some(("time".into(), ts.len()));
        o.var(
            "time",
            &["time"],
            Values::F64(ts.to_vec()),
            t_units,
            "time",
            "time",
        );
    }
    o.var("x", &["x"], Values::F64(xs.to_vec()), "m", "x", "");
    o.var("y", &["y"], Values::F64(ys.to_vec()), "m", "y", "");
    let steady = [0.0];
    for (q, n) in names.iter().enumerate() {
        let mut v = vec![];
        for &t in if ts.is_empty() { &steady[..] } else { ts } {
            for &y in ys {
                for &x in xs {
                    v.push(f(q, t, x, y));
                }
            }
        }
        let dims: &[&str] = if ts.is_empty() {
            &["y", "x"]
        } else {
            &["time", "y", "x"]
        };
        o.var(n, dims, Values::F64(v), "m s-1", n, "");
    }
    o.write(path).unwrap();
}

fn axis(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
        .collect()
}

fn load(dir: &Path, text: &str, sets: &[&str]) -> Result<Scene, String> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_scene_text(text, &dir.join("scene.toml"), &sets).map_err(|e| e.to_string())
}

fn final_points(s: &Scene) -> Particles {
    let opts = RunOptions {
        out_dir: PathBuf::from("unused"),
        progress: false,
        write: false,
        threads: Some(1),
    };
    let (m, _) = run(s, &opts).unwrap_or_else(|e| panic!("{e}"));
    let mut p = m.particles().clone();
    let mut order: Vec<u32> = (0..p.len() as u32).collect();
    order.sort_by_key(|&k| p.id[k as usize]);
    let mut scratch = Particles::default();
    p.permute(&order, &mut scratch);
    p
}

/// A quantity of point `k`.
type Quantity = fn(&Particles, usize) -> f64;

/// Largest difference of the points' positions, velocities and stresses, each relative to the
/// largest magnitude of that quantity in `a`.
fn rel_diff(a: &Particles, b: &Particles) -> f64 {
    assert_eq!(a.id, b.id);
    let q: [Quantity; 7] = [
        |p, k| p.x[k],
        |p, k| p.y[k],
        |p, k| p.vx[k],
        |p, k| p.vy[k],
        |p, k| p.stress[k].xx,
        |p, k| p.stress[k].yy,
        |p, k| p.stress[k].xy,
    ];
    let mut worst: f64 = 0.0;
    for f in q {
        let scale = (0..a.len()).map(|k| f(a, k).abs()).fold(0.0, f64::max);
        let d = (0..a.len())
            .map(|k| (f(a, k) - f(b, k)).abs())
            .fold(0.0, f64::max);
        if scale > 0.0 {
            worst = worst.max(d / scale);
        }
    }
    worst
}

const WIND_LINE: &str = "velocity = [0.0, -5.98]   # m/s";

/// A netCDF wind file holding calc 1's uniform wind gives calc 1 within 1e-12 relative of the
/// built-in uniform wind: as a steady field, and as a field over time with CF time units.
#[test]
fn a_uniform_wind_file_gives_calc1() {
    let d = tmp("wind");
    let builtin = final_points(&load(&d, DEFAULT_SCENE, &[]).unwrap());
    let (xs, ys) = (axis(-10e3, 60e3, 8), axis(-5e3, 80e3, 9));
    let wind = |q: usize, _: f64, _: f64, _: f64| if q == 0 { 0.0 } else { -5.98 };
    field_file(
        &d.join("steady.nc"),
        &xs,
        &ys,
        &[],
        "",
        &["uas", "vas"],
        wind,
    );
    // hours since a date one day before time.start, over the 3 days of the run and beyond
    let ts = [0.0, 24.0, 48.0, 72.0, 96.0, 120.0];
    field_file(
        &d.join("timed.nc"),
        &xs,
        &ys,
        &ts,
        "hours since 2020-12-31",
        &["uas", "vas"],
        wind,
    );
    for (file, start) in [
        ("steady.nc", "1970-01-01"),
        ("timed.nc", "2021-01-01 00:00:00"),
    ] {
        let text = DEFAULT_SCENE.replace(
            WIND_LINE,
            &format!("file = \"{file}\"\nu = \"uas\"\nv = \"vas\""),
        );
        assert_ne!(text, DEFAULT_SCENE);
        let st = format!("time.start=\"{start}\"");
        let s = load(&d, &text, &[&st]).unwrap();
        assert!(s.files.forcing.wind.is_some() && s.forcing.wind_stress == [0.0, 0.0]);
        let from_file = final_points(&s);
        let r = rel_diff(&builtin, &from_file);
        println!("{file}: calc 1 from the wind file, largest relative difference {r:e}");
        assert!(r <= 1e-12, "{file}: {r:e}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A land mask that draws calc 1's shores (the grid grown by one land column on the left and one
/// land row at the bottom, all sides open) gives calc 1 within 1e-9 relative of its straight
/// slip shores.
#[test]
fn a_mask_drawing_the_shores_gives_calc1() {
    let d = tmp("mask");
    let today = final_points(&load(&d, DEFAULT_SCENE, &[]).unwrap());
    let (nx, ny) = (21, 31);
    let xs: Vec<f64> = (0..nx)
        .map(|i| -2500.0 + (i as f64 + 0.5) * 2500.0)
        .collect();
    let ys: Vec<f64> = (0..ny)
        .map(|j| -2500.0 + (j as f64 + 0.5) * 2500.0)
        .collect();
    field_file(
        &d.join("mask.nc"),
        &xs,
        &ys,
        &[],
        "",
        &["mask"],
        |_, _, x, y| {
            if x < 0.0 || y < 0.0 { 0.0 } else { 1.0 }
        },
    );
    let grown = [
        "grid.x0=-2500.0",
        "grid.y0=-2500.0",
        "grid.width=52500.0",
        "grid.height=77500.0",
        "grid.boundary.left=\"open\"",
        "grid.boundary.bottom=\"open\"",
        "grid.mask={file = \"mask.nc\"}",
    ];
    let s = load(&d, DEFAULT_SCENE, &grown).unwrap();
    assert_eq!((s.grid.nx, s.grid.ny), (nx, ny));
    let masked = final_points(&s);
    let r = rel_diff(&today, &masked);
    println!("calc 1 with the mask's shores, largest relative difference {r:e}");
    assert!(r <= 1e-9, "{r:e}");
    // the shores hold: no point crossed them
    assert!(masked.x.iter().all(|&x| x > 0.0) && masked.y.iter().all(|&y| y > 0.0));
    // without the mask the grown, open grid lets the ice drift off: the mask is what holds it
    let open = final_points(&load(&d, DEFAULT_SCENE, &grown[..6]).unwrap());
    assert!(rel_diff(&today, &open) > 1e-3);
    // ice placed on land is refused, naming the region and the point
    let mut on_land = grown.to_vec();
    on_land.push("ice.0.x0=-1000.0");
    let e = load(&d, DEFAULT_SCENE, &on_land).unwrap_err();
    println!("{e}");
    assert!(
        e.contains("ice.0") && e.contains("land") && !e.contains('\n'),
        "{e}"
    );
    // a mask that is not on the grid's cells is refused
    let mut shifted = grown.to_vec();
    shifted[0] = "grid.x0=-2000.0";
    let e = load(&d, DEFAULT_SCENE, &shifted).unwrap_err();
    assert!(
        e.contains("mask.nc") && e.contains("grid's cells") && e.contains("grid.mask.file"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// A uniform current file gives the built-in uniform current; ice fields from a file set the
/// points' thickness, concentration and mass.
#[test]
fn current_and_ice_fields_from_files() {
    let d = tmp("current");
    let short = [
        "time.end=7200.0",
        "output.times=[7200.0]",
        "forcing.water.current=[0.05, -0.02]",
    ];
    let builtin = final_points(&load(&d, DEFAULT_SCENE, &short).unwrap());
    let (xs, ys) = (axis(0.0, 50e3, 3), axis(0.0, 75e3, 4));
    field_file(
        &d.join("cur.nc"),
        &xs,
        &ys,
        &[],
        "",
        &["uo", "vo"],
        |q, _, _, _| {
            if q == 0 { 0.05 } else { -0.02 }
        },
    );
    let text = DEFAULT_SCENE.replace(
        "current = [0.0, 0.0]",
        "file = \"cur.nc\"\nu = \"uo\"\nv = \"vo\"",
    );
    assert_ne!(text, DEFAULT_SCENE);
    let s = load(&d, &text, &short[..2]).unwrap();
    assert!(s.files.forcing.current.is_some());
    let r = rel_diff(&builtin, &final_points(&s));
    assert!(r <= 1e-12, "{r:e}");
    // thickness 1 + x / 25 km and concentration 0.9 on (y, x)
    field_file(
        &d.join("ice.nc"),
        &axis(0.0, 50e3, 11),
        &axis(0.0, 75e3, 4),
        &[],
        "",
        &["hi", "ai"],
        |q, _, x, _| {
            if q == 0 { 1.0 + x / 25e3 } else { 0.9 }
        },
    );
    let s = load(
        &d,
        DEFAULT_SCENE,
        &["ice.0.fields={file = \"ice.nc\", thickness = \"hi\", compactness = \"ai\"}"],
    )
    .unwrap();
    let p = &s.particles;
    for k in 0..p.len() {
        let h = 1.0 + p.x[k] / 25e3;
        assert!((p.thick[k] - h).abs() < 1e-12 * h, "{} {h}", p.thick[k]);
        assert!((p.conc[k] - 0.9).abs() < 1e-15);
        assert!((p.mass[k] - 917.0 * p.thick[k] * p.area[k]).abs() < 1e-9 * p.mass[k]);
    }
    // without a thickness from anywhere, the region is refused
    let text = DEFAULT_SCENE.replace("thickness = 2.0           # m", "");
    let e = load(&d, &text, &[]).unwrap_err();
    assert!(
        e.contains("ice.0.thickness") && e.contains("ice.0.fields.thickness"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// Bad wind files: missing variable, wrong dimensions, non-monotonic coordinates, NaN in a field,
/// a time range that does not cover the run, an extent that does not cover the grid: each a
/// one-line error naming the scene key, the file and the variable.
#[test]
fn bad_wind_files_each_give_one_line_naming_the_file_and_the_variable() {
    let d = tmp("bad");
    let (xs, ys) = (axis(0.0, 50e3, 3), axis(0.0, 75e3, 4));
    let ok = |q: usize, _: f64, _: f64, _: f64| if q == 0 { 0.0 } else { -5.98 };
    let ts = [0.0, 300000.0];
    // (file, how to write it, what the error must say)
    type Case<'a> = (&'a str, Box<dyn Fn(&Path) + 'a>, Vec<&'a str>);
    let cases: Vec<Case> = vec![
        (
            "missing.nc",
            Box::new(|p: &Path| field_file(p, &xs, &ys, &ts, "s", &["uas", "other"], ok)),
            vec!["`vas`", "not found"],
        ),
        (
            "dims.nc",
            Box::new(|p: &Path| {
                let mut o = OutFile {
                    dims: vec![("lat".into(), 4), ("lon".into(), 3)],
                    ..Default::default()
                };
                o.var(
                    "uas",
                    &["lat", "lon"],
                    Values::F64(vec![0.0; 12]),
                    "m s-1",
                    "u",
                    "",
                );
                o.var(
                    "vas",
                    &["lat", "lon"],
                    Values::F64(vec![0.0; 12]),
                    "m s-1",
                    "v",
                    "",
                );
                o.write(p).unwrap();
            }),
            vec!["`uas`", "dimensions (lat, lon)", "(time, y, x) or (y, x)"],
        ),
        (
            "mono.nc",
            Box::new(|p: &Path| {
                field_file(p, &[0.0, 50e3, 25e3], &ys, &ts, "s", &["uas", "vas"], ok)
            }),
            vec!["`x`", "not strictly monotonic"],
        ),
        (
            "nan.nc",
            Box::new(|p: &Path| {
                field_file(p, &xs, &ys, &ts, "s", &["uas", "vas"], |q, t, x, _| {
                    if q == 1 && t > 0.0 && x > 0.0 {
                        f64::NAN
                    } else {
                        -1.0
                    }
                })
            }),
            vec!["`vas`", "NaN or missing value", "time index 1"],
        ),
        (
            "short.nc",
            Box::new(|p: &Path| field_file(p, &xs, &ys, &[0.0, 86400.0], "s", &["uas", "vas"], ok)),
            vec!["`uas`", "do not cover the run [0, 259200] s"],
        ),
        (
            "small.nc",
            Box::new(|p: &Path| {
                field_file(p, &axis(0.0, 40e3, 3), &ys, &ts, "s", &["uas", "vas"], ok)
            }),
            vec!["`uas`", "outside the file's extent", "[0, 40000]"],
        ),
    ];
    for (name, make, want) in cases {
        make(&d.join(name));
        let text = DEFAULT_SCENE.replace(
            WIND_LINE,
            &format!("file = \"{name}\"\nu = \"uas\"\nv = \"vas\""),
        );
        let e = load(&d, &text, &[]).unwrap_err();
        println!("{e}");
        assert!(!e.contains('\n'), "{name}: {e}");
        assert!(
            e.contains("forcing.wind.file") && e.contains(name),
            "{name}: {e}"
        );
        for w in want {
            assert!(e.contains(w), "{name}: `{e}` lacks `{w}`");
        }
    }
    // a file that is not there
    let text = DEFAULT_SCENE.replace(WIND_LINE, "file = \"nowhere.nc\"");
    let e = load(&d, &text, &[]).unwrap_err();
    assert!(e.contains("nowhere.nc") && e.contains("cannot read"), "{e}");
    // velocity and file together
    let text = DEFAULT_SCENE.replace(WIND_LINE, &format!("{WIND_LINE}\nfile = \"short.nc\""));
    let e = load(&d, &text, &[]).unwrap_err();
    assert!(e.contains("either velocity or file"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}

/// The shipped strait scene loads (its mask and wind files), runs an hour, and its coasts hold:
/// every point stays on ocean cells, and the wind at a node is the file's.
#[test]
fn the_strait_scene_runs_with_its_mask_and_wind() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("mpm/strait.toml");
    let sets: Vec<String> = ["time.end=3600.0", "output.times=[3600.0]"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let s = seaice::scene::load_scene(&path, &sets).unwrap_or_else(|e| panic!("{e}"));
    let mask = s.files.mask.as_ref().expect("the scene has a mask");
    assert!(mask.ocean.iter().any(|o| !o) && mask.ocean.iter().any(|&o| o));
    // 6 h into the file: 5 m/s down the channel (the rise to 10 m/s over 12 h), 10 % weaker at y = 0
    let w = s
        .files
        .forcing
        .wind_at(40e3, 0.0, 6.0 * 3600.0)
        .unwrap()
        .unwrap();
    assert!((w[1] + 5.0 * 0.9).abs() < 1e-12, "{w:?}");
    let p = final_points(&s);
    assert!(mask.point_on_land(&s.grid, &p).is_none());
    assert!(p.vy.iter().sum::<f64>() < 0.0, "the ice moves south");
}
