//! Parallel and deterministic: the points sorted into bands of node rows, and the two ways a phase
//! runs over them.
//!
//! Points are kept sorted by the storage index of their stencil's first node and grouped into bands
//! of `band_rows` node rows. Two bands two apart never touch the same node (`band_rows >= N - 1`
//! for a stencil `N` nodes wide), so a phase that writes the grid (P2G, MUSL's re-map) runs the
//! even bands in parallel, then the odd ones, each as soon as its two even neighbours are done
//! ([`over_bands_ordered`]), straight into the one grid: every nodal sum takes its terms in the same
//! order whatever the number of threads (bitwise identical results on 1 and N threads). A phase
//! that writes only its points (G2P) runs over pieces of at most [`PIECE`] points
//! ([`over_pieces`]). A point that leaves its band, or the column window, in a step makes the next
//! step sort (`BandOut::moved`).
//!
//! The column window ([`Bands::cols`]): the storage columns of every point's stencil and
//! [`WINDOW_MARGIN`] more on either side, set at each sort; with the occupied bands' rows it bounds
//! the nodes a step clears and solves ([`NodeRect`]), so a floe in a wide basin costs its own
//! columns only.

use super::grid::Grid;
use super::particles::Particles;
use super::points::BandOut;
use super::shape::{HalfWidth, Shape};
use super::team::{Team, map_reduce, wait_until};
use std::sync::atomic::{AtomicBool, Ordering};

/// Most points in one task of a point pass that does not write the grid (G2P).
pub const PIECE: usize = 2048;

/// Columns kept on either side of the points' stencils in the column window ([`Bands::cols`]): a
/// point that moves more than this many cells sideways between sorts makes the next step sort
/// (and recompute the window) as a point leaving its band does.
pub const WINDOW_MARGIN: usize = 4;

/// Node rows `[rows.0, rows.1)` x storage columns `[cols.0, cols.1)` of a grid.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) struct NodeRect {
    pub rows: (usize, usize),
    pub cols: (usize, usize),
}

impl NodeRect {
    pub const EMPTY: NodeRect = NodeRect {
        rows: (0, 0),
        cols: (0, 0),
    };
}

/// The points' bands, the pieces cut from them, the column window, and the sort's scratch.
#[derive(Debug)]
pub(crate) struct Bands {
    /// Node rows per band.
    pub band_rows: usize,
    /// First point of each band, and the point count.
    pub starts: Vec<usize>,
    /// The bands cut into pieces of at most [`PIECE`] points, `[band, lo, hi]`: the tasks of the
    /// point passes that do not write the grid, finer than bands so that threads finish a pass
    /// together.
    pub pieces: Vec<[u32; 3]>,
    /// The storage columns `[cols.0, cols.1)` that hold the stencil nodes of every point, with
    /// [`WINDOW_MARGIN`] columns to spare on either side (set at each sort).
    pub cols: (usize, usize),
    /// Per band: its task of the current ordered pass has finished ([`over_bands_ordered`]).
    pub done: Vec<AtomicBool>,
    keys: Vec<u32>,
    perm: Vec<u32>,
    scratch: Particles,
}

impl Bands {
    /// Bands of `max(2, rows / 64)` node rows for `grid` (about 64 bands), none sorted yet.
    pub fn new(grid: &Grid, n: usize) -> Bands {
        let rows = grid.rows();
        let band_rows = rows.div_ceil(64).max(2);
        let nb = rows.div_ceil(band_rows);
        Bands {
            band_rows,
            starts: vec![0; nb + 1],
            pieces: Vec::new(),
            cols: (0, grid.row_len()),
            done: (0..nb).map(|_| AtomicBool::new(false)).collect(),
            keys: Vec::with_capacity(n),
            perm: Vec::with_capacity(n),
            scratch: Particles::default(),
        }
    }

    /// Bands.
    pub fn count(&self) -> usize {
        self.starts.len() - 1
    }

    /// Storage index of the first node of the stencil of point `k` of `p` (in the domain).
    pub fn stencil_key<S: Shape>(grid: &Grid, p: &Particles, k: usize) -> u32 {
        let inv = 1.0 / grid.dx;
        let (x, y) = (p.x[k], p.y[k]);
        let (bx, by) = ((x - grid.x0) * inv, (y - grid.y0) * inv);
        let (lx, ly) = half_widths::<S>(grid, p, k);
        debug_assert!(grid.contains(x, y));
        // SAFETY: every point lies in the domain (checked at setup and after every move)
        let (bi, bj) = unsafe { (S::eval(bx, lx).0, S::eval(by, ly).0) };
        grid.index(bi, bj) as u32
    }

