//! Gridded fields of a model state: one value per grid cell, from the nodal velocities and the
//! points in the cell. The gridded CSV (`fields_t...s.csv`), the netCDF `fields.nc` and the VTK
//! image data (`fields_t...s.vti`) all write what [`GriddedFields::of_model`] computes.
//!
//! Per cell `(i, j)` of side `dx`, centre `(x0 + (i + 1/2) dx, y0 + (j + 1/2) dx)`:
//! - `u, v` (m/s): the bilinear nodal velocity field at the centre, the mean of the four corner
//!   nodes' velocities;
//! - `div = du/dx + dv/dy`, `shear = sqrt((du/dx - dv/dy)^2 + (du/dy + dv/dx)^2)` (1/s): the
//!   gradient of the bilinear field at the centre, `du/dx = (u_10 + u_11 - u_00 - u_01) / (2 dx)`
//!   etc., exact for a linear velocity field;
//! - `A` (1), `sxx, syy, sxy` (Pa): means of the points in the cell weighted by their areas
//!   `a_p` (m2), so `A` is the cell's ice area over its points' area;
//! - `h` (m): the mean of the points' thicknesses weighted by their ice areas `A_p a_p`, so that
//!   `h A` is the cell's ice volume over its points' area (`sum h_p A_p a_p / sum a_p`);
//! - open-water fraction (1): the open-water area of the points' leads (`sum <u_n> l_p`, as in
//!   `leads.csv`, [`super::leads`]) over the points' area.
//!
//! A cell without a point has no ice: every field is undefined there (NaN here; an empty CSV
//! field, a netCDF `_FillValue`, a hidden VTK cell). The nodal velocities are the model's grid
//! velocities `v^{n+1}` of its last step where the grid holds them at every corner of every ice
//! cell; otherwise (the initial state, a restored one) the mass-weighted bilinear map of the
//! points' velocities to the nodes ([`NodeVelocity::of_points`]).

use super::grid::{Grid, Node};
use super::leads::lead_length_in_square;
use super::particles::Particles;
use super::solver::Mpm;
use crate::output::{fmt_f64, write_atomic, write_csv};
use std::fmt::Write as _;
use std::path::Path;

/// Velocities (m/s) of the grid nodes `(i, j)`, `0 <= i <= nx`, `0 <= j <= ny`, where known.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeVelocity {
    nx: usize,
    ny: usize,
    v: Vec<Option<[f64; 2]>>,
}

impl NodeVelocity {
    /// From a function of the node indices.
    pub fn from_fn(grid: &Grid, f: impl Fn(usize, usize) -> Option<[f64; 2]>) -> Self {
        let (nx, ny) = (grid.nx, grid.ny);
        let mut v = Vec::with_capacity((nx + 1) * (ny + 1));
        for j in 0..=ny {
            for i in 0..=nx {
                v.push(f(i, j));
            }
        }
        NodeVelocity { nx, ny, v }
    }

    /// The solved grid of a step: `(px, py)` of the nodes with mass (after the momentum solve they
    /// hold `v^{n+1}`, [`Node`]).
    pub fn of_nodes(grid: &Grid, nodes: &[Node]) -> Self {
        Self::from_fn(grid, |i, j| {
            let nd = nodes[grid.index(i as i32, j as i32)];
            (nd.m > 0.0).then_some([nd.px, nd.py])
        })
    }

