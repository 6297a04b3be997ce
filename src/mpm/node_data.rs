//! Data of single grid nodes for the momentum solve: a boundary condition per node (coasts from a
//! land mask, [`super::mask`], combined with the grid's sides) and forcing per node (wind stress
//! and ocean current from files, [`super::forcing_fields`]).
//!
//! An empty [`NodeData`] costs nothing: the solve is the grid-wide one ([`super::solver`]'s
//! `grid_solve`, the sides' conditions and the uniform [`Forcing`]). With any per-node data the
//! solve runs node by node here (`grid_solve`): node `k` takes `wind_stress[k]` and `current[k]`
//! in place of the uniform values, and its condition [`NodeBc`]:
//! - `fixed`: components held at zero (straight coasts along x or y, land, no-slip walls);
//! - `contact`: unilateral axis constraints, as [`Grid::contact`];
//! - `normal`: a coast along a diagonal (a convex corner of land), `n` the unit normal pointing
//!   into the land: slip `v . n = 0` (the implicit 2x2 solve restricted to the tangent `t`,
//!   `v' = ((t . r) / alpha) t`, [`Forcing::solve_node_along`]), or, unilateral, the same only if
//!   the free solve moves into the land (`v . n > 0`).

use super::forcing::Forcing;
use super::grid::{Grid, Node};
use super::team::{Team, chunks_mut};

/// Boundary condition of one node.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct NodeBc {
    /// `(vx, vy)` held at zero.
    pub fixed: (bool, bool),
    /// Unilateral axis constraints: the sign `s` of `s v >= 0` per component, 0 for none.
    pub contact: (i8, i8),
    /// A coast along a diagonal: its unit normal into the land, and whether the condition is
    /// unilateral (`contact`) or slip.
    pub normal: Option<([f64; 2], bool)>,
}

impl NodeBc {
    /// The condition the grid's sides give node `(i, j)` (node indices, ghosts included).
    pub fn of_grid(grid: &Grid, i: i32, j: i32) -> NodeBc {
        NodeBc {
            fixed: grid.fixed(i, j),
            contact: grid.contact(i, j),
            normal: None,
        }
    }

    /// A velocity with the condition applied as a projection (the nodal velocity of a re-mapped
    /// momentum, USF and MUSL): fixed components zeroed, a diagonal slip's normal part removed.
    pub fn project(&self, v: [f64; 2]) -> [f64; 2] {
        let mut w = [
            if self.fixed.0 { 0.0 } else { v[0] },
            if self.fixed.1 { 0.0 } else { v[1] },
        ];
        if let Some((n, unilateral)) = self.normal {
            let vn = w[0] * n[0] + w[1] * n[1];
            if !unilateral || vn > 0.0 {
                w = [w[0] - vn * n[0], w[1] - vn * n[1]];
            }
        }
        w
    }
}

/// Per-node conditions and forcing, indexed by the grid's storage index ([`Grid::index`]); an
/// empty vector means "none of this kind".
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NodeData {
    conditions: Vec<NodeBc>,
    wind_stress: Vec<[f64; 2]>,
    current: Vec<[f64; 2]>,
    /// Coriolis relative to the node's current: the node's tilt acceleration gains
    /// `f k x v_w = f (-v_w,y, v_w,x)` (m/s2).
    relative_to_current: bool,
}

impl NodeData {
    /// No per-node data.
    pub fn is_empty(&self) -> bool {
        self.conditions.is_empty() && self.wind_stress.is_empty() && self.current.is_empty()
    }

    /// Sets the conditions of all `grid.len()` stored nodes.
    pub fn set_conditions(&mut self, grid: &Grid, c: Vec<NodeBc>) -> Result<(), String> {
        if c.len() != grid.len() {
            return Err(format!(
                "{} node conditions for a grid of {} stored nodes",
                c.len(),
                grid.len()
            ));
        }
        self.conditions = c;
        Ok(())
    }

    /// The conditions (empty: the grid's sides).
    pub fn conditions(&self) -> &[NodeBc] {
        &self.conditions
    }

    /// The per-node wind stress (N/m2), allocated (zero) for `grid` at the first call.
    pub fn wind_stress_mut(&mut self, grid: &Grid) -> &mut [[f64; 2]] {
        self.wind_stress.resize(grid.len(), [0.0; 2]);
        &mut self.wind_stress
    }

    /// The per-node ocean current (m/s), allocated (zero) for `grid` at the first call.
    pub fn current_mut(&mut self, grid: &Grid) -> &mut [[f64; 2]] {
        self.current.resize(grid.len(), [0.0; 2]);
        &mut self.current
    }

    /// Whether any node has its own wind stress or current (forcing from files).
    pub fn has_forcing(&self) -> bool {
        !self.wind_stress.is_empty() || !self.current.is_empty()
    }

