//! Fields on a regular grid read from a netCDF file: wind and ocean currents (in time), land
//! masks and initial ice fields (steady), validated on reading and interpolated bilinearly in
//! space and linearly in time.
//!
//! The file's variables have dimensions `(time, y, x)` or `(y, x)` (steady), with coordinate
//! variables `x`, `y` (m, or km; regular, strictly monotonic: a decreasing axis is reversed on
//! reading) and `time` (s of simulated time, or CF `<unit> since <date>` converted through the
//! scene's `time.start`: [`super::cf_time`]). Every problem is one line naming the file and the
//! variable ([`FileError`]): a missing variable, wrong dimensions, non-monotonic or irregular
//! coordinates, a NaN or missing value in a field, a time range that does not cover the run, a
//! point outside the extent.

use super::cf_time::{Epoch, parse_time_units};
use super::nc::{InVar, NcIn};
use std::path::Path;

/// A problem with a field file: one line naming the file and, where there is one, the variable.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{file}: {}{message}", match .variable { Some(v) => format!("variable `{v}`: "), None => String::new() })]
pub struct FileError {
    pub file: String,
    pub variable: Option<String>,
    pub message: String,
}

/// A regular coordinate axis (ascending after reading): `n` values `start + k step` (m).
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub start: f64,
    pub step: f64,
    pub n: usize,
    /// The values as read (ascending), for exact comparisons.
    pub values: Vec<f64>,
}

impl Axis {
    /// Last value (m).
    pub fn end(&self) -> f64 {
        self.values[self.n - 1]
    }
    /// Cell `k` and weight `w` of `v`: `v = (1 - w) values[k] + w values[k + 1]`; `None` if `v`
    /// lies outside `[start, end]` by more than 1e-9 of a step.
    fn locate(&self, v: f64) -> Option<(usize, f64)> {
        if self.n == 1 {
            return (v == self.start).then_some((0, 0.0));
        }
        let u = (v - self.start) / self.step;
        let top = (self.n - 1) as f64;
        if !(u >= -1e-9 && u <= top + 1e-9) {
            return None;
        }
        let k = (u.floor().max(0.0) as usize).min(self.n - 2);
        Some((k, (u - k as f64).clamp(0.0, 1.0)))
    }
}

/// What a reader asks of a file's variables.
#[derive(Copy, Clone, Debug)]
pub struct Layout {
    /// `(time, y, x)` allowed (else only `(y, x)`).
    pub time: bool,
    /// The date of simulated time 0 (converts CF `since` time units).
    pub start: Epoch,
    /// Each axis needs at least two values (interpolated fields; a mask compared cell by cell
    /// does not).
    pub interpolate: bool,
}

/// Variables on one regular grid (and, if `time` is some, over time).
#[derive(Clone, Debug)]
pub struct GridFile {
    pub file: String,
    pub x: Axis,
    pub y: Axis,
    /// Record times in simulated time (s), strictly increasing; `None`: steady fields.
    pub time: Option<Vec<f64>>,
    /// The variables, values `[t][y][x]` row-major with ascending axes.
    pub vars: Vec<(String, Vec<f64>)>,
}

fn units_factor(u: Option<&str>) -> Option<f64> {
    match u.map(|s| s.trim()) {
        None | Some("m") | Some("meter") | Some("meters") | Some("metre") | Some("metres") => {
            Some(1.0)
        }
        Some("km") | Some("kilometer") | Some("kilometers") | Some("kilometre")
        | Some("kilometres") => Some(1000.0),
        _ => None,
    }
}

