//! The passes of USF and MUSL, which take the strain increment from a second nodal velocity field
//! (`grid2`, `[vx, vy]` per node) rather than from the solved nodes.
//!
//! USF (update stress first): the velocity of the mapped momentum ([`grid_velocity`] from `px, py`),
//! the stress from it ([`StressPass`]), then the forces and the solve, then the points move
//! ([`MovePass`]). MUSL (Sulsky et al. 1995): after the solve the points' velocities are updated
//! and their momentum re-mapped to the nodes ([`Remap`], coloured like P2G), the velocity of that
//! momentum ([`grid_velocity`] from `grid2`), and the stress from it while the points move by the
//! grid velocity kept at the re-map ([`StressPass`] with `MOVE`). These passes run one point at a
//! time (neither scheme is on a scene's hot path).

use super::config::{ExitPolicy, SolverConfig};
use super::constitutive::{Stiff, point_update};
use super::grid::{Grid, Node};
use super::node_data::NodeData;
use super::points::{BandOut, Fault, PView, PointLimits, Reach, check_point};
use super::shape::{HalfWidth, Shape};
use super::team::{Ptr, Team, chunks_mut};
use crate::material::Material;

/// Nodal velocity from a mapped momentum, with the boundary conditions, into `grid2`: from the
/// nodes' `px, py` (USF) or from `grid2` itself (MUSL re-map).
pub(crate) fn grid_velocity(
    nodes: &[Node],
    grid2: &mut [[f64; 2]],
    grid: &Grid,
    node_data: &NodeData,
    from_grid2: bool,
    team: Option<&Team>,
) {
    let rl = grid.row_len();
    let row = |j: usize, r: &mut [[f64; 2]]| {
        for (i, g) in r.iter_mut().enumerate() {
            let nd = &nodes[j * rl + i];
            let (qx, qy) = if from_grid2 {
                (g[0], g[1])
            } else {
                (nd.px, nd.py)
            };
            if nd.m > 0.0 && !node_data.conditions().is_empty() {
                // per-node conditions (src/mpm/node_data.rs)
                let bc = node_data.condition(grid, j * rl + i, i as i32 - 1, j as i32 - 1);
                *g = bc.project([qx / nd.m, qy / nd.m]);
            } else if nd.m > 0.0 {
                let (fx, fy) = grid.fixed(i as i32 - 1, j as i32 - 1);
                *g = [
                    if fx { 0.0 } else { qx / nd.m },
                    if fy { 0.0 } else { qy / nd.m },
                ];
            } else {
                *g = [0.0, 0.0];
            }
        }
    };
    chunks_mut(team, grid2, rl, row);
}

/// `(base_i, base_j, wx, dwx, wy, dwy)` of the point at `(x, y)` (m) of half-widths `hw` (cell
/// units, read by GIMP).
///
/// # Safety
/// The point lies in the domain.
#[inline(always)]
#[allow(clippy::type_complexity)]
unsafe fn stencil<S: Shape>(
    g: &Grid,
    x: f64,
    y: f64,
    hw: &[HalfWidth<f64>; 2],
) -> (usize, [f64; 3], [f64; 3], [f64; 3], [f64; 3]) {
    let inv_dx = 1.0 / g.dx;
    let (bi, wx, dwx) = unsafe { S::eval((x - g.x0) * inv_dx, hw[0].l) };
    let (bj, wy, dwy) = unsafe { S::eval((y - g.y0) * inv_dx, hw[1].l) };
    (g.index(bi, bj), wx, dwx, wy, dwy)
}

/// `(u, du)`: the velocity and FLIP increment at a point from the solved nodes.
///
/// # Safety
/// The stencil at `base` is in storage and only read meanwhile.
#[inline(always)]
unsafe fn velocity<S: Shape>(
    nodes: *const Node,
    base: usize,
    rl: usize,
    wx: &[f64; 3],
    wy: &[f64; 3],
) -> ([f64; 2], [f64; 2]) {
    let (mut ux, mut uy, mut dux, mut duy) = (0.0, 0.0, 0.0, 0.0);
    for jb in 0..S::N {
        for ia in 0..S::N {
            // SAFETY: (caller)
            let nd = unsafe { &*nodes.add(base + jb * rl + ia) };
            let w = wx[ia] * wy[jb];
            ux += w * nd.px;
            uy += w * nd.py;
            dux += w * nd.fx;
            duy += w * nd.fy;
        }
    }
    ([ux, uy], [dux, duy])
}

/// The arguments every pass over points takes.
pub(crate) struct Pass<'a> {
    pub grid: &'a Grid,
    pub pv: PView,
    pub dt: f64,
    pub cfg: &'a SolverConfig,
}