    /// The mass-weighted bilinear map of the points' velocities:
    /// `v_i = sum_p N_i(x_p) m_p v_p / sum_p N_i(x_p) m_p`.
    pub fn of_points(grid: &Grid, p: &Particles) -> Self {
        let (nx, ny) = (grid.nx, grid.ny);
        let w = nx + 1;
        let mut acc = vec![[0.0f64; 3]; w * (ny + 1)];
        for k in 0..p.len() {
            let (i, j, fx, fy) = locate(grid, p.x[k], p.y[k]);
            let m = p.mass[k];
            for (di, dj, n) in [
                (0, 0, (1.0 - fx) * (1.0 - fy)),
                (1, 0, fx * (1.0 - fy)),
                (0, 1, (1.0 - fx) * fy),
                (1, 1, fx * fy),
            ] {
                let a = &mut acc[(j + dj) * w + i + di];
                a[0] += n * m;
                a[1] += n * m * p.vx[k];
                a[2] += n * m * p.vy[k];
            }
        }
        NodeVelocity {
            nx,
            ny,
            v: acc
                .iter()
                .map(|a| (a[0] > 0.0).then(|| [a[1] / a[0], a[2] / a[0]]))
                .collect(),
        }
    }

    fn at(&self, i: usize, j: usize) -> Option<[f64; 2]> {
        self.v[j * (self.nx + 1) + i]
    }
}

/// The cell `(i, j)` of a point and its local coordinates `(fx, fy)` in [0, 1] (a point on the
/// grid's far edge belongs to the last cell).
fn locate(grid: &Grid, x: f64, y: f64) -> (usize, usize, f64, f64) {
    let u = ((x - grid.x0) / grid.dx).clamp(0.0, grid.nx as f64);
    let w = ((y - grid.y0) / grid.dx).clamp(0.0, grid.ny as f64);
    let i = (u.floor() as usize).min(grid.nx - 1);
    let j = (w.floor() as usize).min(grid.ny - 1);
    (i, j, u - i as f64, w - j as f64)
}

/// One value per cell of the grid, row-major from the lower-left cell (`j * nx + i`); NaN where a
/// value is undefined (no ice).
#[derive(Clone, Debug, PartialEq)]
pub struct GriddedFields {
    pub x0: f64,
    pub y0: f64,
    pub dx: f64,
    pub nx: usize,
    pub ny: usize,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub h: Vec<f64>,
    pub a: Vec<f64>,
    pub div: Vec<f64>,
    pub shear: Vec<f64>,
    pub sxx: Vec<f64>,
    pub syy: Vec<f64>,
    pub sxy: Vec<f64>,
    pub open_water: Vec<f64>,
}

/// A gridded field: its name in the files, units, CF `long_name` and `standard_name` (empty if CF
/// has none).
pub struct FieldInfo {
    pub name: &'static str,
    pub units: &'static str,
    pub long_name: &'static str,
    pub standard_name: &'static str,
}

/// The gridded fields, in the order of [`GriddedFields::columns`].
pub const FIELDS: [FieldInfo; 10] = [
    FieldInfo {
        name: "u",
        units: "m s-1",
        long_name: "sea ice x velocity (bilinear nodal field at the cell centre)",
        standard_name: "sea_ice_x_velocity",
    },
    FieldInfo {
        name: "v",
        units: "m s-1",
        long_name: "sea ice y velocity (bilinear nodal field at the cell centre)",
        standard_name: "sea_ice_y_velocity",
    },
    FieldInfo {
        name: "h",
        units: "m",
        long_name: "sea ice thickness (ice-area-weighted mean of the points in the cell)",
        standard_name: "sea_ice_thickness",
    },
    FieldInfo {
        name: "A",
        units: "1",
        long_name: "sea ice concentration (area-weighted mean of the points in the cell)",
        standard_name: "sea_ice_area_fraction",
    },
    FieldInfo {
        name: "div",
        units: "s-1",
        long_name: "divergence of the sea ice velocity du/dx + dv/dy",
        standard_name: "divergence_of_sea_ice_velocity",
    },
    FieldInfo {
        name: "shear",
        units: "s-1",
        long_name: "maximum shear rate sqrt((du/dx - dv/dy)^2 + (du/dy + dv/dx)^2)",
        standard_name: "maximum_shear_of_sea_ice_velocity",
    },
    FieldInfo {
        name: "sxx",
        units: "Pa",
        long_name: "sea ice stress xx (area-weighted mean of the points in the cell)",
        standard_name: "",
    },
    FieldInfo {
        name: "syy",
        units: "Pa",
        long_name: "sea ice stress yy (area-weighted mean of the points in the cell)",
        standard_name: "",
    },
    FieldInfo {
        name: "sxy",
        units: "Pa",
        long_name: "sea ice stress xy (area-weighted mean of the points in the cell)",
        standard_name: "",
    },
    FieldInfo {
        name: "open_water_fraction",
        units: "1",
        long_name: "open-water area of the leads over the ice area of the cell",
        standard_name: "",
    },
];

