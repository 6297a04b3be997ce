//! The grid update (seed "The material-point method", step 2): on every node with mass,
//! `v_i^n = (m v)_i / m_i` and the momentum balance
//! `m_i (v_i^{n+1} - v_i^n) / dt = f_i + t_a a_i + ...` with the drag and Coriolis implicit
//! ([`Forcing::solve_node`]), then the boundary conditions. Nodes with less mass than the guard
//! `mtol` get no internal force (a node that just received a sliver of mass would otherwise get
//! `f/m -> infinity`: the cell-crossing blow-up). Leaves `v^{n+1}` in `px, py` and
//! `v^{n+1} - v^n` in `fx, fy`.
//!
//! The solve runs row by row over the nodes the points reach ([`NodeRect`]), a row's inner nodes
//! `L::N` at a time ([`solve_lanes`], bit for bit [`solve_node`]) where no node needs the scalar
//! solve (a unilateral shore re-solves per node; quadratic drag takes a `hypot`).
//!
//! Where the forcing and the boundary conditions enter, for what comes next: [`NodeTerms`] holds
//! the external terms as lanes, splat from the uniform [`Forcing`] today; wind and current fields
//! (the box test) load them per node from arrays filled once per step, at the row offset of the
//! group. The fixity of a node comes from [`Grid::fixed`] (the four sides); a land mask replaces
//! it by a per-node table, and the row's inner run by runs of nodes of one fixity.

use super::bands::NodeRect;
use super::forcing::{Forcing, WaterDrag};
use super::grid::{Grid, Node};
use super::node_data::NodeData;
use super::shape::Bspline2;
use super::simd::{Kernel, Lanes, MAX_LANES, Simd, dispatch};
use super::team::{Team, chunks_mut};

/// Step 2 on the nodes of `rect` (the others hold no mass): momentum solve with the external
/// terms and boundary conditions, at vector level `simd`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn grid_solve(
    nodes: &mut [Node],
    rect: NodeRect,
    grid: &Grid,
    forcing: &Forcing,
    node_data: &NodeData,
    mtol: f64,
    dt: f64,
    team: Option<&Team>,
    simd: Simd,
) {
    if !node_data.is_empty() {
        // per-node conditions or forcing: node by node (src/mpm/node_data.rs)
        let r = (rect.rows, rect.cols);
        return super::node_data::grid_solve(nodes, r, grid, forcing, node_data, mtol, dt, team);
    }
    let rl = grid.row_len();
    let contact = grid.has_contact();
    let nx = grid.nx as i32;
    // the lanes: no unilateral contact (a re-solve per node), no quadratic drag (a hypot)
    let lanes = !contact && !matches!(forcing.water, Some(WaterDrag::Quadratic { .. }));
    let ((r0, r1), (c0, c1)) = (rect.rows, rect.cols);
    if r0 >= r1 || c0 >= c1 {
        return;
    }
    let row = |j: usize, r: &mut [Node]| {
        let jj = j as i32 - 1;
        // the row's fixity away from the left and right sides (`Grid::fixed` of 1 <= i < nx)
        let inner = grid.fixed(1, jj);
        // the inner nodes (1 <= ii < nx: storage 2..nx + 1) of the columns c0..c1
        let (lo, hi) = (2.max(c0).min(c1), (nx as usize + 1).min(c1).max(c0));
        let done = if lanes && hi > lo {
            let run = RowRun {
                nodes: &mut r[lo..hi],
                forcing,
                mtol,
                dt,
                fixed: inner,
            };
            lo + dispatch(simd, run)
        } else {
            lo
        };
        for i in (c0..lo).chain(done..c1) {
            let ii = i as i32 - 1;
            let fixed = if ii >= 1 && ii < nx {
                inner
            } else {
                grid.fixed(ii, jj)
            };
            let contact = contact.then(|| grid.contact(ii, jj));
            solve_node(&mut r[i], forcing, mtol, dt, fixed, contact);
        }
    };
    let nodes = &mut nodes[r0 * rl..r1 * rl];
    chunks_mut(team, nodes, rl, |j, r| row(r0 + j, r));
}

/// One node of [`grid_solve`]: nothing if it has no mass; else the momentum solve
/// ([`Forcing::solve_node`], no internal force below the mass guard `mtol`), with fixity `fixed`
/// and, at a unilateral shore, its contact normal `contact`.
#[inline(always)]
pub(crate) fn solve_node(
    nd: &mut Node,
    forcing: &Forcing,
    mtol: f64,
    dt: f64,
    fixed: (bool, bool),
    contact: Option<(i8, i8)>,
) {
    let m = nd.m;
    if m > 0.0 {
        let im = 1.0 / m;
        let v = [nd.px * im, nd.py * im];
        let f = if m > mtol { [nd.fx, nd.fy] } else { [0.0, 0.0] };
        let mut w = forcing.solve_node(m, nd.a, v, f, dt, fixed);
        if let Some((cx, cy)) = contact {
            // unilateral shore: re-solve with the offending normal component fixed
            let fx = fixed.0 || (cx as f64) * w[0] < 0.0;
            let fy = fixed.1 || (cy as f64) * w[1] < 0.0;
            if (fx, fy) != fixed {
                w = forcing.solve_node(m, nd.a, v, f, dt, (fx, fy));
            }
        }
        nd.px = w[0];
        nd.py = w[1];
        nd.fx = w[0] - v[0];
        nd.fy = w[1] - v[1];
    }
}

