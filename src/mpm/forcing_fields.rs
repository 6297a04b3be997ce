//! Wind and ocean currents as fields of space and time, from files (`[forcing.wind] file = ...`,
//! `[forcing.water] file = ...`: [`GridFile`], bilinear in space, linear in time) or analytic
//! (`[forcing.wind] field = ...`, `[forcing.water] current = { type = ... }`: [`VectorField`],
//! e.g. the Mehlmann et al. 2021 box test's moving cyclone and ocean gyre), turned into the
//! per-node forcing of the momentum solve ([`NodeData`]).
//!
//! The wind stress of node `i` at time `t` is seed eqs 2-3 at the node's position,
//! `t_a = c_a rho_a |v_a| R_a v_a` with `v_a = v_a(x_i, y_i, t)` from the field; the ocean current
//! `v_w(x_i, y_i, t)` replaces the uniform one in the drag, and with `relative_to_current` the
//! Coriolis term of the node becomes `-m f k x (v - v_w)` (the sea-surface tilt of a geostrophic
//! current, neXtSIM-DG's form). The run evaluates both at each step's midpoint `t^n + dt/2`;
//! ghost nodes, one cell outside the domain, take the value at the nearest point of the domain
//! (which a file must cover).

use super::forcing::Forcing;
use super::grid::Grid;
use super::node_data::NodeData;
use crate::field::VectorField;
use crate::io::grid_file::{FileError, GridFile};

/// A velocity field (m/s) of space and time: from a file or analytic.
#[derive(Clone, Debug)]
pub enum VelocitySource {
    /// Variables `[u, v]` (m/s) of a file.
    File(GridFile),
    /// An analytic field.
    Field(VectorField),
}

impl VelocitySource {
    /// The velocity (m/s) at `(x, y)` (m) and time `t` (s).
    #[inline]
    pub fn sample(&self, x: f64, y: f64, t: f64) -> Result<[f64; 2], FileError> {
        match self {
            VelocitySource::File(g) => Ok([g.sample(0, x, y, t)?, g.sample(1, x, y, t)?]),
            VelocitySource::Field(f) => Ok(f.at(x, y, t)),
        }
    }
}

impl From<GridFile> for VelocitySource {
    fn from(g: GridFile) -> Self {
        VelocitySource::File(g)
    }
}

/// A wind field and the stress law's parameters.
#[derive(Clone, Debug)]
pub struct WindFile {
    /// The wind `[u, v]` (m/s).
    pub field: VelocitySource,
    /// Drag coefficient `c_a` (-), air density `rho_a` (kg/m3), turning angle `alpha` (rad).
    pub c_a: f64,
    pub rho_a: f64,
    pub alpha: f64,
}

/// Forcing fields (files or analytic).
#[derive(Clone, Debug, Default)]
pub struct FieldForcing {
    pub wind: Option<WindFile>,
    /// Ocean current `[u, v]` (m/s).
    pub current: Option<VelocitySource>,
    /// Coriolis relative to the node's current, `-m f k x (v - v_w)` (the current's geostrophic
    /// tilt); false: `-m f k x v`.
    pub relative_to_current: bool,
}

/// The position (m) of stored node `(i, j)` (node indices, ghosts included), ghosts moved onto the
/// domain's edge.
fn node_position(grid: &Grid, i: i32, j: i32) -> (f64, f64) {
    let ci = i.clamp(0, grid.nx as i32) as f64;
    let cj = j.clamp(0, grid.ny as i32) as f64;
    (grid.x0 + ci * grid.dx, grid.y0 + cj * grid.dx)
}

impl FieldForcing {
    /// Whether there is any field.
    pub fn is_empty(&self) -> bool {
        self.wind.is_none() && self.current.is_none()
    }

    /// The wind velocity (m/s) at `(x, y)` (m) and time `t` (s), if there is a wind file.
    pub fn wind_at(&self, x: f64, y: f64, t: f64) -> Result<Option<[f64; 2]>, FileError> {
        match &self.wind {
            None => Ok(None),
            Some(w) => Ok(Some(w.field.sample(x, y, t)?)),
        }
    }

    /// The ocean current (m/s) at `(x, y)` (m) and time `t` (s), if there is a current file.
    pub fn current_at(&self, x: f64, y: f64, t: f64) -> Result<Option<[f64; 2]>, FileError> {
        match &self.current {
            None => Ok(None),
            Some(c) => Ok(Some(c.sample(x, y, t)?)),
        }
    }

