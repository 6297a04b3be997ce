//! Measures of a gridded deformation field for the box test (validation/box-test.md): how much of
//! the shear the most deforming cells carry, the connected features of high deformation (linear
//! kinematic features, LKFs), speeds and mean thickness. Pure functions over the rows of a
//! `fields_tNNNNNNNNNNs.csv` file (one row per cell centre: `x, y, u, v, h, A, div, shear` in
//! m, m, m/s, m/s, m, 1, 1/s, 1/s; `h` and `A` empty where the cell has no ice).
//!
//! Only cells with ice (`h` present) count. Definitions:
//! - **top share** `S_q`: the share of the total shear `sum shear` carried by the `round(q n)` cells
//!   of largest shear (at least one), `n` the ice cells; uniform shear gives `S_0.1 = 0.1`, a shear
//!   concentrated in one cell in ten gives 1 ([`top_shear_share`]). Cells have equal areas (a
//!   regular grid), so this is the area-weighted share.
//! - **features**: the connected sets (8-connected by default: diagonal neighbours join, so a
//!   diagonal LKF on the grid stays one feature; 4-connected on request) of ice cells whose total
//!   deformation `sqrt(div^2 + shear^2)` exceeds a threshold (0.1 1/day by default,
//!   [`DEFORMATION_THRESHOLD`]) ([`features`]). A feature's **length** is its largest extent: the
//!   largest distance between two of its cell centres (over the convex hull of the centres) plus the
//!   width of one cell along that line, `dx |cos phi| + dy |sin phi|`, so that a straight row of n
//!   cells is `n dx` long, a diagonal of n cells `n sqrt(2) dx`, one cell `dx`. A curved or
//!   branched feature counts once with its largest extent (not its arc length): the count and
//!   lengths are those of connected regions, not of the LKF detection of Hutter et al. (2019) that
//!   splits and reconnects segments, so they are comparable between our runs, not one to one with
//!   the papers' LKF counts.
//! - **speeds**: mean and max of `sqrt(u^2 + v^2)` over the ice cells; **thickness**: mean `h`
//!   over the ice cells and the mean ice volume per unit area `mean(h A)` ([`measures`]).

use std::collections::HashMap;
use std::path::Path;

/// 0.1 per day in 1/s: the threshold of total deformation for a feature.
pub const DEFORMATION_THRESHOLD: f64 = 0.1 / 86_400.0;

/// One cell of a gridded field.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct FieldRow {
    pub x: f64,
    pub y: f64,
    pub u: f64,
    pub v: f64,
    /// Ice thickness (m), `None` where the cell has no ice.
    pub h: Option<f64>,
    /// Concentration (-), `None` where the cell has no ice.
    pub a: Option<f64>,
    /// `du/dx + dv/dy` (1/s).
    pub div: f64,
    /// `sqrt((du/dx - dv/dy)^2 + (du/dy + dv/dx)^2)` (1/s).
    pub shear: f64,
}

impl FieldRow {
    /// Total deformation `sqrt(div^2 + shear^2)` (1/s).
    #[inline]
    pub fn total_deformation(&self) -> f64 {
        self.div.hypot(self.shear)
    }
}

/// Errors of a gridded field.
#[derive(Debug, thiserror::Error)]
pub enum LkfError {
    #[error("cannot read {file}: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}: line {line}: {message}")]
    Row {
        file: String,
        line: usize,
        message: String,
    },
    #[error("the field's cells do not form a regular grid: {0}")]
    Grid(String),
}

/// The rows on their regular lattice: `index[j * nx + i]` is the row at cell `(i, j)`.
#[derive(Clone, Debug)]
pub struct FieldGrid {
    pub rows: Vec<FieldRow>,
    pub nx: usize,
    pub ny: usize,
    /// Cell spacing (m) along x and y.
    pub dx: f64,
    pub dy: f64,
    /// Centre of cell (0, 0) (m).
    pub x0: f64,
    pub y0: f64,
    index: Vec<Option<usize>>,
}