/// Columns of the gridded CSV.
pub const CSV_HEADER: [&str; 8] = ["x", "y", "u", "v", "h", "A", "div", "shear"];

impl GriddedFields {
    /// The fields of `p` with nodal velocities `vel` on `grid`.
    pub fn compute(grid: &Grid, vel: &NodeVelocity, p: &Particles) -> Self {
        let (nx, ny) = (grid.nx, grid.ny);
        let n = nx * ny;
        // per cell: area, ice-area-weighted h, area-weighted A, sxx, syy, sxy, open-water area,
        // ice area
        let mut acc = vec![[0.0f64; 8]; n];
        for k in 0..p.len() {
            let (i, j, _, _) = locate(grid, p.x[k], p.y[k]);
            let a = p.area[k];
            let s = p.stress[k];
            let d = a.max(0.0).sqrt();
            let ow: f64 = p.cracks[k][..p.n_cracks[k] as usize]
                .iter()
                .map(|c| c.un.max(0.0) * lead_length_in_square(d, c.angle))
                .sum();
            let c = &mut acc[j * nx + i];
            let ice = a * p.conc[k];
            c[0] += a;
            c[1] += ice * p.thick[k];
            c[2] += ice;
            c[3] += a * s.xx;
            c[4] += a * s.yy;
            c[5] += a * s.xy;
            c[6] += ow;
            c[7] += ice;
        }
        let nan = || vec![f64::NAN; n];
        let mut f = GriddedFields {
            x0: grid.x0,
            y0: grid.y0,
            dx: grid.dx,
            nx,
            ny,
            u: nan(),
            v: nan(),
            h: nan(),
            a: nan(),
            div: nan(),
            shear: nan(),
            sxx: nan(),
            syy: nan(),
            sxy: nan(),
            open_water: nan(),
        };
        let inv2dx = 0.5 / grid.dx;
        for j in 0..ny {
            for i in 0..nx {
                let c = j * nx + i;
                let a = acc[c];
                if !(a[0] > 0.0) {
                    continue;
                }
                f.h[c] = if a[7] > 0.0 { a[1] / a[7] } else { f64::NAN };
                f.a[c] = a[2] / a[0];
                f.sxx[c] = a[3] / a[0];
                f.syy[c] = a[4] / a[0];
                f.sxy[c] = a[5] / a[0];
                f.open_water[c] = a[6] / a[0];
                let corners = (
                    vel.at(i, j),
                    vel.at(i + 1, j),
                    vel.at(i, j + 1),
                    vel.at(i + 1, j + 1),
                );
                if let (Some(v00), Some(v10), Some(v01), Some(v11)) = corners {
                    f.u[c] = 0.25 * (v00[0] + v10[0] + v01[0] + v11[0]);
                    f.v[c] = 0.25 * (v00[1] + v10[1] + v01[1] + v11[1]);
                    let dudx = (v10[0] + v11[0] - v00[0] - v01[0]) * inv2dx;
                    let dvdx = (v10[1] + v11[1] - v00[1] - v01[1]) * inv2dx;
                    let dudy = (v01[0] + v11[0] - v00[0] - v10[0]) * inv2dx;
                    let dvdy = (v01[1] + v11[1] - v00[1] - v10[1]) * inv2dx;
                    f.div[c] = dudx + dvdy;
                    f.shear[c] = (dudx - dvdy).hypot(dudy + dvdx);
                }
            }
        }
        f
    }

