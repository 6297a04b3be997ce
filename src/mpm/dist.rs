//! Domain decomposition over ranks (`mpirun -np N seaice run`, feature `mpi`): slabs of bands,
//! with the serial run's answers bit for bit.
//!
//! The points are sorted into bands of `band_rows` node rows (`mpm::bands`), and `band_rows` does
//! not depend on the number of threads or ranks. Rank `r` owns the bands `ranges[r]..ranges[r+1]`
//! (a slab of node rows) and the points in them, stored in the order the serial sort gives them:
//! the global storage order is the ranks' points one rank after another. It keeps the grid rows
//! of its slab and the `N - 1` rows above it that its last band's stencils reach (`N`: the
//! stencil's width), the halo.
//!
//! Why the sums are the serial ones:
//! - P2G. A node row of band `b` takes terms from the points of bands `b - 1` and `b` only
//!   (`band_rows >= N - 1`), and the serial P2G adds the even band's terms first, then the odd
//!   one's (`mpm::bands::over_bands_ordered`). So the halo rows `H` between two slabs (the first
//!   `N - 1` rows of the upper slab's first band) are summed in two stages: after the even bands,
//!   the rank of the even band next to `H` sends its partial sums of `H` to the rank of the odd
//!   band, which adds its odd band's terms on top (`Dist::halo_after_even`) and returns the
//!   finished rows (`Dist::halo_after_odd`). Every other node of a slab takes terms of its own
//!   rank's points only, in the serial order.
//! - The grid update is node by node: each rank solves its slab and halo rows.
//! - G2P reads the stencils of a rank's own points, all in its slab and halo.
//! - The stable step: the largest point speed by a max-reduction (exact), and the column window
//!   by a min/max-reduction of the positions.
//! - The sort (`dist::sort`): points that leave a slab go to the rank of their new band, the
//!   received points placed in the order of their old global positions (the sending ranks' order),
//!   then the serial sort's stable permutation, which, restricted to one slab, is the same.
//!
//! Points are never lost or duplicated: after every exchange of points the count, the sum and
//! the sum of squares of the point ids and the sum of the bit patterns of the point masses (all
//! exact integer sums, wrapping) over the ranks are compared with the totals before it.
//! Outputs are gathered to rank 0 in the global order ([`Dist::gather_points`],
//! [`Dist::gather_nodes`]), so every figure summed over points is summed in the serial order.
//!
//! Load balance: the slab edges are placed at equal shares of the points' cost ([`point_cost`]),
//! and placed again at a sort when the most loaded rank exceeds the mean by [`REBALANCE_ABOVE`].

use super::bands::Bands;
use super::grid::{Grid, Node};
use super::particles::Particles;
use super::points::BandOut;
use super::shape::{Bspline2, Gimp, Linear, Shape, ShapeKind};
use super::solver::{Mpm, MpmError, UpdateOrder};
use crate::material::{Crack, MAX_CRACKS};
use crate::tensor::Sym2;
use std::borrow::Cow;
use std::sync::Arc;

/// The collectives a decomposed run needs (an MPI world's, `mpm::dist_mpi`; or a test double).
/// Every rank calls each method at the same point of the run.
pub trait Comm: std::fmt::Debug + Send + Sync {
    fn rank(&self) -> usize;
    fn size(&self) -> usize;
    /// Element-wise maximum over the ranks, in place.
    fn max_f64(&self, v: &mut [f64]);
    /// Element-wise sum over the ranks, in place (wrapping).
    fn sum_u64(&self, v: &mut [u64]);
    /// Sends `send[d]` to rank `d` (one buffer per rank, empty for none); returns the buffers
    /// sent to this rank, by source rank.
    fn exchange(&self, send: &[Vec<f64>]) -> Vec<Vec<f64>>;
    /// Point to point: sends each `(rank, buffer)` of `send` and receives, for each
    /// `(rank, len)` of `recv`, `len` values from that rank (in `recv`'s order); every message
    /// has its matching call on the other rank.
    fn neighbours(&self, send: &[(usize, Vec<f64>)], recv: &[(usize, usize)]) -> Vec<Vec<f64>>;
    /// On rank 0: every rank's `v`, in rank order; `None` on the others.
    fn gather_f64(&self, v: &[f64]) -> Option<Vec<Vec<f64>>>;
}