/// Smallest positive gap between the sorted distinct values, or `None` if there is one value.
fn spacing(vals: &mut [f64]) -> Option<f64> {
    vals.sort_by(f64::total_cmp);
    let tol = 1e-9 * (1.0 + vals.iter().fold(0.0f64, |m, v| m.max(v.abs())));
    vals.windows(2)
        .map(|w| w[1] - w[0])
        .filter(|&d| d > tol)
        .min_by(f64::total_cmp)
}

impl FieldGrid {
    /// Places the rows on their lattice (the spacing is the smallest gap between cell centres; a
    /// single row or column takes the other direction's spacing). Errors: no rows, non-finite
    /// coordinates, a centre off the lattice, two rows in one cell.
    pub fn new(rows: Vec<FieldRow>) -> Result<FieldGrid, LkfError> {
        if rows.is_empty() {
            return Err(LkfError::Grid("no cells".into()));
        }
        if let Some(r) = rows.iter().find(|r| !(r.x.is_finite() && r.y.is_finite())) {
            return Err(LkfError::Grid(format!(
                "a cell centre ({}, {}) is not finite",
                r.x, r.y
            )));
        }
        let mut xs: Vec<f64> = rows.iter().map(|r| r.x).collect();
        let mut ys: Vec<f64> = rows.iter().map(|r| r.y).collect();
        let (sx, sy) = (spacing(&mut xs), spacing(&mut ys));
        let (dx, dy) = match (sx, sy) {
            (Some(a), Some(b)) => (a, b),
            (Some(a), None) => (a, a),
            (None, Some(b)) => (b, b),
            (None, None) => (1.0, 1.0),
        };
        let (x0, y0) = (xs[0], ys[0]);
        let nx = ((xs[xs.len() - 1] - x0) / dx).round() as usize + 1;
        let ny = ((ys[ys.len() - 1] - y0) / dy).round() as usize + 1;
        if (nx as f64) * (ny as f64) > 1e9 {
            return Err(LkfError::Grid(format!("{nx} x {ny} cells: too many")));
        }
        let mut index = vec![None; nx * ny];
        for (k, r) in rows.iter().enumerate() {
            let fi = (r.x - x0) / dx;
            let fj = (r.y - y0) / dy;
            let (i, j) = (fi.round(), fj.round());
            if (fi - i).abs() > 1e-6 || (fj - j).abs() > 1e-6 {
                return Err(LkfError::Grid(format!(
                    "cell centre ({}, {}) is off the lattice of spacing ({dx}, {dy}) m from ({x0}, {y0})",
                    r.x, r.y
                )));
            }
            let c = j as usize * nx + i as usize;
            if let Some(prev) = index[c] {
                let p: &FieldRow = &rows[prev];
                return Err(LkfError::Grid(format!(
                    "two rows at the cell centre ({}, {}) (also ({}, {}))",
                    r.x, r.y, p.x, p.y
                )));
            }
            index[c] = Some(k);
        }
        Ok(FieldGrid {
            rows,
            nx,
            ny,
            dx,
            dy,
            x0,
            y0,
            index,
        })
    }

    /// The row at cell `(i, j)`, if any.
    #[inline]
    pub fn at(&self, i: usize, j: usize) -> Option<&FieldRow> {
        self.index[j * self.nx + i].map(|k| &self.rows[k])
    }

    /// The rows with ice.
    pub fn ice(&self) -> impl Iterator<Item = &FieldRow> {
        self.rows.iter().filter(|r| r.h.is_some())
    }
}

/// Share of the total shear carried by the `round(fraction n)` (at least 1) ice cells of largest
/// shear; `None` without ice or with zero total shear.
pub fn top_shear_share(g: &FieldGrid, fraction: f64) -> Option<f64> {
    let mut s: Vec<f64> = g.ice().map(|r| r.shear.abs()).collect();
    let total: f64 = s.iter().sum();
    if s.is_empty() || !(total > 0.0) || !total.is_finite() {
        return None;
    }
    s.sort_by(|a, b| b.total_cmp(a));
    let k = ((fraction * s.len() as f64).round() as usize).clamp(1, s.len());
    Some(s[..k].iter().sum::<f64>() / total)
}

/// Neighbourhood of [`features`].
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Connectivity {
    Four,
    Eight,
}