    /// The fields of a model: with its grid velocities if its last step left them at every corner
    /// of every ice cell, else with the points' velocities mapped to the nodes.
    pub fn of_model(m: &Mpm) -> Self {
        if m.counters.steps > 0 {
            Self::of_nodes(m.grid(), m.nodes(), m.particles())
        } else {
            Self::of_points(m.grid(), m.particles())
        }
    }

    /// The fields of points `p` with the grid velocities of `nodes` after a step of theirs (the
    /// points alone where those are not finite), as [`GriddedFields::of_model`].
    pub fn of_nodes(grid: &Grid, nodes: &[Node], p: &Particles) -> Self {
        let nv = NodeVelocity::of_nodes(grid, nodes);
        let f = Self::compute(grid, &nv, p);
        if (0..f.u.len()).all(|c| f.h[c].is_nan() || f.u[c].is_finite()) {
            return f;
        }
        Self::of_points(grid, p)
    }

    /// The fields of points alone (the initial state, a last good state).
    pub fn of_points(grid: &Grid, p: &Particles) -> Self {
        Self::compute(grid, &NodeVelocity::of_points(grid, p), p)
    }

    /// Centre of cell column `i` (m).
    pub fn x(&self, i: usize) -> f64 {
        self.x0 + (i as f64 + 0.5) * self.dx
    }
    /// Centre of cell row `j` (m).
    pub fn y(&self, j: usize) -> f64 {
        self.y0 + (j as f64 + 0.5) * self.dx
    }

    /// The fields in the order of [`FIELDS`].
    pub fn columns(&self) -> [&[f64]; 10] {
        [
            &self.u,
            &self.v,
            &self.h,
            &self.a,
            &self.div,
            &self.shear,
            &self.sxx,
            &self.syy,
            &self.sxy,
            &self.open_water,
        ]
    }

    /// Writes `fields_t...s.csv`: one row per cell centre, row by row from the bottom, columns
    /// [`CSV_HEADER`]; undefined values are empty fields.
    pub fn write_csv(&self, path: &Path) -> std::io::Result<()> {
        let rows = (0..self.ny).flat_map(|j| {
            (0..self.nx).map(move |i| {
                let c = j * self.nx + i;
                vec![
                    self.x(i),
                    self.y(j),
                    self.u[c],
                    self.v[c],
                    self.h[c],
                    self.a[c],
                    self.div[c],
                    self.shear[c],
                ]
            })
        });
        write_csv(path, &CSV_HEADER, rows)
    }