/// Cost of a point with cracks relative to an uncracked one in the slabs' balance, the order of
/// magnitude measured (validation/scaling.md): a cracked point's step (the scalar decohesive
/// return mapping) about 1.5 us, an uncracked one in the lanes about 0.02-0.03 us.
pub const CRACKED_COST: u64 = 50;

/// Slab edges are placed again when the most loaded rank's cost exceeds the mean by this factor.
pub const REBALANCE_ABOVE: f64 = 1.10;

/// Steps between two checks of the balance when no point changes its band.
pub const BALANCE_EVERY: u64 = 64;

/// The balance cost of point `k`.
#[inline]
pub fn point_cost(p: &Particles, k: usize) -> u64 {
    if p.n_cracks[k] > 0 { CRACKED_COST } else { 1 }
}

/// `f64`s per point in a message ([`encode`]).
pub const POINT_F64S: usize = 11 + 3 + 1 + 6 * MAX_CRACKS + 2;

/// Appends point `k` of `p` to `out` ([`POINT_F64S`] values; integers are exact in `f64`).
pub fn encode(p: &Particles, k: usize, out: &mut Vec<f64>) {
    out.extend_from_slice(&[
        p.x[k],
        p.y[k],
        p.vx[k],
        p.vy[k],
        p.mass[k],
        p.area[k],
        p.thick[k],
        p.conc[k],
        p.len[k],
        p.half_width_x[k],
        p.half_width_y[k],
    ]);
    let s = p.stress[k];
    out.extend_from_slice(&[s.xx, s.yy, s.xy, p.n_cracks[k] as f64]);
    for c in &p.cracks[k] {
        out.extend_from_slice(&[
            c.angle,
            c.un,
            c.ut,
            c.broken as u8 as f64,
            c.dissipation,
            c.uc,
        ]);
    }
    out.extend_from_slice(&[p.mat[k] as f64, p.id[k] as f64]);
}

/// Appends the points of `buf` (written by [`encode`]) to `p`.
pub fn decode(buf: &[f64], p: &mut Particles) {
    for v in buf.chunks_exact(POINT_F64S) {
        p.x.push(v[0]);
        p.y.push(v[1]);
        p.vx.push(v[2]);
        p.vy.push(v[3]);
        p.mass.push(v[4]);
        p.area.push(v[5]);
        p.thick.push(v[6]);
        p.conc.push(v[7]);
        p.len.push(v[8]);
        p.half_width_x.push(v[9]);
        p.half_width_y.push(v[10]);
        p.stress.push(Sym2 {
            xx: v[11],
            yy: v[12],
            xy: v[13],
        });
        p.n_cracks.push(v[14] as u8);
        let mut cr = [Crack::default(); MAX_CRACKS];
        for (i, c) in cr.iter_mut().enumerate() {
            let w = &v[15 + 6 * i..21 + 6 * i];
            c.angle = w[0];
            c.un = w[1];
            c.ut = w[2];
            c.broken = w[3] != 0.0;
            c.dissipation = w[4];
            c.uc = w[5];
        }
        p.cracks.push(cr);
        let t = 15 + 6 * MAX_CRACKS;
        p.mat.push(v[t] as u16);
        p.id.push(v[t + 1] as u32);
    }
}

/// The exact check sums of a set of points: count, sum and sum of squares of the ids, sum of the
/// masses' bit patterns (wrapping; independent of the order).
fn check_sums(p: &Particles) -> [u64; 4] {
    let mut s = [p.len() as u64, 0, 0, 0];
    for k in 0..p.len() {
        let id = p.id[k] as u64;
        s[1] = s[1].wrapping_add(id);
        s[2] = s[2].wrapping_add(id.wrapping_mul(id));
        s[3] = s[3].wrapping_add(p.mass[k].to_bits());
    }
    s
}

/// A model's share of a decomposed run.
#[derive(Debug, Clone)]
pub struct Dist {
    pub(crate) comm: Arc<dyn Comm>,
    /// First band of each rank, then the band count (`ranks + 1` entries).
    pub ranges: Vec<usize>,
    /// [`check_sums`] over all ranks.
    totals: [u64; 4],
    /// The first sort has split the points.
    pub(crate) started: bool,
    /// The next step checks the balance ([`BALANCE_EVERY`]).
    pub(crate) balance_due: bool,
    /// The cost imbalance (most loaded rank's cost over the mean) after the last balance check,
    /// and the largest of the run.
    pub imbalance: f64,
    pub imbalance_max: f64,
    /// Times the slab edges were placed again.
    pub rebalances: u64,
    /// Exchanges of points (sorts) and of halo rows, and the wall time (s) of all the
    /// communication (halo rows, points, reductions; not the gathers of outputs).
    pub point_exchanges: u64,
    pub halo_exchanges: u64,
    pub comm_seconds: f64,
}

