//! The plain reference step, serial and safe, in the manner of taichi's `mpm88.py`: the whole
//! step (USL, USF, MUSL, every shape) as loops over points and nodes, readable in one sitting.
//! The tests take it as the oracle of the fast paths: each vector level, 1 and 2 threads, every
//! shape and scheme gives its results bit for bit (`tests/mpm_oracle.rs`).
//!
//! Its arithmetic is the kernels' on purpose: the same products and sums in the same order (a
//! change of order changes the last bits, and a run's bits with them), so where the kernels have
//! a cheaper form of equal bits (the bilinear gradient as weighted differences; `dw = -+1`) the
//! reference writes the kernels' form. The P2G visits the points in `order`, the coloured order in
//! which the parallel P2G sums them (even bands, then odd ones: [`Mpm::p2g_order`]); any other
//! order gives the same sums to round-off.

use super::config::{ExitPolicy, IceStateMode, MpmError, StressWeight, UpdateOrder};
use super::constitutive::{advance_state, strain_and_spin};
use super::grid::{Grid, Node};
use super::particles::Particles;
use super::shape::{Bspline2, Gimp, Linear, Shape, ShapeKind};
use super::solver::Mpm;
use crate::tensor::Sym2;

/// One reference step of the model `m`'s points `p` over `dt` (s), the P2G in `order`; returns the
/// nodes as the step leaves them. The points that leave the grid are removed if the scene says so.
pub fn step(m: &Mpm, p: &mut Particles, order: &[usize], dt: f64) -> Result<Vec<Node>, MpmError> {
    match m.cfg().shape {
        ShapeKind::Linear => Ref::<Linear>::new(m, dt).step(p, order),
        ShapeKind::Gimp => Ref::<Gimp>::new(m, dt).step(p, order),
        ShapeKind::Bspline2 => Ref::<Bspline2>::new(m, dt).step(p, order),
    }
}

/// The reference USL G2P alone (move, constitutive step, checks) of the points `p` from `nodes`,
/// for the kernel tests.
#[cfg(test)]
pub(crate) fn g2p_usl(m: &Mpm, nodes: &[Node], p: &mut Particles, dt: f64) -> Result<(), MpmError> {
    match m.cfg().shape {
        ShapeKind::Linear => Ref::<Linear>::new(m, dt).g2p_usl(nodes, p),
        ShapeKind::Gimp => Ref::<Gimp>::new(m, dt).g2p_usl(nodes, p),
        ShapeKind::Bspline2 => Ref::<Bspline2>::new(m, dt).g2p_usl(nodes, p),
    }
}

/// The reference P2G alone, in `order`, for the kernel tests.
#[cfg(test)]
pub(crate) fn p2g(
    m: &Mpm,
    p: &Particles,
    order: &[usize],
    mom: bool,
    force: bool,
) -> Result<Vec<Node>, MpmError> {
    let mut nodes = vec![Node::default(); m.grid().len()];
    match m.cfg().shape {
        ShapeKind::Linear => Ref::<Linear>::new(m, 1.0).p2g(&mut nodes, p, order, mom, force),
        ShapeKind::Gimp => Ref::<Gimp>::new(m, 1.0).p2g(&mut nodes, p, order, mom, force),
        ShapeKind::Bspline2 => Ref::<Bspline2>::new(m, 1.0).p2g(&mut nodes, p, order, mom, force),
    }?;
    Ok(nodes)
}

struct Ref<'a, S> {
    m: &'a Mpm,
    g: Grid,
    dt: f64,
    shape: std::marker::PhantomData<S>,
}

/// A point's stencil: its first node's storage index and the 1D weights and derivatives.
type Stencil = (usize, [f64; 3], [f64; 3], [f64; 3], [f64; 3]);