impl GridFile {
    /// Reads the variables `names` of `path`, validated for `layout`.
    pub fn open(path: &Path, names: &[&str], layout: Layout) -> Result<GridFile, FileError> {
        let file = path.display().to_string();
        let err = |v: Option<&str>, m: String| FileError {
            file: file.clone(),
            variable: v.map(|s| s.to_string()),
            message: m,
        };
        let mut nc = NcIn::open(path).map_err(|m| {
            // NcIn's message starts with the file name already
            let m = m
                .strip_prefix(&format!("{file}: "))
                .unwrap_or(&m)
                .to_string();
            err(None, m)
        })?;
        let mut read = |name: &str, what: &str| -> Result<InVar, FileError> {
            match nc.read(name) {
                Ok(Some(v)) => Ok(v),
                Ok(None) => {
                    let mut have = nc.var_names();
                    have.sort();
                    Err(err(
                        Some(name),
                        format!("{what}not found (the file has {})", have.join(", ")),
                    ))
                }
                Err(m) => Err(err(Some(name), m)),
            }
        };
        let mut vars = Vec::with_capacity(names.len());
        let mut dims: Option<Vec<String>> = None;
        for &n in names {
            let v = read(n, "")?;
            let d: Vec<String> = v.dims.iter().map(|d| d.0.clone()).collect();
            let ok = d == ["y", "x"] || (layout.time && d == ["time", "y", "x"]);
            if !ok {
                let want = if layout.time {
                    "(time, y, x) or (y, x)"
                } else {
                    "(y, x)"
                };
                return Err(err(
                    Some(n),
                    format!("has dimensions ({}): expected {want}", d.join(", ")),
                ));
            }
            if let Some(d0) = &dims
                && *d0 != d
            {
                return Err(err(
                    Some(n),
                    format!(
                        "has dimensions ({}), the other variables ({})",
                        d.join(", "),
                        d0.join(", ")
                    ),
                ));
            }
            dims = Some(d);
            vars.push((n.to_string(), v));
        }
        let axis = |v: &InVar, name: &str| -> Result<(Axis, bool), FileError> {
            let e = |m: String| err(Some(name), m);
            if v.dim_names() != [name] {
                return Err(e(format!(
                    "a coordinate variable over dimension {name} alone: it has ({})",
                    v.dim_names().join(", ")
                )));
            }
            let f = units_factor(v.text_attr("units")).ok_or_else(|| {
                e(format!(
                    "units {:?}: expected m (or km): the grid is regular in metres",
                    v.text_attr("units").unwrap_or("")
                ))
            })?;
            let mut x: Vec<f64> = v.values.iter().map(|&c| c * f).collect();
            if let Some(k) = x.iter().position(|c| !c.is_finite()) {
                return Err(e(format!("value {k} is {}: not finite", x[k])));
            }
            if x.is_empty() || (layout.interpolate && x.len() < 2) {
                return Err(e(format!(
                    "has {} values: at least 2 are needed to interpolate",
                    x.len()
                )));
            }
            let descending = x.len() >= 2 && x[1] < x[0];
            if descending {
                x.reverse();
            }
            if let Some(k) = x.windows(2).position(|w| !(w[1] > w[0])) {
                return Err(e(format!(
                    "is not strictly monotonic (values {k} and {}: {} and {})",
                    k + 1,
                    x[k],
                    x[k + 1]
                )));
            }
            let n = x.len();
            let step = if n >= 2 {
                (x[n - 1] - x[0]) / (n - 1) as f64
            } else {
                f64::NAN
            };
            if let Some(k) = x
                .windows(2)
                .position(|w| ((w[1] - w[0]) - step).abs() > 1e-6 * step)
            {
                return Err(e(format!(
                    "is not regular: spacing {} m between values {k} and {} against the mean {step} m",
                    x[k + 1] - x[k],
                    k + 1
                )));
            }
            Ok((
                Axis {
                    start: x[0],
                    step,
                    n,
                    values: x,
                },
                descending,
            ))
        };
        let (x, flip_x) = axis(&read("x", "coordinate variable ")?, "x")?;
        let (y, flip_y) = axis(&read("y", "coordinate variable ")?, "y")?;
        let timed = dims.as_ref().is_some_and(|d| d.len() == 3);
        let time = if timed {
            let tv = read("time", "coordinate variable ")?;
            let e = |m: String| err(Some("time"), m);
            if tv.dim_names() != ["time"] {
                return Err(e("a coordinate variable over dimension time alone".into()));
            }
            let units = tv
                .text_attr("units")
                .ok_or_else(|| e("has no units: \"s\" or \"<unit> since <date>\"".into()))?;
            let tu = parse_time_units(units, tv.text_attr("calendar")).map_err(e)?;
            let t: Vec<f64> = tv
                .values
                .iter()
                .map(|&v| tu.to_run_time(v, layout.start))
                .collect();
            if let Some(k) = t.iter().position(|v| !v.is_finite()) {
                return Err(e(format!("value {k} is not finite")));
            }
            if let Some(k) = t.windows(2).position(|w| !(w[1] > w[0])) {
                return Err(e(format!(
                    "is not strictly increasing (values {k} and {}: {} s and {} s of simulated time)",
                    k + 1,
                    t[k],
                    t[k + 1]
                )));
            }
            Some(t)
        } else {
            None
        };
        let nt = time.as_ref().map_or(1, |t| t.len());
        let mut out = Vec::with_capacity(vars.len());
        for (n, v) in vars {
            let sizes: Vec<usize> = v.dims.iter().map(|d| d.1).collect();
            let want = if timed {
                vec![nt, y.n, x.n]
            } else {
                vec![y.n, x.n]
            };
            if sizes != want {
                return Err(err(
                    Some(&n),
                    format!("has shape {sizes:?}, its coordinates {want:?}"),
                ));
            }
            let mut vals = v.values;
            if let Some(k) = vals.iter().position(|v| !v.is_finite()) {
                let (t, j, i) = (k / (x.n * y.n), (k / x.n) % y.n, k % x.n);
                let (xi, yj) = (
                    if flip_x {
                        x.values[x.n - 1 - i]
                    } else {
                        x.values[i]
                    },
                    if flip_y {
                        y.values[y.n - 1 - j]
                    } else {
                        y.values[j]
                    },
                );
                let at_t = if timed {
                    format!("time index {t}, ")
                } else {
                    String::new()
                };
                return Err(err(
                    Some(&n),
                    format!(
                        "holds a NaN or missing value at {at_t}y index {j}, x index {i} (x = {xi} m, y = {yj} m): fields must be defined everywhere"
                    ),
                ));
            }
            if flip_x || flip_y {
                let mut w = vec![0.0; vals.len()];
                for t in 0..nt {
                    for j in 0..y.n {
                        for i in 0..x.n {
                            let sj = if flip_y { y.n - 1 - j } else { j };
                            let si = if flip_x { x.n - 1 - i } else { i };
                            w[(t * y.n + j) * x.n + i] = vals[(t * y.n + sj) * x.n + si];
                        }
                    }
                }
                vals = w;
            }
            out.push((n, vals));
        }
        Ok(GridFile {
            file,
            x,
            y,
            time,
            vars: out,
        })
    }