impl Dist {
    /// A run over `comm`'s ranks; the bands are split at the first sort.
    pub fn new(comm: Arc<dyn Comm>) -> Dist {
        Dist {
            comm,
            ranges: Vec::new(),
            totals: [0; 4],
            started: false,
            balance_due: false,
            imbalance: 1.0,
            imbalance_max: 1.0,
            rebalances: 0,
            point_exchanges: 0,
            halo_exchanges: 0,
            comm_seconds: 0.0,
        }
    }

    pub fn rank(&self) -> usize {
        self.comm.rank()
    }

    pub fn size(&self) -> usize {
        self.comm.size()
    }

    /// The rank owning band `b`.
    fn owner(&self, b: usize) -> usize {
        self.ranges[1..].partition_point(|&s| s <= b)
    }

    /// This rank's bands.
    pub fn my_bands(&self) -> (usize, usize) {
        let r = self.rank();
        (self.ranges[r], self.ranges[r + 1])
    }

    /// The node rows this rank sums and solves: its slab and the `n - 1` halo rows above it.
    pub fn slab_rows(&self, band_rows: usize, n: usize, rows: usize) -> (usize, usize) {
        let (b0, b1) = self.my_bands();
        (
            (b0 * band_rows).min(rows),
            (b1 * band_rows + n - 1).min(rows),
        )
    }

    /// The node rows this rank owns (its slab), whose values it gives to outputs.
    fn owned_rows(&self, band_rows: usize, rows: usize) -> (usize, usize) {
        let (b0, b1) = self.my_bands();
        let last = self.rank() + 1 == self.size();
        (
            (b0 * band_rows).min(rows),
            if last {
                rows
            } else {
                (b1 * band_rows).min(rows)
            },
        )
    }

    /// Element-wise maximum over the ranks (timed).
    pub fn max_f64(&mut self, v: &mut [f64]) {
        let t = std::time::Instant::now();
        self.comm.max_f64(v);
        self.comm_seconds += t.elapsed().as_secs_f64();
    }

    /// Element-wise sum over the ranks (timed).
    pub fn sum_u64(&mut self, v: &mut [u64]) {
        let t = std::time::Instant::now();
        self.comm.sum_u64(v);
        self.comm_seconds += t.elapsed().as_secs_f64();
    }

    /// Points over all ranks.
    pub fn global_len(&self) -> usize {
        self.totals[0] as usize
    }

    /// Sets the check totals from the points of every rank (at the start, after a resume, after
    /// points left the grid and were removed, which no exchange did).
    pub fn recount(&mut self, p: &Particles) {
        let mut s = check_sums(p);
        self.sum_u64(&mut s);
        self.totals = s;
    }

    /// Compares the points of all ranks with the totals: none lost or duplicated.
    fn check(&mut self, p: &Particles, what: &str) -> Result<(), String> {
        let mut s = check_sums(p);
        self.sum_u64(&mut s);
        if s != self.totals {
            return Err(format!(
                "MPI: the points' check sums after {what} ({} points, id sums {}, {}, mass bits {}) differ from the {} points before: a point was lost or duplicated",
                s[0], s[1], s[2], s[3], self.totals[0]
            ));
        }
        Ok(())
    }