    /// Sorts the points by stencil base node (stable), recomputes the band offsets, the pieces
    /// and the column window (the whole width for a boundary-modified shape, whose fold writes
    /// along whole sides). `first`: before the first step;
    /// `sorts`: the run's count of reorderings (incremented here if the points move).
    ///
    /// Correctness (race-free P2G) needs each band's points contiguous; the order inside a band
    /// matters only for cache locality. So: a stable counting sort by band when the bands are out
    /// of order (O(n)), and a full stable sort by stencil node every 64th time for locality, and
    /// before the first step, so that the points of a cell are consecutive from the start (a
    /// scene seeds row by row of points: at 4 points per cell, two of a cell in one row and two in
    /// the next) and P2G meets each stencil in one run of points.
    pub fn sort<S: Shape>(&mut self, grid: &Grid, p: &mut Particles, first: bool, sorts: &mut u64) {
        let n = p.len();
        let per_band = (self.band_rows * grid.row_len()) as u32;
        let nb = self.count();
        self.keys.clear();
        for k in 0..n {
            self.keys.push(Self::stencil_key::<S>(grid, p, k));
        }
        let first = first && !self.keys.windows(2).all(|w| w[0] <= w[1]);
        let band_sorted = self
            .keys
            .windows(2)
            .all(|w| w[0] / per_band <= w[1] / per_band);
        if !band_sorted || first {
            self.perm.clear();
            if first || sorts.is_multiple_of(64) {
                self.perm.extend(0..n as u32);
                let keys = &self.keys;
                self.perm.sort_by_key(|&k| keys[k as usize]);
            } else {
                // counting sort by band; starts[] is reused as the histogram
                self.starts.iter_mut().for_each(|c| *c = 0);
                for &k in &self.keys {
                    self.starts[(k / per_band) as usize + 1] += 1;
                }
                for b in 0..nb {
                    self.starts[b + 1] += self.starts[b];
                }
                self.perm.resize(n, 0);
                for (q, &k) in self.keys.iter().enumerate() {
                    let b = (k / per_band) as usize;
                    self.perm[self.starts[b]] = q as u32;
                    self.starts[b] += 1;
                }
            }
            self.apply_perm(p, sorts);
        }
        self.band_starts(n, per_band);
        self.cols = Self::window::<S>(grid, p);
    }

    /// Reorders the points `p` and their keys by `self.perm`; counts the sort.
    fn apply_perm(&mut self, p: &mut Particles, sorts: &mut u64) {
        p.permute(&self.perm, &mut self.scratch);
        self.scratch.id.clear();
        self.scratch
            .id
            .extend(self.perm.iter().map(|&k| self.keys[k as usize]));
        std::mem::swap(&mut self.keys, &mut self.scratch.id);
        *sorts += 1;
    }

    /// The bands' first points from the sorted keys of the `n` points, then the pieces.
    fn band_starts(&mut self, n: usize, per_band: u32) {
        let nb = self.count();
        let mut q = 0;
        for b in 0..nb {
            self.starts[b] = q;
            let end_key = (b as u32 + 1) * per_band;
            while q < n && self.keys[q] < end_key {
                q += 1;
            }
        }
        self.starts[nb] = n;
        self.cut_pieces();
    }

    /// [`Bands::sort`] of one rank's slab of a decomposed run (`mpm::dist`), its points in the
    /// order of their global positions before the sort: `permute` (the serial sort reorders:
    /// some point is out of band order over all ranks) applies the serial sort's stable
    /// permutation (by stencil node every 64th time, else by band), which restricted to a slab
    /// is the same; then the band offsets (the other ranks' bands empty) and the pieces. The
    /// column window is the caller's (over all ranks).
    pub fn sort_slab<S: Shape>(
        &mut self,
        grid: &Grid,
        p: &mut Particles,
        permute: bool,
        sorts: &mut u64,
    ) {
        let n = p.len();
        let per_band = (self.band_rows * grid.row_len()) as u32;
        self.keys.clear();
        for k in 0..n {
            self.keys.push(Self::stencil_key::<S>(grid, p, k));
        }
        if permute {
            self.perm.clear();
            self.perm.extend(0..n as u32);
            let keys = &self.keys;
            if sorts.is_multiple_of(64) {
                self.perm.sort_by_key(|&k| keys[k as usize]);
            } else {
                self.perm.sort_by_key(|&k| keys[k as usize] / per_band);
            }
            self.apply_perm(p, sorts);
        }
        self.band_starts(n, per_band);
    }