    /// Sets the per-node wind stress (N/m2, scaled by `wind_scale`: the spin-up's `(t/ramp)^2`)
    /// and current (m/s) of every stored node of `grid` at time `t` (s) (a steady analytic
    /// current only at the first call).
    pub fn fill(
        &self,
        grid: &Grid,
        t: f64,
        wind_scale: f64,
        data: &mut NodeData,
    ) -> Result<(), FileError> {
        let rl = grid.row_len();
        if let Some(w) = &self.wind {
            let ws = data.wind_stress_mut(grid);
            for (k, s) in ws.iter_mut().enumerate() {
                let (x, y) = node_position(grid, (k % rl) as i32 - 1, (k / rl) as i32 - 1);
                let v = w.field.sample(x, y, t)?;
                let st = Forcing::wind_stress(w.c_a, w.rho_a, v, w.alpha);
                *s = if wind_scale == 1.0 {
                    st
                } else {
                    [st[0] * wind_scale, st[1] * wind_scale]
                };
            }
        }
        if let Some(c) = &self.current {
            let steady = matches!(c, VelocitySource::Field(f) if f.is_steady());
            if steady && data.has_current() {
                return Ok(());
            }
            let cs = data.current_mut(grid);
            for (k, s) in cs.iter_mut().enumerate() {
                let (x, y) = node_position(grid, (k % rl) as i32 - 1, (k / rl) as i32 - 1);
                *s = c.sample(x, y, t)?;
            }
            data.set_relative_to_current(self.relative_to_current);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::cf_time::Epoch;
    use crate::io::grid_file::Layout;
    use crate::io::grid_file::tests::field_file;
    use crate::mpm::grid::{Boundary, Sides};

    /// A wind varying linearly in x, y and t gives each node the stress of its own wind, at the
    /// midpoint time it is asked for; ghosts take their boundary node's.
    #[test]
    fn node_stresses_follow_the_wind_at_the_nodes() {
        let d = std::env::temp_dir().join(format!("seaice-ff-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        let p = d.join("wind.nc");
        let wind = |q: usize, t: f64, x: f64, y: f64| {
            if q == 0 {
                1.0 + 1e-4 * x
            } else {
                -5.0 + 2e-4 * y - 1e-3 * t
            }
        };
        field_file(
            &p,
            &[0.0, 5000.0, 10000.0],
            &[0.0, 10000.0],
            &[0.0, 3600.0],
            "s",
            &["uas", "vas"],
            wind,
        );
        let layout = Layout {
            time: true,
            start: Epoch(0.0),
            interpolate: true,
        };
        let field = GridFile::open(&p, &["uas", "vas"], layout).unwrap();
        let ff = FieldForcing {
            wind: Some(WindFile {
                field: field.into(),
                c_a: 1.2e-3,
                rho_a: 1.3,
                alpha: 0.0,
            }),
            current: None,
            relative_to_current: false,
        };
        let open = Boundary::Open;
        let g = Grid {
            x0: 0.0,
            y0: 0.0,
            dx: 2500.0,
            nx: 4,
            ny: 4,
            sides: Sides {
                left: open,
                right: open,
                bottom: open,
                top: open,
            },
        };
        let mut nd = NodeData::default();
        ff.fill(&g, 1800.0, 0.25, &mut nd).unwrap();
        let mut probe = nd.clone();
        for (i, j) in [(0, 0), (3, 2), (4, 4), (-1, 2), (5, 5)] {
            let (x, y) = (
                (i.clamp(0, 4) as f64) * 2500.0,
                (j.clamp(0, 4) as f64) * 2500.0,
            );
            let v = [wind(0, 1800.0, x, y), wind(1, 1800.0, x, y)];
            let want = Forcing::wind_stress(1.2e-3, 1.3, v, 0.0);
            let got = probe.wind_stress_mut(&g)[g.index(i, j)];
            for c in 0..2 {
                assert!(
                    (got[c] - 0.25 * want[c]).abs() < 1e-14,
                    "{i} {j} {got:?} {want:?}"
                );
            }
        }
        let e = ff.fill(&g, 3600.5, 1.0, &mut nd).unwrap_err().to_string();
        assert!(
            e.contains("wind.nc") && e.contains("`uas`") && e.contains("3600.5"),
            "{e}"
        );
        std::fs::remove_dir_all(&d).unwrap();
    }
}
