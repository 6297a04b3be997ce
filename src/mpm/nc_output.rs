//! The netCDF outputs of a run (`output.netcdf = true`), CF-1.8, netCDF-3 64-bit offset:
//!
//! - `fields.nc`: the gridded fields of every snapshot ([`GriddedFields`]) on `(time, y, x)`, the
//!   cell centres as coordinates `x`, `y` (m), `time` in `seconds since <time.start>`;
//! - `particles.nc`: the points as a CF discrete sampling geometry, `featureType = "trajectory"`,
//!   one feature per point (`trajectory` = its id) on the snapshot times (`time(time)`, the
//!   orthogonal multidimensional representation): position, velocity, stresses, mass, area,
//!   thickness, concentration, crack count and, per crack (dimension `crack`), its normal angle,
//!   `u_n` and `u_t`. A removed point, or a crack a point does not have, holds `_FillValue`.
//!
//! Every variable has `units`, `long_name` and, where CF has one, `standard_name`; the global
//! attributes name the scene and the seaice version. At each snapshot the file is rewritten whole
//! with the records before it and the new one (atomically: temporary name, then rename), so that a
//! run that stops keeps every snapshot it wrote, and a resumed run continues the file.

use super::fields::{FIELDS, GriddedFields};
use super::particles::Particles;
use crate::io::cf_time::{Epoch, format_date};
use crate::io::nc::{Attr, FILL_F64, FILL_I32, NcIn, OutFile, Values, text};
use crate::material::MAX_CRACKS;
use std::path::Path;

/// What the global attributes say.
#[derive(Clone, Debug)]
pub struct NcHeader {
    pub scene: String,
    pub scene_file: String,
    /// Date of simulated time 0.
    pub start: Epoch,
}

/// The seaice version written into the files.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

fn global(h: &NcHeader, title: &str) -> Vec<(String, Attr)> {
    vec![
        text("Conventions", "CF-1.8"),
        text("title", format!("{title}, scene {}", h.scene)),
        text("source", format!("seaice {VERSION}")),
        text("seaice_version", VERSION),
        text("scene", h.scene.clone()),
        text("scene_file", h.scene_file.clone()),
    ]
}

fn time_var(o: &mut OutFile, times: &[f64], start: Epoch) {
    let units = format!("seconds since {}", format_date(start));
    let v = o.var(
        "time",
        &["time"],
        Values::F64(times.to_vec()),
        &units,
        "simulated time",
        "time",
    );
    v.attrs.push(text("calendar", "proleptic_gregorian"));
    v.attrs.push(text("axis", "T"));
}

/// Records of an existing file: times and, per record, the values of each of `vars`; empty if
/// there is no file or its layout differs (`dims` of each variable, outermost first, with `*` for
/// the time dimension).
fn read_records(path: &Path, vars: &[(&str, &[(&str, usize)])]) -> (Vec<f64>, Vec<Vec<Vec<f64>>>) {
    let none = (Vec::new(), Vec::new());
    if !path.exists() {
        return none;
    }
    let Ok(mut nc) = NcIn::open(path) else {
        return none;
    };
    let Ok(Some(t)) = nc.read("time") else {
        return none;
    };
    let nt = t.values.len();
    let mut recs = vec![Vec::with_capacity(vars.len()); nt];
    for (name, dims) in vars {
        let Ok(Some(v)) = nc.read(name) else {
            return none;
        };
        let want: Vec<(String, usize)> = dims
            .iter()
            .map(|&(d, n)| (d.to_string(), if d == "time" { nt } else { n }))
            .collect();
        if v.dims != want {
            return none;
        }
        // the values of record k: strided over the dimensions before `time`
        let ti = dims.iter().position(|d| d.0 == "time").unwrap_or(0);
        let outer: usize = want[..ti].iter().map(|d| d.1).product();
        let inner: usize = want[ti + 1..].iter().map(|d| d.1).product();
        for (k, rec) in recs.iter_mut().enumerate() {
            let mut r = Vec::with_capacity(outer * inner);
            for o in 0..outer {
                let at = (o * nt + k) * inner;
                r.extend_from_slice(&v.values[at..at + inner]);
            }
            rec.push(r);
        }
    }
    (t.values, recs)
}