    /// The column window of the points `p`: the storage columns of their stencils' nodes and
    /// [`WINDOW_MARGIN`] more on either side (the whole width for a boundary-modified shape).
    pub fn window<S: Shape>(grid: &Grid, p: &Particles) -> (usize, usize) {
        let rl = grid.row_len();
        let x = &p.x;
        if x.is_empty() || S::BOUNDARY_MODIFIED {
            return (0, rl);
        }
        // the first node's storage column, as the stencil takes it
        let inv_dx = 1.0 / grid.dx;
        let col = |k: usize| {
            let hw = HalfWidth::lanes(half_widths::<S>(grid, p, k).0);
            S::coord((x[k] - grid.x0) * inv_dx, &hw)
        };
        let (lo, hi) = if S::HALF_WIDTH {
            // each point's own width: the extreme columns need not be the extreme points'
            (0..x.len()).fold((f64::MAX, 0.0f64), |(lo, hi), k| {
                let c = col(k);
                (lo.min(c), hi.max(c))
            })
        } else {
            let (mut lo, mut hi) = (0, 0);
            for (k, &v) in x.iter().enumerate() {
                lo = if v < x[lo] { k } else { lo };
                hi = if v > x[hi] { k } else { hi };
            }
            (col(lo), col(hi))
        };
        (
            (lo as usize).saturating_sub(WINDOW_MARGIN),
            (hi as usize + S::N + WINDOW_MARGIN).min(rl),
        )
    }

    /// The node rows the points' stencils reach: from the first occupied band's first row to the
    /// last occupied band's last row and `n - 1` more (a stencil `n` nodes wide), within `rows`.
    pub fn rows_reached(&self, n: usize, rows: usize) -> (usize, usize) {
        let nb = self.count();
        let s = &self.starts;
        let first = (0..nb).find(|&b| s[b] < s[b + 1]).unwrap_or(0);
        let last = (0..nb).rev().find(|&b| s[b] < s[b + 1]).unwrap_or(0);
        (
            first * self.band_rows,
            ((last + 1) * self.band_rows + n - 1).min(rows),
        )
    }

    /// The band offsets after the points whose `keep` flag is false were removed (in order), so
    /// that the state is consistent at once (a checkpoint written then restores).
    pub fn remove(&mut self, keep: &[bool]) {
        let (mut kept, mut q) = (0, 0);
        for start in self.starts.iter_mut() {
            while q < *start {
                kept += usize::from(keep[q]);
                q += 1;
            }
            *start = kept;
        }
        self.cut_pieces();
    }

    /// Sets the band offsets (a checkpoint's) and the column window of the points `p`.
    pub fn restore<S: Shape>(&mut self, starts: Vec<usize>, grid: &Grid, p: &Particles) {
        self.starts = starts;
        self.cut_pieces();
        self.cols = Self::window::<S>(grid, p);
    }

    /// The bands cut into `[band, lo, hi]` pieces of at most [`PIECE`] points, empty bands left
    /// out.
    fn cut_pieces(&mut self) {
        self.pieces.clear();
        for (b, w) in self.starts.windows(2).enumerate() {
            let mut lo = w[0];
            while lo < w[1] {
                let hi = (lo + PIECE).min(w[1]);
                self.pieces.push([b as u32, lo as u32, hi as u32]);
                lo = hi;
            }
        }
    }
}