impl Pass<'_> {
    fn limits<S: Shape>(&self, reach: Reach) -> PointLimits {
        PointLimits::new::<S>(self.grid, reach, self.cfg.on_exit == ExitPolicy::Remove)
    }

    /// USF's last pass: velocity and position update of the points `lo..hi` from the solved nodes.
    ///
    /// # Safety
    /// The points lie in the domain and are this call's; the nodes are only read meanwhile.
    pub unsafe fn moves<S: Shape>(
        &self,
        nodes: Ptr<Node>,
        lo: usize,
        hi: usize,
        reach: Reach,
    ) -> BandOut {
        let (g, pv, alpha) = (self.grid, self.pv, self.cfg.flip);
        let lim = self.limits::<S>(reach);
        let mut out = BandOut::ID;
        for p in lo..hi {
            // SAFETY: (caller)
            unsafe {
                let (px, py) = (&mut *pv.x.get().add(p), &mut *pv.y.get().add(p));
                let hw = pv.half_widths::<S, f64>(p, g.dx);
                let (base, wx, _, wy, _) = stencil::<S>(g, *px, *py, &hw);
                let ([ux, uy], [dux, duy]) =
                    velocity::<S>(nodes.get(), base, g.row_len(), &wx, &wy);
                let (vx, vy) = (&mut *pv.vx.get().add(p), &mut *pv.vy.get().add(p));
                *vx = alpha * (*vx + dux) + (1.0 - alpha) * ux;
                *vy = alpha * (*vy + duy) + (1.0 - alpha) * uy;
                *px += self.dt * ux;
                *py += self.dt * uy;
                let s = *pv.stress.get().add(p);
                check_point::<S>(&mut out, &lim, p, [*px, *py, *vx, *vy], s, &hw);
            }
        }
        out
    }

    /// MUSL: velocity update of the points `lo..hi` from the solved nodes, the interpolated grid
    /// velocity kept for the position update, and the updated momentum re-mapped into `g2`.
    ///
    /// # Safety
    /// As a P2G's for `g2` (no other thread writes the nodes these points touch); the points lie
    /// in the domain and are this call's; the nodes are only read meanwhile.
    pub unsafe fn remap<S: Shape>(
        &self,
        nodes: Ptr<Node>,
        g2: Ptr<[f64; 2]>,
        lo: usize,
        hi: usize,
    ) {
        let (g, pv, alpha) = (self.grid, self.pv, self.cfg.flip);
        let rl = g.row_len();
        for p in lo..hi {
            // SAFETY: (caller)
            unsafe {
                let hw = pv.half_widths::<S, f64>(p, g.dx);
                let (base, wx, _, wy, _) =
                    stencil::<S>(g, *pv.x.get().add(p), *pv.y.get().add(p), &hw);
                let ([ux, uy], [dux, duy]) = velocity::<S>(nodes.get(), base, rl, &wx, &wy);
                let (vx, vy) = (&mut *pv.vx.get().add(p), &mut *pv.vy.get().add(p));
                *vx = alpha * (*vx + dux) + (1.0 - alpha) * ux;
                *vy = alpha * (*vy + duy) + (1.0 - alpha) * uy;
                *pv.gvx.get().add(p) = ux;
                *pv.gvy.get().add(p) = uy;
                let m = *pv.mass.get().add(p);
                let (qx, qy) = (m * *vx, m * *vy);
                for jb in 0..S::N {
                    for ia in 0..S::N {
                        let w = wx[ia] * wy[jb];
                        let q = &mut *g2.get().add(base + jb * rl + ia);
                        q[0] += w * qx;
                        q[1] += w * qy;
                    }
                }
            }
        }
    }

    /// The constitutive update of the points `lo..hi` from the velocity field `g2` (USF before the
    /// forces; MUSL after the re-map, which then also moves the points by the kept grid velocity:
    /// `MOVE`).
    ///
    /// # Safety
    /// The points lie in the domain and are this call's; `g2` is only read meanwhile.
    #[allow(clippy::too_many_arguments)]
    pub unsafe fn stress<S: Shape, const MOVE: bool>(
        &self,
        g2: Ptr<[f64; 2]>,
        mats: &[Material],
        stiff: &[Stiff],
        lo: usize,
        hi: usize,
        reach: Reach,
    ) -> BandOut {
        let (g, pv) = (self.grid, self.pv);
        let (rl, inv_dx) = (g.row_len(), 1.0 / g.dx);
        let lim = self.limits::<S>(reach);
        let mut out = BandOut::ID;
        for p in lo..hi {
            // SAFETY: (caller)
            unsafe {
                let (px, py) = (&mut *pv.x.get().add(p), &mut *pv.y.get().add(p));
                let hw = pv.half_widths::<S, f64>(p, g.dx);
                let (base, wx, dwx, wy, dwy) = stencil::<S>(g, *px, *py, &hw);
                let mut l = [0.0; 4];
                for jb in 0..S::N {
                    for ia in 0..S::N {
                        let v = &*g2.get().add(base + jb * rl + ia);
                        let gx = dwx[ia] * wy[jb] * inv_dx;
                        let gy = wx[ia] * dwy[jb] * inv_dx;
                        l[0] += v[0] * gx;
                        l[1] += v[0] * gy;
                        l[2] += v[1] * gx;
                        l[3] += v[1] * gy;
                    }
                }
                let s = &mut *pv.stress.get().add(p);
                let k = *pv.mat.get().add(p) as usize;
                match point_update(
                    &mats[k],
                    &stiff[k],
                    s,
                    &mut *pv.ncr.get().add(p),
                    &mut *pv.cracks.get().add(p),
                    &*pv.len.get().add(p),
                    &*pv.conc.get().add(p),
                    &*pv.thick.get().add(p),
                    l,
                    self.dt,
                    self.cfg.objective,
                ) {
                    Ok(tr) => *pv.area.get().add(p) *= 1.0 + tr,
                    Err(e) => out.fail(p, Fault::Material(e)),
                }
                if MOVE {
                    *px += self.dt * *pv.gvx.get().add(p);
                    *py += self.dt * *pv.gvy.get().add(p);
                    let (vx, vy) = (*pv.vx.get().add(p), *pv.vy.get().add(p));
                    check_point::<S>(&mut out, &lim, p, [*px, *py, vx, vy], *s, &hw);
                } else if !s.is_finite() {
                    out.fail(p, Fault::NonFinite("stress"));
                }
            }
        }
        out
    }
}