    /// The slab edges for band costs `cost` (summed over ranks): the first band of rank `r` where
    /// the cost before it reaches `r / ranks` of the total; every rank at least one band.
    fn balance(cost: &[u64], ranks: usize) -> Vec<usize> {
        let nb = cost.len();
        let total: u128 = cost.iter().map(|&c| c as u128).sum();
        let mut ranges = vec![0; ranks + 1];
        ranges[ranks] = nb;
        let (mut b, mut before) = (0usize, 0u128);
        for r in 1..ranks {
            let target = total * r as u128 / ranks as u128;
            while b < nb && before + (cost[b] as u128) <= target {
                before += cost[b] as u128;
                b += 1;
            }
            // the band that crosses the target goes to the rank whose share it ends closer to
            if b < nb && before < target && before + cost[b] as u128 - target < target - before {
                before += cost[b] as u128;
                b += 1;
            }
            let lo = ranges[r - 1] + 1;
            let hi = nb - (ranks - r);
            let e = b.clamp(lo, hi);
            while b < e {
                before += cost[b] as u128;
                b += 1;
            }
            while b > e {
                b -= 1;
                before -= cost[b] as u128;
            }
            ranges[r] = e;
        }
        ranges
    }

    /// Most loaded rank's cost over the mean, for slab edges `ranges`.
    fn imbalance_of(cost: &[u64], ranges: &[usize]) -> f64 {
        let ranks = ranges.len() - 1;
        let total: u64 = cost.iter().sum();
        if total == 0 {
            return 1.0;
        }
        let most = (0..ranks)
            .map(|r| cost[ranges[r]..ranges[r + 1]].iter().sum::<u64>())
            .max()
            .unwrap_or(0);
        most as f64 * ranks as f64 / total as f64
    }

    /// Rows `[r0, r1)`, columns `cols` of `nodes` as `f64`s.
    fn rows_out(
        nodes: &[Node],
        rl: usize,
        (r0, r1): (usize, usize),
        cols: (usize, usize),
    ) -> Vec<f64> {
        let mut v = Vec::with_capacity((r1 - r0) * (cols.1 - cols.0) * 6);
        for j in r0..r1 {
            for n in &nodes[j * rl + cols.0..j * rl + cols.1] {
                v.extend_from_slice(&[n.m, n.a, n.px, n.py, n.fx, n.fy]);
            }
        }
        v
    }

    /// Writes `v` ([`Dist::rows_out`]'s) into rows `[r0, r1)`, columns `cols` of `nodes`.
    fn rows_in(
        nodes: &mut [Node],
        rl: usize,
        (r0, r1): (usize, usize),
        cols: (usize, usize),
        v: &[f64],
    ) {
        let mut it = v.chunks_exact(6);
        for j in r0..r1 {
            for n in &mut nodes[j * rl + cols.0..j * rl + cols.1] {
                let w = it.next().expect("halo message of the rows' size");
                *n = Node {
                    m: w[0],
                    a: w[1],
                    px: w[2],
                    py: w[3],
                    fx: w[4],
                    fy: w[5],
                };
            }
        }
    }

    /// The halo boundaries this rank takes part in: `(band, even_owner, odd_owner, rows)`, the
    /// first band of each upper slab, its rows `[b br, b br + n - 1)`.
    fn boundaries(
        &self,
        band_rows: usize,
        n: usize,
        rows: usize,
    ) -> Vec<(usize, usize, usize, (usize, usize))> {
        let me = self.rank();
        (1..self.size())
            .filter(|&r| r == me || r == me + 1)
            .filter_map(|r| {
                let b = self.ranges[r];
                let rr = ((b * band_rows).min(rows), (b * band_rows + n - 1).min(rows));
                if rr.0 >= rr.1 {
                    return None;
                }
                // band b - 1 is rank r - 1's, band b rank r's
                let (even, odd) = if (b - 1).is_multiple_of(2) {
                    (r - 1, r)
                } else {
                    (r, r - 1)
                };
                Some((b, even, odd, rr))
            })
            .collect()
    }

    /// One stage of the halo: every rank that is `from` of a boundary sends its halo rows to the
    /// boundary's `to`, which overwrites its own with them.
    fn halo_stage(
        &mut self,
        nodes: &mut [Node],
        rl: usize,
        band_rows: usize,
        n: usize,
        cols: (usize, usize),
        even_to_odd: bool,
    ) {
        let t = std::time::Instant::now();
        let rows = nodes.len() / rl;
        let me = self.rank();
        let bs = self.boundaries(band_rows, n, rows);
        // the halos' sizes are known on both sides: rows times the window's columns
        let (mut send, mut recv, mut into) = (Vec::new(), Vec::new(), Vec::new());
        for &(_, even, odd, rr) in &bs {
            let (from, to) = if even_to_odd {
                (even, odd)
            } else {
                (odd, even)
            };
            if from == me {
                send.push((to, Self::rows_out(nodes, rl, rr, cols)));
            } else if to == me {
                recv.push((from, (rr.1 - rr.0) * (cols.1 - cols.0) * 6));
                into.push(rr);
            }
        }
        let got = self.comm.neighbours(&send, &recv);
        for (rr, v) in into.iter().zip(&got) {
            Self::rows_in(nodes, rl, *rr, cols, v);
        }
        self.halo_exchanges += 1;
        self.comm_seconds += t.elapsed().as_secs_f64();
    }