    /// The message of a point outside the extent.
    fn outside(&self, x: f64, y: f64) -> String {
        format!(
            "the point ({x} m, {y} m) lies outside the file's extent [{}, {}] x [{}, {}] m",
            self.x.start,
            self.x.end(),
            self.y.start,
            self.y.end()
        )
    }

    /// Checks that the file covers the rectangle `[x0, x1] x [y0, y1]` (m) and, if it has times,
    /// the simulated times `[t0, t1]` (s). `what` names the region in the message.
    pub fn check_covers(
        &self,
        var: &str,
        rect: [f64; 4],
        times: [f64; 2],
        what: &str,
    ) -> Result<(), FileError> {
        let err = |m: String| FileError {
            file: self.file.clone(),
            variable: Some(var.to_string()),
            message: m,
        };
        let [x0, x1, y0, y1] = rect;
        for (x, y) in [(x0, y0), (x1, y1)] {
            if self.x.locate(x).is_none() || self.y.locate(y).is_none() {
                return Err(err(format!(
                    "{}: it must cover {what} [{x0}, {x1}] x [{y0}, {y1}] m",
                    self.outside(x, y)
                )));
            }
        }
        if let Some(t) = &self.time {
            let (a, b) = (t[0], t[t.len() - 1]);
            if !(a <= times[0] && b >= times[1]) {
                return Err(err(format!(
                    "its times [{a}, {b}] s of simulated time do not cover the run [{}, {}] s",
                    times[0], times[1]
                )));
            }
        }
        Ok(())
    }