/// The external terms of a node's solve as lanes (no quadratic drag): wind stress `t_a` (N/m2),
/// tilt acceleration (m/s2), Coriolis `f` (1/s), and linear drag `k` (kg m-2 s-1) with the
/// current `v_w` (m/s).
#[derive(Copy, Clone)]
pub(crate) struct NodeTerms<L: Lanes> {
    pub wind_stress: [L; 2],
    pub tilt: [L; 2],
    pub coriolis: L,
    pub drag: Option<(L, [L; 2])>,
}

impl<L: Lanes> NodeTerms<L> {
    /// The uniform terms of `f` in every lane.
    #[inline(always)]
    pub fn uniform(f: &Forcing) -> Self {
        NodeTerms {
            wind_stress: [L::splat(f.wind_stress[0]), L::splat(f.wind_stress[1])],
            tilt: [L::splat(f.tilt_accel[0]), L::splat(f.tilt_accel[1])],
            coriolis: L::splat(f.coriolis),
            drag: match f.water {
                Some(WaterDrag::Linear { k }) => Some((
                    L::splat(k),
                    [L::splat(f.current[0]), L::splat(f.current[1])],
                )),
                _ => None,
            },
        }
    }
}

/// [`solve_node`] of `L::N` consecutive nodes at `nd` (all of fixity `fixed`, no contact), lane
/// by lane the operations of the scalar code in its order (no FMA), so the results are bit for
/// bit the same. Its four divisions per node are what the scalar solve waits on.
///
/// # Safety
/// The `L::N` nodes exist and nothing else accesses them.
#[inline(always)]
pub(crate) unsafe fn solve_lanes<L: Lanes>(
    nd: *mut Node,
    t: &NodeTerms<L>,
    mtol: f64,
    dt: f64,
    fixed: (bool, bool),
) {
    let q = nd as *mut f64;
    let mut head = [std::ptr::null::<f64>(); MAX_LANES];
    let mut tail = [std::ptr::null::<f64>(); MAX_LANES];
    let mut out = [std::ptr::null_mut::<f64>(); MAX_LANES];
    for l in 0..L::N {
        // SAFETY: (caller) node l exists; a Node is six f64 (`#[repr(C)]`)
        unsafe {
            head[l] = q.add(6 * l);
            out[l] = q.add(6 * l + 2);
            tail[l] = out[l];
        }
    }
    // SAFETY: as above
    let ([m, a, px, py], [_, _, fx, fy]) =
        unsafe { (L::gather_quads(&head), L::gather_quads(&tail)) };
    let (zero, one) = (L::splat(0.0), L::splat(1.0));
    let im = one.div(m);
    let (v0, v1) = (px.mul(im), py.mul(im));
    let heavy = m.gt(L::splat(mtol));
    let (f0, f1) = (L::select(heavy, fx, zero), L::select(heavy, fy, zero));
    // Forcing::solve_node
    let mdt = m.div(L::splat(dt));
    let [ws0, ws1] = t.wind_stress;
    let mut rx = mdt.mul(v0).add(f0).add(ws0.mul(a)).add(m.mul(t.tilt[0]));
    let mut ry = mdt.mul(v1).add(f1).add(ws1.mul(a)).add(m.mul(t.tilt[1]));
    let mut alpha = mdt;
    let beta = m.mul(t.coriolis);
    if let Some((k, [c0, c1])) = t.drag {
        let d = k.mul(a);
        alpha = alpha.add(d);
        rx = rx.add(d.mul(c0));
        ry = ry.add(d.mul(c1));
    }
    let (w0, w1) = match fixed {
        (false, false) => {
            let det = alpha.mul(alpha).add(beta.mul(beta));
            (
                alpha.mul(rx).add(beta.mul(ry)).div(det),
                alpha.mul(ry).sub(beta.mul(rx)).div(det),
            )
        }
        (true, false) => (zero, ry.div(alpha)),
        (false, true) => (rx.div(alpha), zero),
        (true, true) => (zero, zero),
    };
    // nodes without mass keep their values
    let pos = m.gt(zero);
    let new = [
        L::select(pos, w0, px),
        L::select(pos, w1, py),
        L::select(pos, w0.sub(v0), fx),
        L::select(pos, w1.sub(v1), fy),
    ];
    // SAFETY: as above
    unsafe { L::scatter_quads(&out, new) };
}

