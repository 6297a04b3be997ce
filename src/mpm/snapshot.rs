//! Snapshot files of the material points: CSV with named columns (the VTK XML polydata for
//! ParaView is [`super::paraview`]'s), SVG figures of sigma_yy (seed Figure 2 style) and of the velocity (Figure 4 style). All written
//! atomically.

use super::particles::Particles;
use crate::material::MAX_CRACKS;
use crate::output::write_csv;
use crate::plot::{CellField, FieldMap, MapFrame};
use std::path::Path;

/// Column names of the particle CSV.
pub fn csv_header() -> Vec<String> {
    let mut h: Vec<String> = [
        "id",
        "x",
        "y",
        "vx",
        "vy",
        "sxx",
        "syy",
        "sxy",
        "mass",
        "area",
        "thickness",
        "compactness",
        "n_cracks",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for c in 1..=MAX_CRACKS {
        h.push(format!("crack{c}_angle_deg"));
        h.push(format!("crack{c}_un"));
        h.push(format!("crack{c}_ut"));
    }
    h
}

fn row(p: &Particles, k: usize) -> Vec<f64> {
    let s = p.stress[k];
    let mut r = vec![
        p.id[k] as f64,
        p.x[k],
        p.y[k],
        p.vx[k],
        p.vy[k],
        s.xx,
        s.yy,
        s.xy,
        p.mass[k],
        p.area[k],
        p.thick[k],
        p.conc[k],
        p.n_cracks[k] as f64,
    ];
    for c in 0..MAX_CRACKS {
        if c < p.n_cracks[k] as usize {
            let cr = p.cracks[k][c];
            r.extend([cr.angle.to_degrees(), cr.un, cr.ut]);
        } else {
            r.extend([0.0, 0.0, 0.0]);
        }
    }
    r
}

/// Writes the points as CSV (m, m/s, Pa, kg, m2, m; crack angles in degrees from +x, jumps in m;
/// columns of absent cracks are 0). Points in id order.
pub fn write_particles_csv(path: &Path, p: &Particles) -> std::io::Result<()> {
    let h = csv_header();
    let hr: Vec<&str> = h.iter().map(|s| s.as_str()).collect();
    let order = id_order(p);
    write_csv(path, &hr, order.iter().map(|&k| row(p, k)))
}

fn id_order(p: &Particles) -> Vec<usize> {
    let mut o: Vec<usize> = (0..p.len()).collect();
    o.sort_by_key(|&k| p.id[k]);
    o
}

/// sigma_yy over the ice as a filled field (seed Figure 2 style) and velocity arrows over the ice
/// (Figure 4 style), each with the shores of `frame`; `cell` (m) is the averaging cell of the arrows.
pub fn write_figures(
    dir: &Path,
    tag: &str,
    p: &Particles,
    time: f64,
    frame: &MapFrame,
    cell: f64,
) -> std::io::Result<()> {
    let days = time / 86400.0;
    let field = |f: &dyn Fn(usize) -> f64, dx: f64| {
        let pts: Vec<_> = (0..p.len())
            .map(|k| (p.x[k], p.y[k], f(k), p.mass[k]))
            .collect();
        CellField::from_points(&pts, frame.origin, dx)
    };
    let mut m = FieldMap::new(format!(
        "\u{3c3}_yy at t = {days:.3} d (mean of the points of each grid cell)"
    ));
    m.field = Some(field(&|k| p.stress[k].yy, frame.cell));
    m.value_label = "\u{3c3}_yy (Pa)".into();
    m.shores = frame.shores.clone();
    m.save(&dir.join(format!("syy_{tag}.svg")))?;
    let mut q = FieldMap::new(format!(
        "Ice velocity at t = {days:.3} d (mass-weighted mean per {} km cell)",
        crate::plot::tick_label(cell * 1e-3, cell * 1e-3)
    ));
    q.mask = Some(field(&|_| 1.0, frame.spacing));
    q.arrows = cell_mean_velocities(p, cell);
    q.arrow_unit = "m/s".into();
    q.shores = frame.shores.clone();
    q.save(&dir.join(format!("velocity_{tag}.svg")))
}

/// Mass-weighted mean velocity of the points in each square cell of side `cell` (m), placed at the
/// cells' centres of mass: `(x, y, vx, vy)`. Averaging over a cell shows the flow rather than the
/// scatter of single points (a point cut loose by an open lead carries its own velocity).
pub fn cell_mean_velocities(p: &Particles, cell: f64) -> Vec<(f64, f64, f64, f64)> {
    use std::collections::BTreeMap;
    let mut acc: BTreeMap<(i64, i64), [f64; 5]> = BTreeMap::new();
    for k in 0..p.len() {
        let key = (
            (p.x[k] / cell).floor() as i64,
            (p.y[k] / cell).floor() as i64,
        );
        let a = acc.entry(key).or_insert([0.0; 5]);
        let m = p.mass[k];
        a[0] += m;
        a[1] += m * p.x[k];
        a[2] += m * p.y[k];
        a[3] += m * p.vx[k];
        a[4] += m * p.vy[k];
    }
    acc.values()
        .filter(|a| a[0] > 0.0)
        .map(|a| (a[1] / a[0], a[2] / a[0], a[3] / a[0], a[4] / a[0]))
        .collect()
}