    /// After the even bands' P2G: the partial sums of each halo to the rank of its odd band.
    pub(crate) fn halo_after_even(
        &mut self,
        nodes: &mut [Node],
        rl: usize,
        band_rows: usize,
        n: usize,
        cols: (usize, usize),
    ) {
        self.halo_stage(nodes, rl, band_rows, n, cols, true);
    }

    /// After the odd bands' P2G: the finished halo rows back to the rank of the even band.
    pub(crate) fn halo_after_odd(
        &mut self,
        nodes: &mut [Node],
        rl: usize,
        band_rows: usize,
        n: usize,
        cols: (usize, usize),
    ) {
        self.halo_stage(nodes, rl, band_rows, n, cols, false);
    }

    /// The end of a step's phases on every rank: the largest squared speed, whether a point
    /// moved out of its band or window, and the points that left the grid, over all ranks; an
    /// error on every rank if one failed (the failing rank reports its own fault).
    pub(crate) fn agree(
        &mut self,
        r: Result<BandOut, BandOut>,
        step: u64,
    ) -> Result<Result<BandOut, BandOut>, MpmError> {
        let failed = r.is_err();
        let o = match &r {
            Ok(o) | Err(o) => o,
        };
        let me = self.rank();
        let mut m = [
            o.vmax,
            o.moved as u8 as f64,
            if failed { (me + 1) as f64 } else { 0.0 },
            o.n_out as f64,
        ];
        // one reduction: whether points left the grid is enough (their count follows from
        // `recount` after the removal)
        self.max_f64(&mut m);
        if m[2] > 0.0 && !failed {
            return Err(MpmError::Setup(format!(
                "MPI: rank {} failed in step {step} (its error is on its standard error); rank {me} stopped with it",
                m[2] as usize - 1
            )));
        }
        Ok(r.map(|mut o| {
            o.vmax = m[0];
            o.moved = m[1] > 0.0;
            o.n_out = m[3] as usize;
            o
        }))
    }

    /// On rank 0: the points of all ranks in the global (serial) order; `None` on the others.
    pub fn gather_points(&self, p: &Particles) -> Option<Particles> {
        let mut buf = Vec::with_capacity(p.len() * POINT_F64S);
        for k in 0..p.len() {
            encode(p, k, &mut buf);
        }
        let parts = self.comm.gather_f64(&buf)?;
        let mut all = Particles::default();
        all.reserve(parts.iter().map(|v| v.len() / POINT_F64S).sum());
        for v in &parts {
            decode(v, &mut all);
        }
        Some(all)
    }

    /// On rank 0: the grid's nodes, each row from the rank owning it; `None` on the others.
    pub fn gather_nodes(&self, nodes: &[Node], grid: &Grid, band_rows: usize) -> Option<Vec<Node>> {
        let rl = grid.row_len();
        let rows = grid.rows();
        let own = self.owned_rows(band_rows, rows);
        let parts = self
            .comm
            .gather_f64(&Self::rows_out(nodes, rl, own, (0, rl)))?;
        let mut all = vec![Node::default(); nodes.len()];
        let mut r0 = 0;
        for v in &parts {
            let r1 = r0 + v.len() / (6 * rl);
            Self::rows_in(&mut all, rl, (r0, r1), (0, rl), v);
            r0 = r1;
        }
        Some(all)
    }
}