/// A run of a row's nodes of one fixity, solved `L::N` at a time; returns how many it solved (the
/// rest, fewer than `L::N`, take [`solve_node`]).
struct RowRun<'a> {
    nodes: &'a mut [Node],
    forcing: &'a Forcing,
    mtol: f64,
    dt: f64,
    fixed: (bool, bool),
}

impl Kernel for RowRun<'_> {
    type Output = usize;
    #[inline(always)]
    fn run<L: Lanes>(self) -> usize {
        if L::N == 1 {
            return 0;
        }
        let t = NodeTerms::<L>::uniform(self.forcing);
        let n = self.nodes.len() / L::N * L::N;
        let p = self.nodes.as_mut_ptr();
        for k in (0..n).step_by(L::N) {
            // SAFETY: nodes k..k + N are in the run, borrowed mutably
            unsafe { solve_lanes::<L>(p.add(k), &t, self.mtol, self.dt, self.fixed) };
        }
        n
    }
}

/// The quadratic B-spline's boundary-modified basis at the grid sides ([`Bspline2::fold_edge`]):
/// the ghost nodes' P2G sums folded into the side and next nodes, mass, area and momentum
/// (`MOM`) and internal force (`FORCE`); the ghosts are left empty. A node whose folded mass is
/// not positive (round-off of a sum that is `>= 0`) is emptied, so that the solve skips it. It
/// replaces a velocity mirror at the walls, whose first interior node lacked the ghost's share of
/// the internal force (calc 1, nu = 0, 4 points per cell: 6.7% -> 0.31%).
pub(crate) fn fold_edges<const MOM: bool, const FORCE: bool>(grid: &Grid, nodes: &mut [Node]) {
    Bspline2::for_each_edge(grid, |g, e, i| {
        let q = nodes[g];
        let fold =
            |q: f64, ne: &mut f64, ni: &mut f64| (*ne, *ni) = Bspline2::fold_edge(q, *ne, *ni);
        let (mut ne, mut ni) = (nodes[e], nodes[i]);
        if MOM {
            fold(q.m, &mut ne.m, &mut ni.m);
            fold(q.a, &mut ne.a, &mut ni.a);
            fold(q.px, &mut ne.px, &mut ni.px);
            fold(q.py, &mut ne.py, &mut ni.py);
        }
        if FORCE {
            fold(q.fx, &mut ne.fx, &mut ni.fx);
            fold(q.fy, &mut ne.fy, &mut ni.fy);
        }
        for nd in [&mut ne, &mut ni] {
            if !(nd.m > 0.0) {
                *nd = Node::default();
            }
        }
        nodes[e] = ne;
        nodes[i] = ni;
        let gh = &mut nodes[g];
        if MOM {
            (gh.m, gh.a, gh.px, gh.py) = (0.0, 0.0, 0.0, 0.0);
        }
        if FORCE {
            (gh.fx, gh.fy) = (0.0, 0.0);
        }
    });
}

/// After the solve, the ghosts' coefficients that make the uniform stencil of the G2P read the
/// boundary-modified field ([`Bspline2::ghost_coefficient`]): of `v^{n+1}` (`px, py`) and of its
/// increment (`fx, fy`).
pub(crate) fn extrapolate_edges(grid: &Grid, nodes: &mut [Node]) {
    Bspline2::for_each_edge(grid, |g, e, i| {
        let (ne, ni) = (nodes[e], nodes[i]);
        let gh = &mut nodes[g];
        gh.px = Bspline2::ghost_coefficient(ne.px, ni.px);
        gh.py = Bspline2::ghost_coefficient(ne.py, ni.py);
        gh.fx = Bspline2::ghost_coefficient(ne.fx, ni.fx);
        gh.fy = Bspline2::ghost_coefficient(ne.fy, ni.fy);
    });
}

/// [`fold_edges`] and [`extrapolate_edges`] of a second nodal field (USF, MUSL): `fold` the
/// re-mapped momentum, or extrapolate the velocity.
pub(crate) fn edges_g2(grid: &Grid, g2: &mut [[f64; 2]], fold: bool) {
    Bspline2::for_each_edge(grid, |g, e, i| {
        for c in 0..2 {
            if fold {
                (g2[e][c], g2[i][c]) = Bspline2::fold_edge(g2[g][c], g2[e][c], g2[i][c]);
                g2[g][c] = 0.0;
            } else {
                g2[g][c] = Bspline2::ghost_coefficient(g2[e][c], g2[i][c]);
            }
        }
    });
}