/// A connected feature of high deformation.
#[derive(Clone, Debug, PartialEq)]
pub struct Feature {
    /// Its cells `(i, j)`.
    pub cells: Vec<(usize, usize)>,
    /// Largest extent (m), see the module docs.
    pub length: f64,
}

/// The connected sets of ice cells whose total deformation exceeds `threshold` (1/s), in the
/// order of their first cell (row by row from the lower left).
pub fn features(g: &FieldGrid, threshold: f64, conn: Connectivity) -> Vec<Feature> {
    let (nx, ny) = (g.nx, g.ny);
    let hot = |i: usize, j: usize| {
        g.at(i, j)
            .is_some_and(|r| r.h.is_some() && r.total_deformation() > threshold)
    };
    let mut seen = vec![false; nx * ny];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    let nbrs: &[(isize, isize)] = match conn {
        Connectivity::Four => &[(1, 0), (-1, 0), (0, 1), (0, -1)],
        Connectivity::Eight => &[
            (1, 0),
            (-1, 0),
            (0, 1),
            (0, -1),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ],
    };
    for j in 0..ny {
        for i in 0..nx {
            if seen[j * nx + i] || !hot(i, j) {
                continue;
            }
            let mut cells = Vec::new();
            seen[j * nx + i] = true;
            stack.push((i, j));
            while let Some((ci, cj)) = stack.pop() {
                cells.push((ci, cj));
                for &(di, dj) in nbrs {
                    let (ni, nj) = (ci as isize + di, cj as isize + dj);
                    if ni < 0 || nj < 0 || ni >= nx as isize || nj >= ny as isize {
                        continue;
                    }
                    let (ni, nj) = (ni as usize, nj as usize);
                    if !seen[nj * nx + ni] && hot(ni, nj) {
                        seen[nj * nx + ni] = true;
                        stack.push((ni, nj));
                    }
                }
            }
            cells.sort_by_key(|&(a, b)| (b, a));
            let length = extent(&cells, g.dx, g.dy);
            out.push(Feature { cells, length });
        }
    }
    out
}

/// Largest distance between two cell centres plus one cell's width along that line (m).
fn extent(cells: &[(usize, usize)], dx: f64, dy: f64) -> f64 {
    let hull = convex_hull(cells);
    let (mut best, mut dir) = (0.0f64, (1.0, 0.0));
    for (k, &(i1, j1)) in hull.iter().enumerate() {
        for &(i2, j2) in &hull[k + 1..] {
            let ex = (i2 as f64 - i1 as f64) * dx;
            let ey = (j2 as f64 - j1 as f64) * dy;
            let d = ex.hypot(ey);
            if d > best {
                best = d;
                dir = (ex / d, ey / d);
            }
        }
    }
    best + dx * dir.0.abs() + dy * dir.1.abs()
}