/// The sort of a decomposed run, in place of [`Bands::sort`]: the serial sort's result on this
/// rank's slab. The first call splits the points (every rank holds all of them, as set up):
/// the serial sort, the slab edges by cost, each rank keeps its own. Later calls exchange the
/// points that left their slab ([`Dist`] explains the order) and check that none was lost.
#[allow(clippy::too_many_arguments)]
pub(crate) fn sort<S: Shape>(
    d: &mut Dist,
    bands: &mut Bands,
    grid: &Grid,
    p: &mut Particles,
    first: bool,
    sorts: &mut u64,
    window: bool,
) -> Result<(), String> {
    let check_balance = std::mem::take(&mut d.balance_due);
    let nb = bands.count();
    let per_band = (bands.band_rows * grid.row_len()) as u32;
    let ranks = d.size();
    let band_of =
        |p: &Particles, k: usize| (Bands::stencil_key::<S>(grid, p, k) / per_band) as usize;
    if !d.started {
        if nb < ranks {
            return Err(format!(
                "MPI: {ranks} ranks for {nb} bands of {} node rows: at most {nb} ranks for this grid",
                bands.band_rows
            ));
        }
        // every rank holds every point: the serial sort, then each keeps its slab
        d.totals = check_sums(p);
        bands.sort::<S>(grid, p, first, sorts);
        let mut cost = vec![0u64; nb];
        for k in 0..p.len() {
            cost[band_of(p, k)] += point_cost(p, k);
        }
        d.ranges = Dist::balance(&cost, ranks);
        d.imbalance = Dist::imbalance_of(&cost, &d.ranges);
        d.imbalance_max = d.imbalance;
        let (b0, b1) = d.my_bands();
        let keep: Vec<bool> = (0..p.len())
            .map(|k| (b0..b1).contains(&band_of(p, k)))
            .collect();
        p.retain(&keep);
        d.started = true;
        d.check(p, "the split into slabs")?;
        // this rank's band offsets and pieces (no reordering)
        let mut none = *sorts;
        bands.sort_slab::<S>(grid, p, false, &mut none);
    } else {
        let t = std::time::Instant::now();
        let n = p.len();
        let band: Vec<usize> = (0..n).map(|k| band_of(p, k)).collect();
        // the balance, from the points' new bands
        if check_balance {
            let mut cost = vec![0u64; nb];
            for k in 0..n {
                cost[band[k]] += point_cost(p, k);
            }
            d.comm.sum_u64(&mut cost);
            d.imbalance = Dist::imbalance_of(&cost, &d.ranges);
            if d.imbalance > REBALANCE_ABOVE {
                let ranges = Dist::balance(&cost, ranks);
                if ranges != d.ranges {
                    d.ranges = ranges;
                    d.rebalances += 1;
                    d.imbalance = Dist::imbalance_of(&cost, &d.ranges);
                }
            }
            d.imbalance_max = d.imbalance_max.max(d.imbalance);
        }
        // whether the global order is sorted by band: each rank's, and across the ranks' edges
        let local_sorted = band.windows(2).all(|w| w[0] <= w[1]);
        let mine = [
            n as f64,
            band.first().map_or(0.0, |&b| b as f64),
            band.last().map_or(0.0, |&b| b as f64),
            local_sorted as u8 as f64,
        ];
        let all = d.comm.exchange(&vec![mine.to_vec(); ranks]);
        let mut sorted = true;
        let mut last: Option<f64> = None;
        for v in &all {
            sorted &= v[3] != 0.0;
            if v[0] > 0.0 {
                if last.is_some_and(|l| l > v[1]) {
                    sorted = false;
                }
                last = Some(v[2]);
            }
        }
        // the points that left the slab, to their band's rank, in order
        let me = d.rank();
        let mut send = vec![Vec::new(); ranks];
        let mut keep = vec![true; n];
        for k in 0..n {
            let o = d.owner(band[k]);
            if o != me {
                encode(p, k, &mut send[o]);
                keep[k] = false;
            }
        }
        let recv = d.comm.exchange(&send);
        if keep.iter().any(|&k| !k) || recv.iter().any(|v| !v.is_empty()) {
            p.retain(&keep);
            // the received points of lower ranks before this rank's, of higher ranks after
            let mut all = Particles::default();
            for v in &recv[..me] {
                decode(v, &mut all);
            }
            append(&mut all, p);
            for v in &recv[me + 1..] {
                decode(v, &mut all);
            }
            *p = all;
        }
        d.point_exchanges += 1;
        d.check(p, "an exchange of points")?;
        d.comm_seconds += t.elapsed().as_secs_f64();
        // the serial sort's permutation (stable, by band or by stencil node; the same `sorts`
        // count on every rank), and this rank's band offsets, pieces and window
        bands.sort_slab::<S>(grid, p, !sorted, sorts);
    }
    if !window {
        return Ok(());
    }
    // the column window over all ranks' points: the union of the ranks' windows (each edge of
    // [`Bands::window`] is monotone in the extreme point's column, so this is the window of all)
    let rl = grid.row_len();
    let (lo, hi) = if p.is_empty() {
        (rl, 0)
    } else {
        Bands::window::<S>(grid, p)
    };
    let mut w = [-(lo as f64), hi as f64];
    d.max_f64(&mut w);
    bands.cols = if -w[0] > w[1] {
        (0, rl)
    } else {
        (-w[0] as usize, w[1] as usize)
    };
    Ok(())
}