impl<S: Shape> Ref<'_, S> {
    fn new(m: &Mpm, dt: f64) -> Ref<'_, S> {
        Ref {
            m,
            g: *m.grid(),
            dt,
            shape: std::marker::PhantomData,
        }
    }

    /// The stencil of point `k` of `p`, of its own half-widths (GIMP: `h / dx` in cell units).
    fn stencil(&self, p: &Particles, k: usize) -> Stencil {
        let (g, inv) = (&self.g, 1.0 / self.g.dx);
        let (lx, ly) = (p.half_width_x[k] / g.dx, p.half_width_y[k] / g.dx);
        // SAFETY: the points lie in the domain
        let (bi, wx, dwx) = unsafe { S::eval((p.x[k] - g.x0) * inv, lx) };
        let (bj, wy, dwy) = unsafe { S::eval((p.y[k] - g.y0) * inv, ly) };
        (self.g.index(bi, bj), wx, dwx, wy, dwy)
    }

    /// The storage indices of the stencil nodes, with `(ia, jb)`.
    fn nodes_of(&self, base: usize) -> impl Iterator<Item = (usize, usize, usize)> {
        let (n, rl) = (S::N, self.g.row_len());
        (0..n).flat_map(move |jb| (0..n).map(move |ia| (base + jb * rl + ia, ia, jb)))
    }

    fn fail(&self, p: &Particles, k: usize, what: &'static str) -> MpmError {
        let (id, step, time) = (p.id[k], self.m.counters.steps + 1, self.m.time);
        match what {
            "left" => {
                let g = &self.g;
                let (x, y) = (p.x[k], p.y[k]);
                let (gx0, gx1, gy0, gy1) = (g.x0, g.x1(), g.y0, g.y1());
                MpmError::LeftGrid {
                    id,
                    x,
                    y,
                    step,
                    time,
                    gx0,
                    gx1,
                    gy0,
                    gy1,
                }
            }
            quantity => MpmError::NonFinite {
                id,
                quantity,
                step,
                time,
            },
        }
    }

    fn step(&self, p: &mut Particles, order: &[usize]) -> Result<Vec<Node>, MpmError> {
        let mut nodes = vec![Node::default(); self.g.len()];
        let scheme = self.m.cfg().order;
        let evolve = self.m.cfg().ice_state == IceStateMode::Evolve;
        let (mut area, mut w) = (Vec::new(), Vec::new());
        if evolve {
            super::ice_state::before_step(p, &mut area, &mut w);
        }
        let usf = scheme == UpdateOrder::Usf;
        self.p2g(&mut nodes, p, order, true, !usf)?;
        // the B-spline's boundary-modified basis: the ghosts' sums folded into the sides
        let fold = |nodes: &mut [Node], mom: bool| {
            if S::BOUNDARY_MODIFIED {
                match mom {
                    true if usf => super::grid_update::fold_edges::<true, false>(&self.g, nodes),
                    true => super::grid_update::fold_edges::<true, true>(&self.g, nodes),
                    false => super::grid_update::fold_edges::<false, true>(&self.g, nodes),
                }
            }
        };
        fold(&mut nodes, true);
        match scheme {
            UpdateOrder::Usl => {
                self.solve(&mut nodes);
                self.g2p_usl(&nodes, p)?;
            }
            UpdateOrder::Usf => {
                let v2 = self.velocity_field(&nodes, None);
                self.stress(&v2, p, false)?;
                self.p2g(&mut nodes, p, order, false, true)?;
                fold(&mut nodes, false);
                self.solve(&mut nodes);
                self.moves(&nodes, p)?;
            }
            UpdateOrder::Musl => {
                self.solve(&mut nodes);
                let mut q = self.remap(&nodes, p, order);
                let v2 = self.velocity_field(&nodes, Some(&mut q));
                self.stress(&v2, p, true)?;
            }
        }
        if evolve {
            super::ice_state::after_step(p, self.m.materials(), &area, &w);
        }
        if self.m.cfg().on_exit == ExitPolicy::Remove {
            let keep: Vec<bool> = (0..p.len())
                .map(|k| self.g.contains(p.x[k], p.y[k]))
                .collect();
            p.retain(&keep);
        }
        Ok(nodes)
    }

    /// P2G of mass, momentum, area (`mom`) and internal force (`force`).
    fn p2g(
        &self,
        nodes: &mut [Node],
        p: &Particles,
        order: &[usize],
        mom: bool,
        force: bool,
    ) -> Result<(), MpmError> {
        let inv = 1.0 / self.g.dx;
        // a non-finite value is named at its point, the first in storage order
        for k in 0..p.len() {
            let (mvx, mvy) = (p.mass[k] * p.vx[k], p.mass[k] * p.vy[k]);
            let s = if force {
                p.stress[k] * (p.area[k] * p.thick[k] * inv)
            } else {
                Sym2::ZERO
            };
            if !(mvx + mvy + s.xx + s.yy + s.xy).is_finite() {
                return Err(self.fail(
                    p,
                    k,
                    if (mvx + mvy).is_finite() {
                        "stress"
                    } else {
                        "velocity"
                    },
                ));
            }
        }
        let wet = self.m.cfg().stress_weight == StressWeight::Concentration;
        for &k in order {
            let (base, wx, dwx, wy, dwy) = self.stencil(p, k);
            let m = p.mass[k];
            // the area of the surface stresses: the point's, or its ice-covered part
            let sa = if wet {
                p.area[k] * p.conc[k]
            } else {
                p.area[k]
            };
            let v = p.area[k] * p.thick[k] * inv;
            let (a, b, c) = (p.stress[k].xx * v, p.stress[k].yy * v, p.stress[k].xy * v);
            for (i, ia, jb) in self.nodes_of(base) {
                let nd = &mut nodes[i];
                if mom {
                    let w = wx[ia] * wy[jb];
                    nd.m += w * m;
                    nd.a += w * sa;
                    nd.px += w * (m * p.vx[k]);
                    nd.py += w * (m * p.vy[k]);
                }
                if force {
                    let (gx, gy) = (dwx[ia] * wy[jb], wx[ia] * dwy[jb]);
                    nd.fx -= a * gx + c * gy;
                    nd.fy -= c * gx + b * gy;
                }
            }
        }
        Ok(())
    }

    /// The grid update: `v^{n+1}` into `px, py`, `v^{n+1} - v^n` into `fx, fy`; then the
    /// B-spline's ghost coefficients of the boundary-modified basis.
    fn solve(&self, nodes: &mut [Node]) {
        let (g, f) = (&self.g, &self.m.forcing);
        let data = self.m.node_data();
        if !data.is_empty() {
            // per-node conditions and forcing: the one node solve of `node_data` (serial here)
            let all = ((0, g.rows()), (0, g.row_len()));
            let mtol = self.m.mass_guard();
            super::node_data::grid_solve(nodes, all, g, f, data, mtol, self.dt, None);
            if S::BOUNDARY_MODIFIED {
                super::grid_update::extrapolate_edges(g, nodes);
            }
            return;
        }
        for j in -1..=g.ny as i32 + 1 {
            for i in -1..=g.nx as i32 + 1 {
                let nd = &mut nodes[g.index(i, j)];
                if nd.m > 0.0 {
                    let v = [nd.px * (1.0 / nd.m), nd.py * (1.0 / nd.m)];
                    let fi = if nd.m > self.m.mass_guard() {
                        [nd.fx, nd.fy]
                    } else {
                        [0.0, 0.0]
                    };
                    let fixed = g.fixed(i, j);
                    let mut w = f.solve_node(nd.m, nd.a, v, fi, self.dt, fixed);
                    if g.has_contact() {
                        // a unilateral shore: re-solved with the normal component into it fixed
                        let (cx, cy) = g.contact(i, j);
                        let held = (
                            fixed.0 || cx as f64 * w[0] < 0.0,
                            fixed.1 || cy as f64 * w[1] < 0.0,
                        );
                        if held != fixed {
                            w = f.solve_node(nd.m, nd.a, v, fi, self.dt, held);
                        }
                    }
                    (nd.px, nd.py, nd.fx, nd.fy) = (w[0], w[1], w[0] - v[0], w[1] - v[1]);
                }
            }
        }
        if S::BOUNDARY_MODIFIED {
            super::grid_update::extrapolate_edges(g, nodes);
        }
    }

    /// `(u, du, L)` at point `k`: velocity, FLIP increment, velocity gradient (1/s).
    fn interpolate(
        &self,
        nodes: &[Node],
        p: &Particles,
        k: usize,
    ) -> ([f64; 2], [f64; 2], [f64; 4]) {
        let inv = 1.0 / self.g.dx;
        let (base, wx, dwx, wy, dwy) = self.stencil(p, k);
        let (mut u, mut du, mut l) = ([0.0; 2], [0.0; 2], [0.0; 4]);
        if S::LINEAR {
            // weighted differences over the cell (the C reference loop's form)
            let rl = self.g.row_len();
            let (n00, n10, n01, n11) = (
                &nodes[base],
                &nodes[base + 1],
                &nodes[base + rl],
                &nodes[base + rl + 1],
            );
            let (w00, w10, w01, w11) = (wx[0] * wy[0], wx[1] * wy[0], wx[0] * wy[1], wx[1] * wy[1]);
            let sum =
                |f: fn(&Node) -> f64| f(n00) * w00 + f(n10) * w10 + f(n01) * w01 + f(n11) * w11;
            u = [sum(|n| n.px), sum(|n| n.py)];
            du = [sum(|n| n.fx), sum(|n| n.fy)];
            let dx =
                |f: fn(&Node) -> f64| ((f(n10) - f(n00)) * wy[0] + (f(n11) - f(n01)) * wy[1]) * inv;
            let dy =
                |f: fn(&Node) -> f64| ((f(n01) - f(n00)) * wx[0] + (f(n11) - f(n10)) * wx[1]) * inv;
            l = [dx(|n| n.px), dy(|n| n.px), dx(|n| n.py), dy(|n| n.py)];
        } else {
            for (i, ia, jb) in self.nodes_of(base) {
                let nd = &nodes[i];
                let (w, gx, gy) = (wx[ia] * wy[jb], dwx[ia] * wy[jb], wx[ia] * dwy[jb]);
                u = [u[0] + w * nd.px, u[1] + w * nd.py];
                du = [du[0] + w * nd.fx, du[1] + w * nd.fy];
                l = [
                    l[0] + nd.px * gx,
                    l[1] + nd.px * gy,
                    l[2] + nd.py * gx,
                    l[3] + nd.py * gy,
                ];
            }
            l = l.map(|v| v * inv);
        }
        (u, du, l)
    }

    /// The point's new velocity (FLIP blended with PIC).
    fn flip(&self, v: f64, u: f64, du: f64) -> f64 {
        let alpha = self.m.cfg().flip;
        alpha * (v + du) + (1.0 - alpha) * u
    }

    /// The constitutive step of point `k` from the velocity gradient `l`, and its area.
    fn update(&self, p: &mut Particles, k: usize, l: [f64; 4]) -> Result<(), MpmError> {
        let mat = &self.m.materials()[p.mat[k] as usize];
        let mut st = p.state(k);
        let n0 = st.n_cracks;
        let r = advance_state(mat, &mut st, l, self.dt, p.len[k], self.m.cfg().objective);
        let (step, time) = (self.m.counters.steps + 1, self.m.time);
        r.map_err(|source| MpmError::Material {
            id: p.id[k],
            step,
            time,
            source,
        })?;
        p.stress[k] = st.stress;
        p.n_cracks[k] = st.n_cracks;
        if n0 > 0 || st.n_cracks > 0 {
            p.cracks[k] = st.cracks;
        }
        p.area[k] *= 1.0 + strain_and_spin(l, self.dt).0.trace();
        Ok(())
    }

    /// The checks of a moved point, in the order of the faults.
    fn check(&self, p: &Particles, k: usize) -> Result<(), MpmError> {
        if !p.stress[k].is_finite() {
            return Err(self.fail(p, k, "stress"));
        }
        if !(p.vx[k] * p.vx[k] + p.vy[k] * p.vy[k]).is_finite() {
            return Err(self.fail(p, k, "velocity"));
        }
        if !(p.x[k].is_finite() && p.y[k].is_finite()) {
            return Err(self.fail(p, k, "position"));
        }
        if !self.g.contains(p.x[k], p.y[k]) && self.m.cfg().on_exit == ExitPolicy::Error {
            return Err(self.fail(p, k, "left"));
        }
        Ok(())
    }

    /// USL's G2P: move every point, then its constitutive step.
    fn g2p_usl(&self, nodes: &[Node], p: &mut Particles) -> Result<(), MpmError> {
        for k in 0..p.len() {
            let (u, du, l) = self.interpolate(nodes, p, k);
            p.vx[k] = self.flip(p.vx[k], u[0], du[0]);
            p.vy[k] = self.flip(p.vy[k], u[1], du[1]);
            p.x[k] += self.dt * u[0];
            p.y[k] += self.dt * u[1];
            self.update(p, k, l)?;
            self.check(p, k)?;
        }
        Ok(())
    }

    /// The nodal velocity of the momentum in `px, py` (`q`: of `q` instead, its ghosts' sums folded
    /// first for the B-spline), with the fixity.
    fn velocity_field(&self, nodes: &[Node], q: Option<&mut [[f64; 2]]>) -> Vec<[f64; 2]> {
        let g = &self.g;
        let q = q.map(|q| {
            if S::BOUNDARY_MODIFIED {
                super::grid_update::edges_g2(g, q, true);
            }
            &*q
        });
        let mut v = vec![[0.0; 2]; g.len()];
        for j in -1..=g.ny as i32 + 1 {
            for i in -1..=g.nx as i32 + 1 {
                let k = g.index(i, j);
                let (nd, (fx, fy)) = (&nodes[k], g.fixed(i, j));
                let [qx, qy] = q.map_or([nd.px, nd.py], |q| q[k]);
                let data = self.m.node_data();
                if nd.m > 0.0 && !data.conditions().is_empty() {
                    v[k] = data.condition(g, k, i, j).project([qx / nd.m, qy / nd.m]);
                } else if nd.m > 0.0 {
                    v[k] = [
                        if fx { 0.0 } else { qx / nd.m },
                        if fy { 0.0 } else { qy / nd.m },
                    ];
                }
            }
        }
        if S::BOUNDARY_MODIFIED {
            super::grid_update::edges_g2(g, &mut v, false);
        }
        v
    }

    /// The constitutive step of every point from the velocity field `v2`; `moves`: MUSL's move
    /// by the grid velocity kept at the re-map.
    fn stress(&self, v2: &[[f64; 2]], p: &mut Particles, moves: bool) -> Result<(), MpmError> {
        let inv = 1.0 / self.g.dx;
        for k in 0..p.len() {
            let (base, wx, dwx, wy, dwy) = self.stencil(p, k);
            let mut l = [0.0; 4];
            for (i, ia, jb) in self.nodes_of(base) {
                let (gx, gy) = (dwx[ia] * wy[jb] * inv, wx[ia] * dwy[jb] * inv);
                l = [
                    l[0] + v2[i][0] * gx,
                    l[1] + v2[i][0] * gy,
                    l[2] + v2[i][1] * gx,
                    l[3] + v2[i][1] * gy,
                ];
            }
            self.update(p, k, l)?;
            if moves {
                p.x[k] += self.dt * p.gvx[k];
                p.y[k] += self.dt * p.gvy[k];
                self.check(p, k)?;
            } else if !p.stress[k].is_finite() {
                return Err(self.fail(p, k, "stress"));
            }
        }
        Ok(())
    }

    /// USF's move from the solved nodes.
    fn moves(&self, nodes: &[Node], p: &mut Particles) -> Result<(), MpmError> {
        for k in 0..p.len() {
            let (u, du, _) = self.interpolate(nodes, p, k);
            p.vx[k] = self.flip(p.vx[k], u[0], du[0]);
            p.vy[k] = self.flip(p.vy[k], u[1], du[1]);
            p.x[k] += self.dt * u[0];
            p.y[k] += self.dt * u[1];
            self.check(p, k)?;
        }
        Ok(())
    }

    /// MUSL: the points' velocities from the solved nodes (the grid velocity kept for the move)
    /// and their momentum re-mapped to the nodes, in the P2G's order.
    fn remap(&self, nodes: &[Node], p: &mut Particles, order: &[usize]) -> Vec<[f64; 2]> {
        let mut q = vec![[0.0; 2]; self.g.len()];
        for &k in order {
            let (u, du, _) = self.interpolate(nodes, p, k);
            p.vx[k] = self.flip(p.vx[k], u[0], du[0]);
            p.vy[k] = self.flip(p.vy[k], u[1], du[1]);
            (p.gvx[k], p.gvy[k]) = (u[0], u[1]);
            let (base, wx, _, wy, _) = self.stencil(p, k);
            for (i, ia, jb) in self.nodes_of(base) {
                let w = wx[ia] * wy[jb];
                q[i] = [
                    q[i][0] + w * (p.mass[k] * p.vx[k]),
                    q[i][1] + w * (p.mass[k] * p.vy[k]),
                ];
            }
        }
        q
    }
}