/// `n` nodes at zero (`Node::default()`), allocated zeroed: the operating system maps the pages
/// when they are first written, so node rows that no point reaches take no memory (a basin's grid
/// around a floe) and building the model writes nothing.
pub(crate) fn zeroed_nodes(n: usize) -> Vec<Node> {
    if n == 0 {
        return Vec::new();
    }
    let layout = std::alloc::Layout::array::<Node>(n).expect("grid size fits in memory");
    // SAFETY: the layout's size is not zero; `Node` is six `f64` (repr(C)), whose all-zero bit
    // pattern is `Node::default()`; the pointer comes from the global allocator with the layout
    // that `Vec<Node>` of capacity `n` frees with
    unsafe {
        let p = std::alloc::alloc_zeroed(layout) as *mut Node;
        if p.is_null() {
            std::alloc::handle_alloc_error(layout);
        }
        Vec::from_raw_parts(p, n, n)
    }
}

/// Zeroes the nodes of `rect` in `nodes` (rows of `rl` nodes), in chunks over the team: whole
/// rows at once where it spans them, else row by row.
pub(crate) fn clear_rect(team: Option<&Team>, nodes: &mut [Node], rect: NodeRect, rl: usize) {
    let ((r0, r1), (c0, c1)) = (rect.rows, rect.cols);
    if r0 >= r1 || c0 >= c1 {
        return;
    }
    let nodes = &mut nodes[r0 * rl..r1 * rl];
    if (c0, c1) == (0, rl) {
        chunks_mut(team, nodes, 4096, |_, c| zero_nodes(c));
    } else {
        chunks_mut(team, nodes, rl, |_, r| zero_nodes(&mut r[c0..c1]));
    }
}

/// Sets the nodes to `Node::default()` (all fields 0.0) as one `memset`, which takes the widest
/// stores the CPU has.
fn zero_nodes(nodes: &mut [Node]) {
    // SAFETY: `Node` is six `f64` and nothing else (repr(C)); the all-zero bit pattern is 0.0 in
    // every field, which is `Node::default()`
    unsafe { std::ptr::write_bytes(nodes.as_mut_ptr(), 0, nodes.len()) };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpm::simd::simd_level;

    struct Solve<'a>(&'a mut [Node], &'a Forcing, f64, f64, (bool, bool));

    impl Kernel for Solve<'_> {
        type Output = ();
        #[inline(always)]
        fn run<L: Lanes>(self) {
            let t = NodeTerms::<L>::uniform(self.1);
            for c in self.0.chunks_exact_mut(L::N) {
                // SAFETY: N nodes, borrowed mutably
                unsafe { solve_lanes::<L>(c.as_mut_ptr(), &t, self.2, self.3, self.4) };
            }
        }
    }

    #[test]
    fn lanes_solve_matches_the_scalar_node_solve_bitwise() {
        let mut r = 0x9e37_79b9_7f4a_7c15u64;
        let mut u = move || {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            (r >> 11) as f64 / (1u64 << 53) as f64
        };
        let mtol = 0.3;
        // every third node empty, some below the mass guard, masses over six decades
        let nodes: Vec<Node> = (0..64)
            .map(|k| Node {
                m: match k % 6 {
                    0 | 3 => 0.0,
                    1 => mtol * u(),
                    _ => 10f64.powf(6.0 * u() - 1.0),
                },
                a: u(),
                px: u() - 0.5,
                py: 1e3 * (u() - 0.5),
                fx: u() - 0.5,
                fy: 1e-3 * (u() - 0.5),
            })
            .collect();
        let forcings = [
            Forcing::NONE,
            Forcing {
                wind_stress: [0.03, -0.05],
                water: Some(WaterDrag::Linear { k: 5.5 }),
                current: [0.01, -0.02],
                coriolis: 1.46e-4,
                tilt_accel: [1e-5, 2e-6],
            },
        ];
        for forcing in &forcings {
            for fixed in [(false, false), (true, false), (false, true), (true, true)] {
                for dt in [0.7, 3.3e4] {
                    let mut scalar = nodes.clone();
                    scalar
                        .iter_mut()
                        .for_each(|nd| solve_node(nd, forcing, mtol, dt, fixed, None));
                    assert!(scalar.iter().zip(&nodes).any(|(s, n)| s.px != n.px));
                    for level in [Simd::Off, Simd::Avx2, Simd::Avx512] {
                        if level > simd_level() {
                            continue;
                        }
                        let mut v = nodes.clone();
                        dispatch(level, Solve(&mut v, forcing, mtol, dt, fixed));
                        for (k, (s, v)) in scalar.iter().zip(&v).enumerate() {
                            let bits =
                                |n: &Node| [n.m, n.a, n.px, n.py, n.fx, n.fy].map(f64::to_bits);
                            assert_eq!(bits(s), bits(v), "{level:?} node {k}, {fixed:?}, dt {dt}");
                        }
                    }
                }
            }
        }
    }
}