/// Convex hull of lattice points (Andrew's monotone chain, exact in integers); collinear points
/// dropped. One or two distinct points are returned as they are.
fn convex_hull(cells: &[(usize, usize)]) -> Vec<(usize, usize)> {
    let mut p: Vec<(i64, i64)> = cells.iter().map(|&(i, j)| (i as i64, j as i64)).collect();
    p.sort_unstable();
    p.dedup();
    if p.len() <= 2 {
        return p
            .into_iter()
            .map(|(i, j)| (i as usize, j as usize))
            .collect();
    }
    let cross = |o: (i64, i64), a: (i64, i64), b: (i64, i64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut h: Vec<(i64, i64)> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = h.len();
        let it: Box<dyn Iterator<Item = &(i64, i64)>> = if pass == 0 {
            Box::new(p.iter())
        } else {
            Box::new(p.iter().rev())
        };
        for &q in it {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h.into_iter()
        .map(|(i, j)| (i as usize, j as usize))
        .collect()
}

/// The box test's measures of one gridded field.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Measures {
    /// Ice cells.
    pub ice_cells: usize,
    /// Share of the total shear in the top 10 % of the cells (`None`: no shear).
    pub top10_shear_share: Option<f64>,
    /// Threshold of total deformation (1/s).
    pub threshold: f64,
    /// Number of features above the threshold.
    pub features: usize,
    /// Their lengths (m): mean, largest, sum (0 without features).
    pub mean_feature_length: f64,
    pub max_feature_length: f64,
    pub total_feature_length: f64,
    /// Share of the ice cells above the threshold.
    pub deforming_share: f64,
    /// Mean and largest ice speed (m/s).
    pub mean_speed: f64,
    pub max_speed: f64,
    /// Mean ice thickness `h` (m) and concentration, mean volume per area `h A` (m).
    pub mean_thickness: f64,
    pub mean_concentration: f64,
    pub mean_volume_per_area: f64,
}

/// All measures of `g` with the deformation threshold `threshold` (1/s), 8-connected features.
pub fn measures(g: &FieldGrid, threshold: f64) -> Measures {
    let feats = features(g, threshold, Connectivity::Eight);
    let n = g.ice().count();
    let nf = n.max(1) as f64;
    let lens: Vec<f64> = feats.iter().map(|f| f.length).collect();
    let total: f64 = lens.iter().sum();
    let hot: usize = feats.iter().map(|f| f.cells.len()).sum();
    let speeds = g.ice().map(|r| r.u.hypot(r.v));
    let (mut sum_s, mut max_s) = (0.0, 0.0f64);
    for s in speeds {
        sum_s += s;
        max_s = max_s.max(s);
    }
    let (mut sh, mut sa, mut sha) = (0.0, 0.0, 0.0);
    for r in g.ice() {
        let h = r.h.unwrap_or(0.0);
        let a = r.a.unwrap_or(1.0);
        sh += h;
        sa += a;
        sha += h * a;
    }
    Measures {
        ice_cells: n,
        top10_shear_share: top_shear_share(g, 0.1),
        threshold,
        features: feats.len(),
        mean_feature_length: if feats.is_empty() {
            0.0
        } else {
            total / feats.len() as f64
        },
        max_feature_length: lens.iter().fold(0.0, |m: f64, &l| m.max(l)),
        total_feature_length: total,
        deforming_share: hot as f64 / nf,
        mean_speed: sum_s / nf,
        max_speed: max_s,
        mean_thickness: sh / nf,
        mean_concentration: sa / nf,
        mean_volume_per_area: sha / nf,
    }
}

/// Reads a `fields_t...s.csv` (header with the columns `x, y, u, v, h, A, div, shear` in any
/// order; empty `h`, `A` where there is no ice). Errors name the file, the line and the column.
pub fn read_fields_csv(path: &Path) -> Result<FieldGrid, LkfError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| LkfError::Io {
        file: file.clone(),
        source,
    })?;
    parse_fields_csv(&text, &file)
}