    /// Writes the fields as VTK XML image data (`.vti`, ParaView): cell data on the grid's cells,
    /// the velocity also as a vector; cells without ice hold 0, have `ice` = 0 (1 elsewhere:
    /// ParaView's Threshold on `ice` shows the ice alone) and are flagged hidden
    /// (`vtkGhostType` = 32, HIDDENCELL); the time (s) is the field `TimeValue`.
    pub fn write_vti(&self, path: &Path, time: f64) -> std::io::Result<()> {
        let (nx, ny) = (self.nx, self.ny);
        let mut s = String::with_capacity(nx * ny * 12 * 24 + 1024);
        let _ = writeln!(
            s,
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\">\n  <ImageData WholeExtent=\"0 {nx} 0 {ny} 0 0\" Origin=\"{} {} 0\" Spacing=\"{} {} 1\">",
            fmt_f64(self.x0),
            fmt_f64(self.y0),
            fmt_f64(self.dx),
            fmt_f64(self.dx)
        );
        super::paraview::time_value(&mut s, time);
        let _ = writeln!(
            s,
            "    <Piece Extent=\"0 {nx} 0 {ny} 0 0\">\n      <CellData Scalars=\"h\" Vectors=\"velocity\">"
        );
        let val = |v: f64| {
            if v.is_finite() {
                fmt_f64(v)
            } else {
                "0".into()
            }
        };
        let _ = writeln!(
            s,
            "        <DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">"
        );
        for c in 0..nx * ny {
            let _ = writeln!(s, "{} {} 0", val(self.u[c]), val(self.v[c]));
        }
        let _ = writeln!(s, "        </DataArray>");
        for (info, col) in FIELDS.iter().zip(self.columns()) {
            let _ = writeln!(
                s,
                "        <DataArray type=\"Float64\" Name=\"{}\" format=\"ascii\">",
                info.name
            );
            for row in col.chunks(nx) {
                let line: Vec<String> = row.iter().map(|&v| val(v)).collect();
                let _ = writeln!(s, "{}", line.join(" "));
            }
            let _ = writeln!(s, "        </DataArray>");
        }
        // `ice` (1 with ice, 0 without: ParaView's Threshold on it shows the ice alone), and the
        // cells without ice flagged hidden for the readers that blank cells
        for (name, ty, no, yes) in [
            ("ice", "UInt8", "0", "1"),
            ("vtkGhostType", "UInt8", "32", "0"),
        ] {
            let _ = writeln!(
                s,
                "        <DataArray type=\"{ty}\" Name=\"{name}\" format=\"ascii\">"
            );
            for row in self.h.chunks(nx) {
                let line: Vec<&str> = row
                    .iter()
                    .map(|v| if v.is_nan() { no } else { yes })
                    .collect();
                let _ = writeln!(s, "{}", line.join(" "));
            }
            if name == "ice" {
                let _ = writeln!(s, "        </DataArray>");
            }
        }
        let _ = writeln!(
            s,
            "        </DataArray>\n      </CellData>\n    </Piece>\n  </ImageData>\n</VTKFile>"
        );
        write_atomic(path, s.as_bytes())
    }
}