/// Keeps the records before `time`, adds `rec` at `time`.
fn append(times: &mut Vec<f64>, recs: &mut Vec<Vec<Vec<f64>>>, time: f64, rec: Vec<Vec<f64>>) {
    let keep = times.iter().take_while(|&&t| t < time).count();
    times.truncate(keep);
    recs.truncate(keep);
    times.push(time);
    recs.push(rec);
}

/// Lays records out with `time` at position `ti` of the dimensions: `outer` blocks before it,
/// `inner` values after it.
fn layout(recs: &[Vec<Vec<f64>>], var: usize, outer: usize, inner: usize) -> Vec<f64> {
    let nt = recs.len();
    let mut out = vec![0.0; outer * nt * inner];
    for (k, r) in recs.iter().enumerate() {
        let v = &r[var];
        for o in 0..outer {
            out[(o * nt + k) * inner..(o * nt + k + 1) * inner]
                .copy_from_slice(&v[o * inner..(o + 1) * inner]);
        }
    }
    out
}

/// Adds the snapshot `f` at simulated time `time` (s) to `fields.nc` at `path`.
pub fn append_fields(
    path: &Path,
    h: &NcHeader,
    time: f64,
    f: &GriddedFields,
) -> std::io::Result<()> {
    let (nx, ny) = (f.nx, f.ny);
    let dims: &[(&str, usize)] = &[("time", 0), ("y", ny), ("x", nx)];
    let specs: Vec<(&str, &[(&str, usize)])> = FIELDS.iter().map(|i| (i.name, dims)).collect();
    let (mut times, mut recs) = read_records(path, &specs);
    let rec: Vec<Vec<f64>> = f.columns().iter().map(|c| c.to_vec()).collect();
    append(&mut times, &mut recs, time, rec);
    let mut o = OutFile {
        dims: vec![("y".into(), ny), ("x".into(), nx)],
        record: Some(("time".into(), times.len())),
        attrs: global(h, "seaice gridded sea-ice fields"),
        ..Default::default()
    };
    time_var(&mut o, &times, h.start);
    let xs: Vec<f64> = (0..nx).map(|i| f.x(i)).collect();
    let ys: Vec<f64> = (0..ny).map(|j| f.y(j)).collect();
    o.var(
        "x",
        &["x"],
        Values::F64(xs),
        "m",
        "x of the cell centre",
        "projection_x_coordinate",
    )
    .attrs
    .push(text("axis", "X"));
    o.var(
        "y",
        &["y"],
        Values::F64(ys),
        "m",
        "y of the cell centre",
        "projection_y_coordinate",
    )
    .attrs
    .push(text("axis", "Y"));
    for (k, info) in FIELDS.iter().enumerate() {
        let v = o.var(
            info.name,
            &["time", "y", "x"],
            Values::F64(layout(&recs, k, 1, nx * ny)),
            info.units,
            info.long_name,
            info.standard_name,
        );
        v.attrs
            .push(("_FillValue".into(), Attr::F64(vec![FILL_F64])));
        if k >= 2 && info.name != "div" && info.name != "shear" {
            v.attrs.push(text(
                "cell_methods",
                "area: mean where sea_ice (weights: point areas)",
            ));
        }
    }
    o.write(path)
}

/// The point variables of `particles.nc` (per point and time): name, units, long_name,
/// standard_name.
const POINT_VARS: [(&str, &str, &str, &str); 11] = [
    (
        "x",
        "m",
        "x of the material point",
        "projection_x_coordinate",
    ),
    (
        "y",
        "m",
        "y of the material point",
        "projection_y_coordinate",
    ),
    (
        "u",
        "m s-1",
        "sea ice x velocity of the material point",
        "sea_ice_x_velocity",
    ),
    (
        "v",
        "m s-1",
        "sea ice y velocity of the material point",
        "sea_ice_y_velocity",
    ),
    (
        "sxx",
        "Pa",
        "sea ice stress xx (Cauchy stress of the ice cross-section)",
        "",
    ),
    (
        "syy",
        "Pa",
        "sea ice stress yy (Cauchy stress of the ice cross-section)",
        "",
    ),
    (
        "sxy",
        "Pa",
        "sea ice stress xy (Cauchy stress of the ice cross-section)",
        "",
    ),
    ("mass", "kg", "mass of the material point", ""),
    ("area", "m2", "area of the material point", ""),
    (
        "h",
        "m",
        "sea ice thickness of the material point",
        "sea_ice_thickness",
    ),
    (
        "A",
        "1",
        "sea ice concentration of the material point",
        "sea_ice_area_fraction",
    ),
];
/// The per-crack variables: name, units, long_name.
const CRACK_VARS: [(&str, &str, &str); 3] = [
    (
        "crack_angle",
        "degree",
        "direction of the crack normal, counter-clockwise from +x",
    ),
    (
        "crack_un",
        "m",
        "normal displacement jump u_n of the crack (opening)",
    ),
    (
        "crack_ut",
        "m",
        "tangential displacement jump u_t of the crack",
    ),
];