/// [`read_fields_csv`] on text (`file` names it in errors).
pub fn parse_fields_csv(text: &str, file: &str) -> Result<FieldGrid, LkfError> {
    const COLS: [&str; 8] = ["x", "y", "u", "v", "h", "A", "div", "shear"];
    let row_err = |line: usize, message: String| LkfError::Row {
        file: file.to_string(),
        line,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let (hl, header) = lines.next().ok_or_else(|| {
        row_err(
            1,
            "empty file; expected a header x,y,u,v,h,A,div,shear".into(),
        )
    })?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let pos: HashMap<&str, usize> = names.iter().enumerate().map(|(k, n)| (*n, k)).collect();
    let mut col = [0usize; 8];
    for (k, c) in COLS.iter().enumerate() {
        col[k] = *pos.get(c).ok_or_else(|| {
            row_err(
                hl + 1,
                format!("header {header:?} has no column {c:?}; needed: x,y,u,v,h,A,div,shear"),
            )
        })?;
    }
    let mut rows = Vec::new();
    for (ln, line) in lines {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() != names.len() {
            return Err(row_err(
                ln + 1,
                format!("{} fields; the header has {}", f.len(), names.len()),
            ));
        }
        let mut v = [None; 8];
        // a cell without points (the gridded fields write every value empty): no ice
        let empty = (2..8).all(|k| f[col[k]].is_empty());
        for (k, c) in COLS.iter().enumerate() {
            let s = f[col[k]];
            if s.is_empty() && (*c == "h" || *c == "A" || (empty && k >= 2)) {
                continue;
            }
            let x: f64 = s
                .parse()
                .map_err(|_| row_err(ln + 1, format!("column {c}: {s:?} is not a number")))?;
            if !x.is_finite() {
                return Err(row_err(ln + 1, format!("column {c} = {s}: must be finite")));
            }
            v[k] = Some(x);
        }
        if v[4].is_some() != v[5].is_some() {
            return Err(row_err(
                ln + 1,
                "h and A must both be given (ice) or both be empty (no ice)".into(),
            ));
        }
        rows.push(FieldRow {
            x: v[0].unwrap_or_default(),
            y: v[1].unwrap_or_default(),
            u: v[2].unwrap_or_default(),
            v: v[3].unwrap_or_default(),
            h: v[4],
            a: v[5],
            div: v[6].unwrap_or_default(),
            shear: v[7].unwrap_or_default(),
        });
    }
    FieldGrid::new(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cell_without_points_is_no_ice() {
        let t = "x,y,u,v,h,A,div,shear\n2000,2000,0.1,0,0.3,1,0,1e-6\n6000,2000,,,,,,\n";
        let g = parse_fields_csv(t, "f.csv").unwrap();
        assert_eq!((g.rows.len(), g.ice().count()), (2, 1));
        // a row with some values missing is still an error
        let t = "x,y,u,v,h,A,div,shear\n2000,2000,,0,0.3,1,0,1e-6\n";
        let e = parse_fields_csv(t, "f.csv").unwrap_err().to_string();
        assert!(e.contains("column u"), "{e}");
    }

    /// An n x n grid of 4 km cells, `f(i, j)` giving (div, shear), all ice.
    fn grid(n: usize, f: impl Fn(usize, usize) -> (f64, f64)) -> FieldGrid {
        let dx = 4000.0;
        let mut rows = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let (div, shear) = f(i, j);
                rows.push(FieldRow {
                    x: (i as f64 + 0.5) * dx,
                    y: (j as f64 + 0.5) * dx,
                    u: 0.1,
                    v: if i == 3 && j == 4 { -0.3 } else { 0.0 },
                    h: Some(0.3),
                    a: Some(1.0),
                    div,
                    shear,
                });
            }
        }
        FieldGrid::new(rows).unwrap()
    }

    const HOT: f64 = 10.0 * DEFORMATION_THRESHOLD;

    #[test]
    fn uniform_shear_shares_a_tenth() {
        let g = grid(10, |_, _| (0.0, 3e-7));
        assert!((top_shear_share(&g, 0.1).unwrap() - 0.1).abs() < 1e-14);
        // all of it in one row of ten cells out of 100
        let g = grid(10, |_, j| (0.0, if j == 7 { 1e-6 } else { 0.0 }));
        assert_eq!(top_shear_share(&g, 0.1), Some(1.0));
        // no shear: undefined
        assert_eq!(top_shear_share(&grid(4, |_, _| (0.0, 0.0)), 0.1), None);
    }

    #[test]
    fn lines_of_cells_have_their_lengths() {
        let dx = 4000.0;
        // a straight row of 12 cells, a diagonal of 7, a single cell, on a 20 x 20 grid
        let g = grid(20, |i, j| {
            let hot = (j == 15 && (3..15).contains(&i))
                || (i == j + 8 && (8..15).contains(&i))
                || (i, j) == (18, 18);
            (0.0, if hot { HOT } else { 0.0 })
        });
        let f = features(&g, DEFORMATION_THRESHOLD, Connectivity::Eight);
        assert_eq!(f.len(), 3, "{f:?}");
        let mut lens: Vec<f64> = f.iter().map(|f| f.length).collect();
        lens.sort_by(f64::total_cmp);
        assert!((lens[0] - dx).abs() < 1e-9);
        assert!((lens[1] - 7.0 * 2f64.sqrt() * dx).abs() < 1e-6, "{lens:?}");
        assert!((lens[2] - 12.0 * dx).abs() < 1e-9);
        // with 4-connectivity the diagonal falls apart into its 7 cells
        assert_eq!(
            features(&g, DEFORMATION_THRESHOLD, Connectivity::Four).len(),
            1 + 7 + 1
        );
        // divergence counts as deformation too; exactly the threshold does not
        let g = grid(5, |i, _| (if i == 2 { -HOT } else { 0.0 }, 0.0));
        let f = features(&g, DEFORMATION_THRESHOLD, Connectivity::Eight);
        assert_eq!(f.len(), 1);
        assert!((f[0].length - 5.0 * dx).abs() < 1e-9);
        let g = grid(5, |_, _| (0.0, DEFORMATION_THRESHOLD));
        assert!(features(&g, DEFORMATION_THRESHOLD, Connectivity::Eight).is_empty());
        // an L: its extent is the hypotenuse of its arms plus a cell along it
        let g = grid(10, |i, j| {
            (
                0.0,
                if (i == 1 && j < 6) || (j == 0 && i < 5) {
                    HOT
                } else {
                    0.0
                },
            )
        });
        let f = features(&g, DEFORMATION_THRESHOLD, Connectivity::Eight);
        assert_eq!(f.len(), 1);
        let (ex, ey) = (3.0 * dx, 5.0 * dx);
        let d = ex.hypot(ey);
        assert!((f[0].length - (d + dx * (ex + ey) / d)).abs() < 1e-6);
    }

    #[test]
    fn measures_of_a_field_and_its_csv() {
        let g = grid(10, |i, _| (0.0, if i == 5 { HOT } else { 1e-8 }));
        let m = measures(&g, DEFORMATION_THRESHOLD);
        assert_eq!((m.ice_cells, m.features), (100, 1));
        assert!((m.max_feature_length - 40_000.0).abs() < 1e-9);
        assert!((m.deforming_share - 0.1).abs() < 1e-15);
        assert!((m.max_speed - 0.1f64.hypot(0.3)).abs() < 1e-15);
        assert!((m.mean_speed - (99.0 * 0.1 + 0.1f64.hypot(0.3)) / 100.0).abs() < 1e-15);
        assert!(
            (m.mean_thickness - 0.3).abs() < 1e-15 && (m.mean_volume_per_area - 0.3).abs() < 1e-15
        );
        // the CSV round trip, with a cell without ice (excluded) and columns in another order
        let text = "shear,x,y,u,v,h,A,div\n\
                    1e-5,2000,2000,0.1,0,0.3,1,0\n\
                    1e-5,6000,2000,0.1,0,,,0\n\
                    2e-5,2000,6000,0.2,0,0.31,0.9,1e-6\n";
        let g = parse_fields_csv(text, "f.csv").unwrap();
        assert_eq!((g.nx, g.ny, g.dx, g.dy), (2, 2, 4000.0, 4000.0));
        assert!(g.at(1, 1).is_none() && g.at(1, 0).unwrap().h.is_none());
        let m = measures(&g, DEFORMATION_THRESHOLD);
        assert_eq!(m.ice_cells, 2);
        assert!((m.mean_concentration - 0.95).abs() < 1e-15);
        for (bad, what) in [
            ("x,y,u,v,h,div,shear\n1,1,0,0,1,0,0\n", "no column \"A\""),
            ("x,y,u,v,h,A,div,shear\n1,1,0,0,1,,0,0\n", "line 2: h and A"),
            (
                "x,y,u,v,h,A,div,shear\n1,1,0,zero,1,1,0,0\n",
                "line 2: column v",
            ),
            ("x,y,u,v,h,A,div,shear\n1,1,0,0,1,1,0\n", "line 2: 7 fields"),
            (
                "x,y,u,v,h,A,div,shear\n1,1,0,0,1,1,0,0\n1,1,0,0,1,1,0,0\n",
                "two rows",
            ),
            (
                "x,y,u,v,h,A,div,shear\n0,0,0,0,1,1,0,0\n2,0,0,0,1,1,0,0\n3.5,0,0,0,1,1,0,0\n",
                "off the lattice",
            ),
        ] {
            let e = parse_fields_csv(bad, "f.csv").unwrap_err().to_string();
            assert!(e.contains(what), "{bad}: {e}");
        }
    }
}