/// Runs `f(b)` over every band, as the coloured passes need it: the even bands first, then the odd
/// ones, each odd band once its two even neighbours (the only bands whose rows it shares) have
/// finished. So every node takes the terms of its even band before those of its odd band, the
/// order of two passes over the even then the odd bands, whatever the threads, but without their
/// barrier: a thread that runs out of even bands starts on the odd ones. `done`: one flag per band
/// (reset here).
pub(crate) fn over_bands_ordered<F>(team: Option<&Team>, done: &[AtomicBool], f: F) -> BandOut
where
    F: Fn(usize) -> BandOut + Sync + Send,
{
    let nb = done.len();
    for d in done {
        d.store(false, Ordering::Relaxed);
    }
    let evens = nb.div_ceil(2);
    /// Marks band `b` done when its task ends, also by a panic (which the team passes on): no odd
    /// band waits for ever.
    struct Done<'a>(&'a AtomicBool);
    impl Drop for Done<'_> {
        fn drop(&mut self) {
            self.0.store(true, Ordering::Release);
        }
    }
    map_reduce(
        team,
        nb,
        BandOut::ID,
        |k| {
            let b = if k < evens {
                2 * k
            } else {
                2 * (k - evens) + 1
            };
            if b % 2 == 1 {
                // the team hands out the tasks in order ([`Team::for_each`]): every even band has
                // started, so this wait ends (spinning, then yielding the core)
                for e in [b - 1, b + 1] {
                    if e < nb {
                        wait_until(|| done[e].load(Ordering::Acquire));
                    }
                }
            }
            let _done = Done(&done[b]);
            f(b)
        },
        BandOut::merge,
    )
}

/// Runs `f(band, lo, hi)` over `pieces` (in parallel if there is a team) and merges the results
/// (the merge is order independent).
pub(crate) fn over_pieces<F>(team: Option<&Team>, pieces: &[[u32; 3]], f: F) -> BandOut
where
    F: Fn(usize, usize, usize) -> BandOut + Sync,
{
    let g = |k: usize| {
        let [b, lo, hi] = pieces[k];
        f(b as usize, lo as usize, hi as usize)
    };
    map_reduce(team, pieces.len(), BandOut::ID, g, BandOut::merge)
}

/// The half-widths `(l_x, l_y)` of point `k` of `p` in cell units (`h / dx`, as the kernels take
/// them) for a shape that reads them ([`Shape::HALF_WIDTH`]), else zeros.
#[inline(always)]
pub(crate) fn half_widths<S: Shape>(grid: &Grid, p: &Particles, k: usize) -> (f64, f64) {
    if S::HALF_WIDTH {
        (p.half_width_x[k] / grid.dx, p.half_width_y[k] / grid.dx)
    } else {
        (0.0, 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordered_bands_start_an_odd_band_after_its_even_neighbours_only() {
        use std::sync::Mutex;
        use std::sync::atomic::AtomicUsize;
        let team = Team::new(2).unwrap();
        for nb in [1, 2, 7, 10] {
            for t in [None, Some(&team)] {
                let done: Vec<AtomicBool> = (0..nb).map(|_| AtomicBool::new(true)).collect();
                let clock = AtomicUsize::new(0);
                let log = Mutex::new(vec![(0, 0); nb]);
                let out = over_bands_ordered(t, &done, |b| {
                    let start = clock.fetch_add(1, Ordering::SeqCst);
                    if b % 2 == 0 {
                        // slow even bands: an odd band that did not wait would start first
                        std::thread::sleep(std::time::Duration::from_millis(3 + b as u64));
                    }
                    let end = clock.fetch_add(1, Ordering::SeqCst);
                    log.lock().unwrap()[b] = (start, end);
                    BandOut {
                        vmax: b as f64,
                        ..BandOut::ID
                    }
                });
                assert_eq!(out.vmax, (nb - 1) as f64, "every band ran");
                let log = log.into_inner().unwrap();
                for b in (1..nb).step_by(2) {
                    for e in [b - 1, b + 1] {
                        if e < nb {
                            assert!(
                                log[b].0 > log[e].1,
                                "{nb} bands: band {b} began before {e} ended: {log:?}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_panicking_band_does_not_leave_the_ordered_bands_waiting() {
        let team = Team::new(2).unwrap();
        for nb in [2usize, 3, 7] {
            let done: Vec<AtomicBool> = (0..nb).map(|_| AtomicBool::new(false)).collect();
            let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                over_bands_ordered(Some(&team), &done, |b| {
                    if b == 0 {
                        std::thread::sleep(std::time::Duration::from_millis(5));
                        panic!("band 0 fails");
                    }
                    BandOut::ID
                })
            }));
            assert!(r.is_err(), "{nb} bands: the panic is passed on");
        }
    }
}