/// Adds the points `p` at simulated time `time` (s) to `particles.nc` at `path`; `n_traj`
/// features, one per point id `0..n_traj`.
pub fn append_particles(
    path: &Path,
    h: &NcHeader,
    time: f64,
    p: &Particles,
    n_traj: usize,
) -> std::io::Result<()> {
    let d2: &[(&str, usize)] = &[("trajectory", n_traj), ("time", 0)];
    let d3: &[(&str, usize)] = &[("trajectory", n_traj), ("time", 0), ("crack", MAX_CRACKS)];
    let mut specs: Vec<(&str, &[(&str, usize)])> = POINT_VARS.iter().map(|v| (v.0, d2)).collect();
    specs.push(("n_cracks", d2));
    specs.extend(CRACK_VARS.iter().map(|v| (v.0, d3)));
    let (mut times, mut recs) = read_records(path, &specs);
    let mut rec = vec![vec![f64::NAN; n_traj]; POINT_VARS.len() + 1];
    rec.extend((0..CRACK_VARS.len()).map(|_| vec![f64::NAN; n_traj * MAX_CRACKS]));
    for k in 0..p.len() {
        let id = p.id[k] as usize;
        if id >= n_traj {
            continue;
        }
        let s = p.stress[k];
        let vals = [
            p.x[k], p.y[k], p.vx[k], p.vy[k], s.xx, s.yy, s.xy, p.mass[k], p.area[k], p.thick[k],
            p.conc[k],
        ];
        for (q, v) in vals.into_iter().enumerate() {
            rec[q][id] = v;
        }
        let nc = p.n_cracks[k] as usize;
        rec[POINT_VARS.len()][id] = nc as f64;
        for c in 0..nc.min(MAX_CRACKS) {
            let cr = p.cracks[k][c];
            let base = POINT_VARS.len() + 1;
            rec[base][id * MAX_CRACKS + c] = cr.angle.to_degrees();
            rec[base + 1][id * MAX_CRACKS + c] = cr.un;
            rec[base + 2][id * MAX_CRACKS + c] = cr.ut;
        }
    }
    append(&mut times, &mut recs, time, rec);
    let mut o = OutFile {
        dims: vec![
            ("trajectory".into(), n_traj),
            ("time".into(), times.len()),
            ("crack".into(), MAX_CRACKS),
        ],
        attrs: global(h, "seaice material points"),
        ..Default::default()
    };
    o.attrs.push(text("featureType", "trajectory"));
    time_var(&mut o, &times, h.start);
    o.var(
        "trajectory",
        &["trajectory"],
        Values::I32((0..n_traj as i32).collect()),
        "",
        "id of the material point (its index at seeding)",
        "",
    )
    .attrs
    .push(text("cf_role", "trajectory_id"));
    for (q, (name, units, long, std)) in POINT_VARS.iter().enumerate() {
        let v = o.var(
            name,
            &["trajectory", "time"],
            Values::F64(layout(&recs, q, n_traj, 1)),
            units,
            long,
            std,
        );
        v.attrs
            .push(("_FillValue".into(), Attr::F64(vec![FILL_F64])));
        if !matches!(*name, "x" | "y") {
            v.attrs.push(text("coordinates", "time y x"));
        }
    }
    let counts: Vec<i32> = layout(&recs, POINT_VARS.len(), n_traj, 1)
        .iter()
        .map(|&c| if c.is_finite() { c as i32 } else { FILL_I32 })
        .collect();
    let v = o.var(
        "n_cracks",
        &["trajectory", "time"],
        Values::I32(counts),
        "1",
        "number of cracks (leads) of the material point",
        "",
    );
    v.attrs
        .push(("_FillValue".into(), Attr::I32(vec![FILL_I32])));
    v.attrs.push(text("coordinates", "time y x"));
    for (q, (name, units, long)) in CRACK_VARS.iter().enumerate() {
        let v = o.var(
            name,
            &["trajectory", "time", "crack"],
            Values::F64(layout(&recs, POINT_VARS.len() + 1 + q, n_traj, MAX_CRACKS)),
            units,
            long,
            "",
        );
        v.attrs
            .push(("_FillValue".into(), Attr::F64(vec![FILL_F64])));
        v.attrs.push(text("coordinates", "time y x"));
    }
    o.write(path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpm::grid::{Boundary, Grid, Sides};
    use crate::mpm::particles::NewPoint;

    fn points() -> Particles {
        let mut p = Particles::default();
        for k in 0..4 {
            p.push(NewPoint {
                x: 100.0 + 200.0 * k as f64,
                y: 50.0,
                area: 1e4,
                thick: 1.0 + k as f64,
                compactness: 1.0,
                density: 900.0,
                mat: 0,
            });
        }
        p
    }

    #[test]
    fn records_append_in_time_and_read_back_equal() {
        let d = std::env::temp_dir().join(format!("seaice-ncout-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let h = NcHeader {
            scene: "s".into(),
            scene_file: "s.toml".into(),
            start: Epoch(0.0),
        };
        let mut p = points();
        p.n_cracks[1] = 1;
        p.cracks[1][0].un = 0.5;
        let pp = d.join("particles.nc");
        append_particles(&pp, &h, 0.0, &p, 4).unwrap();
        p.vx[2] = 0.125;
        // a removed point is filled
        let keep = [true, true, true, false];
        p.retain(&keep);
        append_particles(&pp, &h, 10.0, &p, 4).unwrap();
        // a rewrite of a later time replaces it (a resumed run)
        p.vx[2] = 0.25;
        append_particles(&pp, &h, 10.0, &p, 4).unwrap();
        let mut nc = NcIn::open(&pp).unwrap();
        assert_eq!(nc.read("time").unwrap().unwrap().values, [0.0, 10.0]);
        let u = nc.read("u").unwrap().unwrap();
        assert_eq!(u.dim_names(), ["trajectory", "time"]);
        assert_eq!(u.values[2 * 2 + 1], 0.25);
        assert!(u.values[3 * 2 + 1].is_nan());
        let un = nc.read("crack_un").unwrap().unwrap();
        assert_eq!(un.values[(2 + 1) * MAX_CRACKS], 0.5);
        assert!(un.values[MAX_CRACKS].is_nan());
        let n = nc.read("n_cracks").unwrap().unwrap();
        assert_eq!(n.values[2], 1.0);
        assert!(n.values[7].is_nan());

        let open = Boundary::Open;
        let g = Grid {
            x0: 0.0,
            y0: 0.0,
            dx: 200.0,
            nx: 5,
            ny: 1,
            sides: Sides {
                left: open,
                right: open,
                bottom: open,
                top: open,
            },
        };
        let fp = d.join("fields.nc");
        let f0 = GriddedFields::of_points(&g, &points());
        append_fields(&fp, &h, 0.0, &f0).unwrap();
        let f1 = GriddedFields::of_points(&g, &p);
        append_fields(&fp, &h, 5.0, &f1).unwrap();
        let mut nc = NcIn::open(&fp).unwrap();
        let hv = nc.read("h").unwrap().unwrap();
        assert_eq!(hv.dim_names(), ["time", "y", "x"]);
        assert_eq!(&hv.values[..4], &f0.h[..4]);
        assert!(hv.values[4].is_nan() && hv.values[9].is_nan() && hv.values[8].is_nan());
        assert_eq!(hv.text_attr("standard_name"), Some("sea_ice_thickness"));
        let t = nc.read("time").unwrap().unwrap();
        assert_eq!(
            t.text_attr("units"),
            Some("seconds since 1970-01-01 00:00:00")
        );
        std::fs::remove_dir_all(&d).unwrap();
    }
}