impl Mpm {
    /// Makes this model rank `comm.rank()`'s share of a run over `comm.size()` ranks, before
    /// its first step (every rank builds the same model from the scene; the first step's sort
    /// splits the points). Built for the USL scheme with linear or GIMP shape functions.
    pub fn distribute(&mut self, comm: Arc<dyn Comm>) -> Result<(), MpmError> {
        let ranks = comm.size();
        let refuse = |what: String| {
            Err(MpmError::Setup(format!(
                "MPI ({ranks} ranks): {what}; run it on one rank (without mpirun)"
            )))
        };
        if self.cfg.order != UpdateOrder::Usl {
            return refuse(format!(
                "solver.update = \"{}\" is not decomposed (only \"usl\")",
                format!("{:?}", self.cfg.order).to_lowercase()
            ));
        }
        if !matches!(self.cfg.shape, ShapeKind::Linear | ShapeKind::Gimp) {
            return refuse(format!(
                "solver.shape = \"{}\" is not decomposed (only \"linear\" and \"gimp\")",
                self.cfg.shape.name()
            ));
        }
        if self.counters.steps > 0 || self.dist.is_some() {
            return refuse("the model has stepped already".into());
        }
        self.dist = Some(Dist::new(comm));
        self.needs_sort = true;
        Ok(())
    }

    /// Resumes a decomposed run from this rank's checkpoint (restored into the model) and the
    /// slab edges of the run's slabs file: checks the ranks' number and that every rank's
    /// file is of the same step.
    pub fn resume_slabs(&mut self, ranges: Vec<usize>) -> Result<(), MpmError> {
        let (steps, nb) = (self.counters.steps, self.bands.count());
        let Some(d) = self.dist.as_mut() else {
            return Err(MpmError::Setup("MPI: slabs without ranks".into()));
        };
        let n = ranges.len() - 1;
        if n != d.size() || ranges[n] != nb {
            return Err(MpmError::Setup(format!(
                "MPI: the checkpoint is of {n} ranks over {} bands, this run has {} ranks over {nb}: resume with `mpirun -np {n}`",
                ranges[n],
                d.size()
            )));
        }
        d.ranges = ranges;
        d.started = true;
        d.recount(&self.particles);
        let mut s = [steps as f64, -(steps as f64)];
        d.max_f64(&mut s);
        if s[0] != -s[1] {
            return Err(MpmError::Setup(format!(
                "MPI: the ranks' checkpoint files are of different steps ({} to {}): they were not written together",
                -s[1], s[0]
            )));
        }
        Ok(())
    }

    /// Whether `flag` is set on any rank (a collective call in a decomposed run).
    pub fn any_rank(&self, flag: bool) -> bool {
        match &self.dist {
            Some(d) => {
                let mut v = [flag as u8 as f64];
                d.comm.max_f64(&mut v);
                v[0] > 0.0
            }
            None => flag,
        }
    }

    /// The decomposition of this model's run, if it is one rank's share.
    pub fn dist(&self) -> Option<&Dist> {
        self.dist.as_ref()
    }

    /// Whether this process writes the outputs: rank 0, or a whole model.
    pub fn is_root(&self) -> bool {
        self.dist.as_ref().is_none_or(|d| d.rank() == 0)
    }