    /// The forcing at `(x, y)` (m): that of the nearest node of `grid` (`forcing` where no node
    /// has its own); for bounds such as the energy guard's, not for the step.
    pub fn forcing_near(&self, grid: &Grid, forcing: &Forcing, x: f64, y: f64) -> Forcing {
        if !self.has_forcing() || !grid.contains(x, y) {
            return *forcing;
        }
        let i = ((x - grid.x0) / grid.dx).round() as i32;
        let j = ((y - grid.y0) / grid.dx).round() as i32;
        self.forcing_at(forcing, grid.index(i, j))
    }

    /// The per-node wind stress (N/m2; empty: the uniform forcing's).
    pub fn wind_stress(&self) -> &[[f64; 2]] {
        &self.wind_stress
    }

    /// The per-node ocean current (m/s; empty: the uniform forcing's).
    pub fn current(&self) -> &[[f64; 2]] {
        &self.current
    }

    /// Whether a per-node current is set.
    pub fn has_current(&self) -> bool {
        !self.current.is_empty()
    }

    /// Coriolis relative to the per-node current (`-m f k x (v - v_w)`) or not (`-m f k x v`).
    pub fn set_relative_to_current(&mut self, on: bool) {
        self.relative_to_current = on;
    }

    /// The forcing of stored node `k`: `forcing` with the node's wind stress and current (and,
    /// relative to the current, the tilt `f k x v_w` added to the tilt acceleration).
    #[inline]
    pub fn forcing_at(&self, forcing: &Forcing, k: usize) -> Forcing {
        let mut f = *forcing;
        if let Some(w) = self.wind_stress.get(k) {
            f.wind_stress = *w;
        }
        if let Some(c) = self.current.get(k) {
            f.current = *c;
            if self.relative_to_current {
                f.tilt_accel = [
                    f.tilt_accel[0] - f.coriolis * c[1],
                    f.tilt_accel[1] + f.coriolis * c[0],
                ];
            }
        }
        f
    }

    /// The condition of stored node `k` = `(i, j)` (node indices).
    #[inline]
    pub fn condition(&self, grid: &Grid, k: usize, i: i32, j: i32) -> NodeBc {
        match self.conditions.get(k) {
            Some(c) => *c,
            None => NodeBc::of_grid(grid, i, j),
        }
    }
}

/// The momentum solve of the nodes in rows `rows` and storage columns `cols` with per-node data
/// (what the solver's `grid_solve` does with the grid-wide data): nodes without mass are left as
/// they are; `v^{n+1}` into `px, py`, `v^{n+1} - v^n` into `fx, fy`.
#[allow(clippy::too_many_arguments)]
pub(super) fn grid_solve(
    nodes: &mut [Node],
    (rows, cols): ((usize, usize), (usize, usize)),
    grid: &Grid,
    forcing: &Forcing,
    data: &NodeData,
    mtol: f64,
    dt: f64,
    team: Option<&Team>,
) {
    let ((r0, r1), (c0, c1)) = (rows, cols);
    if r0 >= r1 || c0 >= c1 {
        return;
    }
    let rl = grid.row_len();
    let row = |j: usize, r: &mut [Node]| {
        for (i, nd) in r.iter_mut().enumerate().take(c1).skip(c0) {
            let k = j * rl + i;
            let (ii, jj) = (i as i32 - 1, j as i32 - 1);
            let f = data.forcing_at(forcing, k);
            solve(nd, &f, mtol, dt, data.condition(grid, k, ii, jj));
        }
    };
    chunks_mut(team, &mut nodes[r0 * rl..r1 * rl], rl, |j, r| {
        row(r0 + j, r)
    });
}