/// Maps of the gridded fields of a snapshot (`tag`, simulated time `time` in s) in `dir`:
/// `shear_TAG.svg` (the maximum shear rate on a log colour scale, the figure of the LKF papers),
/// `thickness_TAG.svg` and `concentration_TAG.svg` (each also as `.png`), filled on the cells with
/// the `shores` drawn; cells without ice are left blank.
pub fn write_field_figures(
    dir: &Path,
    tag: &str,
    f: &GriddedFields,
    time: f64,
    shores: &[crate::plot::Shore],
) -> std::io::Result<()> {
    use crate::plot::{CellField, FieldMap, Scale};
    let days = time / 86400.0;
    // (file stem, label, values, colour scale)
    let maps: [(&str, &str, &[f64], Scale); 3] = [
        ("shear", "shear rate (1/s)", &f.shear, Scale::Log),
        ("thickness", "thickness h (m)", &f.h, Scale::Linear),
        ("concentration", "concentration A (1)", &f.a, Scale::Linear),
    ];
    for (name, label, vals, scale) in maps {
        let mut m = FieldMap::new(format!("{label} at t = {days:.3} d"));
        m.value_label = label.into();
        m.scale = scale;
        m.shores = shores.to_vec();
        let mut c = CellField::new(f.x0, f.y0, f.dx, f.nx, f.ny);
        for (k, v) in vals.iter().enumerate() {
            // the log scale leaves out cells without shear; NaN: no ice
            if v.is_finite() && (scale != Scale::Log || *v > 0.0) {
                c.values[k] = *v;
            }
        }
        if c.extent().is_none() {
            m.notes.push("no value (no ice, or no shear)".into());
            m.view = Some((
                f.x0,
                f.x0 + f.nx as f64 * f.dx,
                f.y0,
                f.y0 + f.ny as f64 * f.dx,
            ));
        } else {
            m.field = Some(c);
        }
        m.save(&dir.join(format!("{name}_{tag}.svg")))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpm::grid::{Boundary, Sides};
    use crate::mpm::particles::NewPoint;

    fn grid() -> Grid {
        let open = Boundary::Open;
        Grid {
            x0: -1000.0,
            y0: 500.0,
            dx: 250.0,
            nx: 6,
            ny: 4,
            sides: Sides {
                left: open,
                right: open,
                bottom: open,
                top: open,
            },
        }
    }

    fn points(g: &Grid, skip: (usize, usize)) -> Particles {
        let mut p = Particles::default();
        for j in 0..2 * g.ny {
            for i in 0..2 * g.nx {
                if (i / 2, j / 2) == skip {
                    continue;
                }
                p.push(NewPoint {
                    x: g.x0 + (i as f64 + 0.5) * 0.5 * g.dx,
                    y: g.y0 + (j as f64 + 0.5) * 0.5 * g.dx,
                    area: 0.25 * g.dx * g.dx * (1.0 + 0.1 * i as f64),
                    thick: 1.0 + 0.01 * (i + 3 * j) as f64,
                    compactness: 0.9,
                    density: 900.0,
                    mat: 0,
                });
            }
        }
        p
    }

    /// A linear velocity field `v = v0 + G x` has, in every cell, `div = G_xx + G_yy` and
    /// `shear = sqrt((G_xx - G_yy)^2 + (G_xy + G_yx)^2)` exactly (to round-off), and the centre's
    /// velocity; a rigid rotation has no divergence and no shear.
    #[test]
    fn linear_velocity_fields_give_exact_divergence_and_shear() {
        let g = grid();
        let p = points(&g, (99, 99));
        for (gr, v0) in [
            ([[1e-6, 3e-7], [-2e-7, -4e-7]], [0.1, -0.05]),
            ([[0.0, -2e-6], [2e-6, 0.0]], [0.0, 0.0]),
            ([[5e-6, 0.0], [0.0, 5e-6]], [0.3, 0.3]),
        ] {
            let lin = |x: f64, y: f64| {
                [
                    v0[0] + gr[0][0] * x + gr[0][1] * y,
                    v0[1] + gr[1][0] * x + gr[1][1] * y,
                ]
            };
            let nv = NodeVelocity::from_fn(&g, |i, j| {
                Some(lin(g.x0 + i as f64 * g.dx, g.y0 + j as f64 * g.dx))
            });
            let f = GriddedFields::compute(&g, &nv, &p);
            let div = gr[0][0] + gr[1][1];
            let shear = (gr[0][0] - gr[1][1]).hypot(gr[0][1] + gr[1][0]);
            for j in 0..g.ny {
                for i in 0..g.nx {
                    let c = j * g.nx + i;
                    let tol = 1e-12 * 1e-5;
                    assert!((f.div[c] - div).abs() < tol, "{} vs {div}", f.div[c]);
                    assert!(
                        (f.shear[c] - shear).abs() < tol,
                        "{} vs {shear}",
                        f.shear[c]
                    );
                    let vc = lin(f.x(i), f.y(j));
                    assert!((f.u[c] - vc[0]).abs() < 1e-14 && (f.v[c] - vc[1]).abs() < 1e-14);
                }
            }
        }
    }

    #[test]
    fn cell_means_are_ice_area_weighted_and_empty_cells_are_undefined() {
        let g = grid();
        let mut p = points(&g, (2, 1));
        // one crack in the first point of cell (0, 0): normal along x, opening 3 m
        p.n_cracks[0] = 1;
        p.cracks[0][0].un = 3.0;
        p.stress[0].xx = -1000.0;
        // concentrations that differ from point to point
        for k in 0..p.len() {
            p.conc[k] = 0.5 + 0.1 * (k % 5) as f64;
        }
        let f = GriddedFields::of_points(&g, &p);
        let empty = g.nx + 2;
        assert!(f.h[empty].is_nan() && f.a[empty].is_nan() && f.u[empty].is_nan());
        assert!(f.div[empty].is_nan() && f.shear[empty].is_nan());
        // cell (0, 0): points i = 0, 1 and j = 0, 1
        let pts: Vec<usize> = (0..p.len())
            .filter(|&k| p.x[k] < g.x0 + g.dx && p.y[k] < g.y0 + g.dx)
            .collect();
        assert_eq!(pts.len(), 4);
        let area: f64 = pts.iter().map(|&k| p.area[k]).sum();
        let ice: f64 = pts.iter().map(|&k| p.area[k] * p.conc[k]).sum();
        let vol: f64 = pts
            .iter()
            .map(|&k| p.area[k] * p.conc[k] * p.thick[k])
            .sum();
        // h weighted by the ice areas, A by the areas: h A is the ice volume over the area
        assert!((f.h[0] - vol / ice).abs() < 1e-15 * f.h[0] && f.h[0] != p.thick[0]);
        assert!((f.a[0] - ice / area).abs() < 1e-15);
        assert!((f.h[0] * f.a[0] - vol / area).abs() < 1e-14 * f.h[0]);
        let plain: f64 = pts.iter().map(|&k| p.area[k] * p.thick[k]).sum::<f64>() / area;
        assert!(
            (f.h[0] - plain).abs() > 1e-6 * plain,
            "the weighting matters here"
        );
        assert!((f.sxx[0] + 1000.0 * p.area[0] / area).abs() < 1e-9);
        let ow = 3.0 * p.area[0].sqrt() / area;
        assert!(
            (f.open_water[0] - ow).abs() < 1e-15,
            "{} {ow}",
            f.open_water[0]
        );
        assert_eq!(f.open_water[1], 0.0);
        // points at rest: zero velocity, divergence and shear where there is ice
        assert_eq!(f.div[1], 0.0);
        assert_eq!(f.shear[1], 0.0);
    }

    #[test]
    fn the_points_velocity_map_is_exact_for_a_uniform_velocity() {
        let g = grid();
        let mut p = points(&g, (99, 99));
        for k in 0..p.len() {
            p.vx[k] = 0.25;
            p.vy[k] = -0.125;
        }
        let f = GriddedFields::of_points(&g, &p);
        for c in 0..f.u.len() {
            assert!((f.u[c] - 0.25).abs() < 1e-15 && (f.v[c] + 0.125).abs() < 1e-15);
            assert!(f.div[c].abs() < 1e-15 && f.shear[c].abs() < 1e-15);
        }
    }

    #[test]
    fn csv_and_vti_hold_the_fields() {
        let g = grid();
        let p = points(&g, (1, 0));
        let f = GriddedFields::of_points(&g, &p);
        let dir = std::env::temp_dir().join(format!("seaice-fields-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        f.write_csv(&dir.join("f.csv")).unwrap();
        let text = std::fs::read_to_string(dir.join("f.csv")).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "x,y,u,v,h,A,div,shear");
        assert_eq!(lines.len(), 1 + g.nx * g.ny);
        assert_eq!(lines[2], "-625,625,,,,,,");
        assert!(lines[1].starts_with("-875,625,0,0,"));
        f.write_vti(&dir.join("f.vti"), 60.0).unwrap();
        let x = std::fs::read_to_string(dir.join("f.vti")).unwrap();
        assert!(
            x.contains("WholeExtent=\"0 6 0 4 0 0\" Origin=\"-1000 500 0\" Spacing=\"250 250 1\"")
        );
        assert!(x.contains("Name=\"vtkGhostType\""));
        assert!(!x.contains("NaN") && !x.contains("nan"));
        write_field_figures(&dir, "t1s", &f, 1.0, &[]).unwrap();
        for n in ["thickness", "concentration"] {
            let svg = std::fs::read_to_string(dir.join(format!("{n}_t1s.svg"))).unwrap();
            assert!(svg.starts_with("<svg") && !svg.contains("no value"), "{n}");
            assert!(dir.join(format!("{n}_t1s.png")).exists(), "{n}");
        }
        // points at rest: no shear to draw on a log scale
        let svg = std::fs::read_to_string(dir.join("shear_t1s.svg")).unwrap();
        assert!(svg.contains("no value"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