    /// The points `p` of this model's kind (its own, or a copy of them) of all ranks in the
    /// serial order: on rank 0 gathered (a collective call), on the other ranks `None`; `p`
    /// itself for a whole model or before the points were split (every rank holds all).
    pub fn all_points<'a>(&self, p: &'a Particles) -> Option<Cow<'a, Particles>> {
        match &self.dist {
            Some(d) if d.started => d.gather_points(p).map(Cow::Owned),
            Some(d) if d.rank() != 0 => None,
            _ => Some(Cow::Borrowed(p)),
        }
    }

    /// The nodes after the last step (as [`Mpm::nodes`]), gathered as [`Mpm::all_points`].
    pub fn all_nodes(&self) -> Option<Cow<'_, [Node]>> {
        match &self.dist {
            Some(d) if d.started => d
                .gather_nodes(&self.nodes, &self.grid, self.bands.band_rows)
                .map(Cow::Owned),
            Some(d) if d.rank() != 0 => None,
            _ => Some(Cow::Borrowed(&self.nodes)),
        }
    }

    /// Ends a decomposed run (a collective call): rank 0's model becomes the whole model (all
    /// points in the serial order, all nodes), the others' hold no point. Returns the
    /// decomposition's record.
    pub fn collect(&mut self) -> Option<Dist> {
        let d = self.dist.as_ref()?;
        if !d.started {
            return self.dist.take();
        }
        let p = d.gather_points(&self.particles);
        let nodes = d.gather_nodes(&self.nodes, &self.grid, self.bands.band_rows);
        let d = self.dist.take();
        match (p, nodes) {
            (Some(p), Some(nodes)) => {
                self.particles = p;
                self.nodes = nodes;
            }
            _ => self.particles = Particles::default(),
        }
        let mut sorts = self.counters.sorts;
        let (b, g, p) = (&mut self.bands, &self.grid, &mut self.particles);
        with_shape_slab(self.cfg.shape, b, g, p, &mut sorts);
        self.needs_sort = true;
        d
    }
}

/// [`Bands::sort_slab`] without a permutation (the band offsets of points in band order).
fn with_shape_slab(kind: ShapeKind, b: &mut Bands, g: &Grid, p: &mut Particles, sorts: &mut u64) {
    match kind {
        ShapeKind::Linear => b.sort_slab::<Linear>(g, p, false, sorts),
        ShapeKind::Gimp => b.sort_slab::<Gimp>(g, p, false, sorts),
        ShapeKind::Bspline2 => b.sort_slab::<Bspline2>(g, p, false, sorts),
    }
}

/// Appends the points of `src` to `acc`.
fn append(acc: &mut Particles, src: &Particles) {
    macro_rules! ap {
        ($($f:ident),*) => { $( acc.$f.extend_from_slice(&src.$f); )* };
    }
    ap!(
        x,
        y,
        vx,
        vy,
        mass,
        area,
        thick,
        conc,
        len,
        half_width_x,
        half_width_y,
        stress,
        n_cracks,
        cracks,
        mat,
        id
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn balance_gives_every_rank_a_band_and_equal_shares() {
        let cost = vec![1u64; 64];
        for ranks in 1..=8 {
            let r = Dist::balance(&cost, ranks);
            assert_eq!(r.len(), ranks + 1);
            assert!(r.windows(2).all(|w| w[0] < w[1]), "{r:?}");
            assert!(
                Dist::imbalance_of(&cost, &r) <= 1.0 + ranks as f64 / 64.0,
                "{r:?}"
            );
        }
        // the cost all in the last bands: the ranks still get a band each
        let mut c = vec![0u64; 10];
        c[9] = 100;
        let r = Dist::balance(&c, 4);
        assert_eq!(r, vec![0, 7, 8, 9, 10]);
        // cracked points weigh more
        let mut c = vec![1u64; 8];
        c[0] = 7;
        let r = Dist::balance(&c, 2);
        assert_eq!(r, vec![0, 1, 8]);
    }

    #[test]
    fn points_survive_encoding() {
        let s = crate::scene::load_scene(
            std::path::Path::new("mpm/bench-block.toml"),
            &["grid.cell=0.1".to_string()],
        )
        .unwrap();
        let mut p = s.particles.clone();
        p.n_cracks[1] = 1;
        p.cracks[1][0].un = 0.25;
        p.cracks[1][0].broken = true;
        p.vx[2] = -1.5e-3;
        let mut buf = Vec::new();
        for k in 0..p.len() {
            encode(&p, k, &mut buf);
        }
        let mut q = Particles::default();
        decode(&buf, &mut q);
        assert_eq!(check_sums(&p), check_sums(&q));
        assert_eq!(format!("{p:?}"), format!("{q:?}"));
    }
}