/// One node: the solver's node solve for axis conditions, the tangential solve for a diagonal
/// coast.
#[inline]
fn solve(nd: &mut Node, f: &Forcing, mtol: f64, dt: f64, bc: NodeBc) {
    let Some((n, unilateral)) = bc.normal else {
        let contact = (bc.contact != (0, 0)).then_some(bc.contact);
        super::grid_update::solve_node(nd, f, mtol, dt, bc.fixed, contact);
        return;
    };
    let m = nd.m;
    if !(m > 0.0) {
        return;
    }
    let im = 1.0 / m;
    let v = [nd.px * im, nd.py * im];
    let fi = if m > mtol { [nd.fx, nd.fy] } else { [0.0, 0.0] };
    let mut w = f.solve_node(m, nd.a, v, fi, dt, (false, false));
    if !unilateral || w[0] * n[0] + w[1] * n[1] > 0.0 {
        w = f.solve_node_along(m, nd.a, v, fi, dt, [-n[1], n[0]]);
    }
    nd.px = w[0];
    nd.py = w[1];
    nd.fx = w[0] - v[0];
    nd.fy = w[1] - v[1];
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpm::forcing::WaterDrag;
    use crate::mpm::grid::{Boundary, Sides};

    fn grid() -> Grid {
        Grid {
            x0: 0.0,
            y0: 0.0,
            dx: 1000.0,
            nx: 4,
            ny: 3,
            sides: Sides {
                left: Boundary::Slip,
                right: Boundary::Open,
                bottom: Boundary::NoSlip,
                top: Boundary::Contact,
            },
        }
    }

    fn nodes(g: &Grid) -> Vec<Node> {
        (0..g.len())
            .map(|k| Node {
                m: 1000.0 + k as f64,
                a: 2.0,
                px: 300.0 - 20.0 * k as f64,
                py: 50.0 * k as f64 - 900.0,
                fx: 3.0,
                fy: -7.0,
            })
            .collect()
    }

    /// Conditions equal to the grid's sides and forcing equal to the uniform one give, bit for
    /// bit, the grid-wide solve's nodes (a node solve with the same inputs).
    #[test]
    fn per_node_data_equal_to_the_uniform_data_solves_alike() {
        let g = grid();
        let forcing = Forcing {
            wind_stress: [0.01, -0.05],
            water: Some(WaterDrag::Quadratic {
                k: 5.5,
                turning: 0.3,
            }),
            current: [0.02, 0.01],
            coriolis: 1.4e-4,
            tilt_accel: [0.0; 2],
        };
        let mut plain = nodes(&g);
        for j in 0..g.rows() {
            for i in 0..g.row_len() {
                let (ii, jj) = (i as i32 - 1, j as i32 - 1);
                let c = g.contact(ii, jj);
                super::super::grid_update::solve_node(
                    &mut plain[g.index(ii, jj)],
                    &forcing,
                    1010.0,
                    30.0,
                    g.fixed(ii, jj),
                    (c != (0, 0)).then_some(c),
                );
            }
        }
        let mut d = NodeData::default();
        let bcs = (0..g.len())
            .map(|k| {
                let (i, j) = ((k % g.row_len()) as i32 - 1, (k / g.row_len()) as i32 - 1);
                NodeBc::of_grid(&g, i, j)
            })
            .collect();
        d.set_conditions(&g, bcs).unwrap();
        d.wind_stress_mut(&g).fill(forcing.wind_stress);
        d.current_mut(&g).fill(forcing.current);
        let mut per = nodes(&g);
        let zero = Forcing {
            wind_stress: [9.0; 2],
            current: [9.0; 2],
            ..forcing
        };
        grid_solve(
            &mut per,
            ((0, g.rows()), (0, g.row_len())),
            &g,
            &zero,
            &d,
            1010.0,
            30.0,
            None,
        );
        assert_eq!(per, plain);
    }

    /// A diagonal slip coast: the solved velocity is tangential, and is the constrained minimum
    /// of the implicit system (the tangential row alone); a unilateral one lets a velocity
    /// away from the land through unchanged.
    #[test]
    fn a_diagonal_coast_keeps_the_velocity_tangential() {
        let g = grid();
        let forcing = Forcing {
            wind_stress: [-0.05, -0.05],
            water: Some(WaterDrag::Linear { k: 5.5 }),
            coriolis: 1.4e-4,
            ..Forcing::NONE
        };
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let n = [-s, -s];
        let mut nd = Node {
            m: 2000.0,
            a: 1.0,
            px: 0.0,
            py: 0.0,
            fx: 0.0,
            fy: 0.0,
        };
        let bc = NodeBc {
            normal: Some((n, false)),
            ..Default::default()
        };
        solve(&mut nd, &forcing, 0.0, 1e5, bc);
        let w = [nd.px, nd.py];
        assert!((w[0] * n[0] + w[1] * n[1]).abs() < 1e-18, "{w:?}");
        // the free solve moves into the land (the wind blows into it): the constrained one is
        // the tangential row of the system
        let free = forcing.solve_node(2000.0, 1.0, [0.0; 2], [0.0; 2], 1e5, (false, false));
        assert!(free[0] * n[0] + free[1] * n[1] > 0.0);
        // away from the land, a unilateral coast does nothing
        let away = Forcing {
            wind_stress: [0.05, 0.05],
            ..forcing
        };
        let mut a = Node {
            m: 2000.0,
            a: 1.0,
            px: 0.0,
            py: 0.0,
            fx: 0.0,
            fy: 0.0,
        };
        solve(
            &mut a,
            &away,
            0.0,
            1e5,
            NodeBc {
                normal: Some((n, true)),
                ..Default::default()
            },
        );
        let free = away.solve_node(2000.0, 1.0, [0.0; 2], [0.0; 2], 1e5, (false, false));
        assert_eq!([a.px, a.py], free);
        let pr = bc.project([1.0, 0.0]);
        assert!(
            (pr[0] - 0.5).abs() < 1e-15 && (pr[1] + 0.5).abs() < 1e-15,
            "{pr:?}"
        );
        let _ = g;
    }
}