    /// Variable `var` (index into `vars`) at `(x, y)` (m) and simulated time `t` (s): bilinear in
    /// space, linear in time. An error names the point or time and the file's range.
    pub fn sample(&self, var: usize, x: f64, y: f64, t: f64) -> Result<f64, FileError> {
        let (n, v) = &self.vars[var];
        let err = |m: String| FileError {
            file: self.file.clone(),
            variable: Some(n.clone()),
            message: m,
        };
        let (Some((i, wx)), Some((j, wy))) = (self.x.locate(x), self.y.locate(y)) else {
            return Err(err(self.outside(x, y)));
        };
        let (i1, j1) = ((i + 1).min(self.x.n - 1), (j + 1).min(self.y.n - 1));
        let nx = self.x.n;
        let plane = nx * self.y.n;
        let at = |k: usize| {
            let p = &v[k * plane..(k + 1) * plane];
            let (a, b) = (p[j * nx + i], p[j * nx + i1]);
            let (c, d) = (p[j1 * nx + i], p[j1 * nx + i1]);
            let lo = a + wx * (b - a);
            let hi = c + wx * (d - c);
            lo + wy * (hi - lo)
        };
        match &self.time {
            None => Ok(at(0)),
            Some(ts) => {
                let last = ts.len() - 1;
                if !(t >= ts[0] && t <= ts[last]) {
                    return Err(err(format!(
                        "time {t} s lies outside the file's times [{}, {}] s of simulated time",
                        ts[0], ts[last]
                    )));
                }
                if last == 0 {
                    return Ok(at(0));
                }
                let k = ts.partition_point(|&s| s <= t).clamp(1, last) - 1;
                let w = (t - ts[k]) / (ts[k + 1] - ts[k]);
                let (a, b) = (at(k), at(k + 1));
                Ok(if w == 0.0 { a } else { a + w * (b - a) })
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::io::nc::{OutFile, Values};

    /// A field file: variables `names` (values from `f(t, x, y)`) on the axes `xs`, `ys` and, if
    /// not empty, the times `ts` (units `t_units`).
    pub(crate) fn field_file(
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
        o.var(
            "x",
            &["x"],
            Values::F64(xs.to_vec()),
            "m",
            "x",
            "projection_x_coordinate",
        );
        o.var(
            "y",
            &["y"],
            Values::F64(ys.to_vec()),
            "m",
            "y",
            "projection_y_coordinate",
        );
        for (q, n) in names.iter().enumerate() {
            let mut v = vec![];
            for &t in if ts.is_empty() { &[0.0][..] } else { ts } {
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

    fn tmp(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("seaice-gf-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d.join(name)
    }

    const LAYOUT: Layout = Layout {
        time: true,
        start: Epoch(0.0),
        interpolate: true,
    };

    #[test]
    fn linear_fields_are_interpolated_exactly_in_space_and_time() {
        let p = tmp("lin.nc");
        let xs = [0.0, 1000.0, 2000.0, 3000.0];
        let ys = [-500.0, 500.0, 1500.0];
        // a decreasing time axis would be refused; a decreasing y axis is reversed
        let ys_desc: Vec<f64> = ys.iter().rev().copied().collect();
        field_file(
            &p,
            &xs,
            &ys_desc,
            &[0.0, 100.0],
            "s",
            &["u", "v"],
            |q, t, x, y| (q as f64 + 1.0) * (1.0 + 2e-3 * x - 3e-3 * y + 0.01 * t),
        );
        let g = GridFile::open(&p, &["u", "v"], LAYOUT).unwrap();
        assert_eq!(g.y.values, ys);
        for (x, y, t) in [
            (0.0, -500.0, 0.0),
            (1234.5, 77.0, 33.3),
            (3000.0, 1500.0, 100.0),
        ] {
            let exact = 1.0 + 2e-3 * x - 3e-3 * y + 0.01 * t;
            let u = g.sample(0, x, y, t).unwrap();
            let v = g.sample(1, x, y, t).unwrap();
            assert!(
                (u - exact).abs() < 1e-12 * exact.abs().max(1.0),
                "{u} {exact}"
            );
            assert!((v - 2.0 * exact).abs() < 2e-12 * exact.abs().max(1.0));
        }
        let e = g.sample(0, 3000.1, 0.0, 0.0).unwrap_err().to_string();
        assert!(
            e.contains("(3000.1 m, 0 m)") && e.contains("[0, 3000] x [-500, 1500] m"),
            "{e}"
        );
        let e = g.sample(0, 0.0, 0.0, 100.5).unwrap_err().to_string();
        assert!(e.contains("time 100.5 s") && e.contains("[0, 100]"), "{e}");
        let e = g
            .check_covers("u", [0.0, 3000.0, -500.0, 1500.0], [0.0, 200.0], "the run")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("lin.nc") && e.contains("`u`") && e.contains("do not cover"),
            "{e}"
        );
        g.check_covers("u", [0.0, 3000.0, -500.0, 1500.0], [0.0, 100.0], "the grid")
            .unwrap();
    }

    #[test]
    fn bad_files_each_give_one_line_naming_the_file_and_the_variable() {
        let xs = [0.0, 1.0, 2.0];
        let ys = [0.0, 1.0];
        let ok = |_: usize, _: f64, _: f64, _: f64| 1.0;
        let check = |p: &Path, names: &[&str], want: &[&str]| {
            let e = GridFile::open(p, names, LAYOUT).unwrap_err().to_string();
            assert!(!e.contains('\n'), "{e}");
            assert!(e.starts_with(&p.display().to_string()), "{e}");
            for w in want {
                assert!(e.contains(w), "{e} lacks {w}");
            }
        };
        // missing variable
        let p = tmp("missing.nc");
        field_file(&p, &xs, &ys, &[0.0, 1.0], "s", &["u"], ok);
        check(
            &p,
            &["uas"],
            &["`uas`", "not found", "the file has time, u, x, y"],
        );
        // non-monotonic coordinate
        let p = tmp("nonmono.nc");
        field_file(&p, &[0.0, 2.0, 1.0], &ys, &[0.0, 1.0], "s", &["u"], ok);
        check(&p, &["u"], &["`x`", "not strictly monotonic"]);
        // irregular coordinate
        let p = tmp("irregular.nc");
        field_file(&p, &[0.0, 1.0, 3.0], &ys, &[0.0, 1.0], "s", &["u"], ok);
        check(&p, &["u"], &["`x`", "not regular"]);
        // NaN in a field
        let p = tmp("nan.nc");
        field_file(&p, &xs, &ys, &[0.0, 1.0], "s", &["u"], |_, t, x, _| {
            if t == 1.0 && x == 2.0 { f64::NAN } else { 1.0 }
        });
        check(
            &p,
            &["u"],
            &["`u`", "NaN or missing value", "time index 1", "x index 2"],
        );
        // time not increasing
        let p = tmp("time.nc");
        field_file(&p, &xs, &ys, &[5.0, 1.0], "s", &["u"], ok);
        check(&p, &["u"], &["`time`", "not strictly increasing"]);
        // wrong dimensions: a steady field where only (y, x) is allowed is fine; a timed one is not
        let p = tmp("dims.nc");
        field_file(&p, &xs, &ys, &[0.0, 1.0], "s", &["mask"], ok);
        let e = GridFile::open(
            &p,
            &["mask"],
            Layout {
                time: false,
                ..LAYOUT
            },
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("`mask`") && e.contains("has dimensions (time, y, x): expected (y, x)"),
            "{e}"
        );
        // bad time units
        let p = tmp("units.nc");
        field_file(&p, &xs, &ys, &[0.0, 1.0], "fortnights", &["u"], ok);
        check(&p, &["u"], &["`time`", "fortnights"]);
        // CF time units are converted through the start date
        let p = tmp("cf.nc");
        field_file(
            &p,
            &xs,
            &ys,
            &[24.0, 48.0],
            "hours since 1969-12-31",
            &["u"],
            ok,
        );
        let g = GridFile::open(&p, &["u"], LAYOUT).unwrap();
        assert_eq!(g.time, Some(vec![0.0, 86400.0]));
    }
}
