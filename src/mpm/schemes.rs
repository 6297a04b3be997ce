//! The update schemes as orderings of the phases (cb-geo/mpm's USF, USL and MUSL over one shared
//! step): each is the list of phases it runs, over [`Phases`], which holds what one step of a model
//! borrows and runs each phase over the bands or pieces of its points.
//!
//! - USL ([`usl`], the seed's cycle): P2G, grid update, G2P with the stress update from the solved
//!   nodal velocity.
//! - USF ([`usf`]): P2G of mass and momentum, the stress from the velocity of the mapped momentum,
//!   then the forces, the grid update and the points' move.
//! - MUSL ([`musl`], Sulsky et al. 1995): P2G, grid update, the points' velocities and the re-map of
//!   their momentum, then the stress from that field while the points move.
//!
//! The phases stay separable, so that what comes between them can be added there: a halo exchange
//! of the nodal sums after P2G and a grid update on the owned nodes only (MPI slabs), per-node
//! forcing filled before the grid update.

use super::bands::{Bands, NodeRect, over_bands_ordered, over_pieces};
use super::config::{SolverConfig, StressWeight};
use super::constitutive::{MODEL_DECOHESIVE, MODEL_ELASTIC, Stiff};
use super::dist::Dist;
use super::forcing::Forcing;
use super::g2p::G2pUsl;
use super::grid::{Grid, Node};
use super::grid_update::{clear_rect, edges_g2, extrapolate_edges, fold_edges, grid_solve};
use super::node_data::NodeData;
use super::p2g::P2g;
use super::points::{BandOut, PView, Reach};
use super::shape::Shape;
use super::simd::{Simd, dispatch};
use super::team::{Ptr, Team, chunks_mut, map_reduce};
use super::velocity_field::{Pass, grid_velocity};
use crate::material::Material;
use std::marker::PhantomData;
use std::time::Instant;

/// A phase's fault: its merged result, with the first failing point.
pub(crate) type Faulted = BandOut;

/// USL: stress last.
pub(crate) fn usl<S: Shape>(s: &mut Phases) -> Result<BandOut, Faulted> {
    s.clear_grid::<S>();
    s.p2g::<S, true, true>()?;
    s.mark_p2g();
    s.grid_update::<S>();
    s.mark_grid();
    ok(s.g2p_usl::<S>())
}

/// USF: stress first, from the velocity of the mapped momentum.
pub(crate) fn usf<S: Shape>(s: &mut Phases) -> Result<BandOut, Faulted> {
    s.clear_grid::<S>();
    s.p2g::<S, true, false>()?;
    s.mark_p2g();
    s.velocity_field::<S>(false);
    ok(s.stress::<S, false>())?;
    s.p2g::<S, false, true>()?;
    s.grid_update::<S>();
    s.mark_grid();
    ok(s.move_points::<S>())
}

/// MUSL: stress last, from the velocity of the re-mapped point momentum.
pub(crate) fn musl<S: Shape>(s: &mut Phases) -> Result<BandOut, Faulted> {
    s.clear_grid::<S>();
    s.p2g::<S, true, true>()?;
    s.mark_p2g();
    s.grid_update::<S>();
    s.remap::<S>();
    s.velocity_field::<S>(true);
    s.mark_grid();
    ok(s.stress::<S, true>())
}

/// `out` if it holds no fault.
fn ok(out: BandOut) -> Result<BandOut, Faulted> {
    if out.err.is_some() { Err(out) } else { Ok(out) }
}

/// What one step borrows of a model, and the phases over it.
pub(crate) struct Phases<'a> {
    pub grid: &'a Grid,
    pub nodes: &'a mut [Node],
    /// The second nodal velocity field (USF, MUSL; empty for USL).
    pub grid2: &'a mut [[f64; 2]],
    pub pv: PView,
    pub mats: &'a [Material],
    pub stiff: &'a [Stiff],
    /// [`super::constitutive::model_code`] of `mats`.
    pub model: u8,
    pub forcing: &'a Forcing,
    /// Per-node conditions and forcing (empty: the grid's sides and the uniform forcing).
    pub node_data: &'a NodeData,
    pub cfg: &'a SolverConfig,
    pub mtol: f64,
    pub dt: f64,
    pub team: Option<&'a Team>,
    pub simd: Simd,
    pub bands: &'a Bands,
    /// The nodes that may hold non-zero values (every other node is zero); set to this step's.
    pub dirty: &'a mut NodeRect,
    /// The end of the P2G and of the grid update (for the phase timers).
    pub t_p2g: Option<Instant>,
    pub t_grid: Option<Instant>,
    /// This rank's share of a decomposed run (`mpm::dist`): the P2G exchanges its halo rows, the
    /// grid update solves its slab.
    pub dist: Option<&'a mut Dist>,
}

impl<'a> Phases<'a> {
    pub fn mark_p2g(&mut self) {
        self.t_p2g = Some(Instant::now());
    }

    pub fn mark_grid(&mut self) {
        self.t_grid = Some(Instant::now());
    }

    /// Clears the grid where the last step wrote it, and sets the nodes this step's points reach:
    /// the rows from their first band's to their last band's stencil and the column window (the
    /// whole grid for a boundary-modified shape, whose fold writes along whole sides).
    fn clear_grid<S: Shape>(&mut self) {
        let rl = self.grid.row_len();
        clear_rect(self.team, self.nodes, *self.dirty, rl);
        let rows = self.grid.rows();
        let rows = if let Some(d) = &self.dist {
            d.slab_rows(self.bands.band_rows, S::N, rows)
        } else if S::BOUNDARY_MODIFIED {
            (0, rows)
        } else {
            self.bands.rows_reached(S::N, rows)
        };
        *self.dirty = NodeRect {
            rows,
            cols: self.bands.cols,
        };
    }

    /// P2G, coloured: the even bands, then the odd ones ([`over_bands_ordered`]); then (a
    /// boundary-modified shape) the ghosts' sums folded into the sides ([`fold_edges`]).
    fn p2g<S: Shape, const MOM: bool, const FORCE: bool>(&mut self) -> Result<BandOut, Faulted> {
        let (grid, pv, simd) = (self.grid, self.pv, self.simd);
        let wet = self.cfg.stress_weight == StressWeight::Concentration;
        let starts = &self.bands.starts;
        let nodes = Ptr(self.nodes.as_mut_ptr());
        let band = |b: usize| {
            // SAFETY (the kernel's contract): the bands that run at once touch disjoint node rows
            // (band_rows >= stencil width - 1), every point lies in the domain, so its stencil is
            // in storage, and the points are only read
            let k = P2g::<S, MOM, FORCE> {
                grid,
                nodes,
                pv,
                lo: starts[b],
                hi: starts[b + 1],
                wet,
                shape: PhantomData,
            };
            dispatch(simd, k)
        };
        if let Some(d) = self.dist.as_deref_mut() {
            // the serial order across the slabs' edges: the even bands, the halos' partial sums to
            // the odd bands' ranks, the odd bands on top, the finished halos back (`mpm::dist`)
            let nb = self.bands.count();
            let (br, rl, cols) = (self.bands.band_rows, grid.row_len(), self.bands.cols);
            let merge = BandOut::merge;
            let even = map_reduce(
                self.team,
                nb.div_ceil(2),
                BandOut::ID,
                |k| band(2 * k),
                merge,
            );
            d.halo_after_even(self.nodes, rl, br, S::N, cols);
            let odd = map_reduce(self.team, nb / 2, BandOut::ID, |k| band(2 * k + 1), merge);
            d.halo_after_odd(self.nodes, rl, br, S::N, cols);
            // (no boundary-modified shape is decomposed: `Mpm::distribute`)
            return ok(BandOut::merge(even, odd));
        }
        let out = ok(over_bands_ordered(self.team, &self.bands.done, band));
        if S::BOUNDARY_MODIFIED && out.is_ok() {
            fold_edges::<MOM, FORCE>(self.grid, self.nodes);
        }
        out
    }

    /// The grid update on the nodes the points reach, then (a boundary-modified shape) the ghosts'
    /// coefficients ([`extrapolate_edges`]).
    fn grid_update<S: Shape>(&mut self) {
        grid_solve(
            self.nodes,
            *self.dirty,
            self.grid,
            self.forcing,
            self.node_data,
            self.mtol,
            self.dt,
            self.team,
            self.simd,
        );
        if S::BOUNDARY_MODIFIED {
            extrapolate_edges(self.grid, self.nodes);
        }
    }

    /// Where a G2P keeps a point of band `b`.
    fn reach(&self) -> impl Fn(usize) -> Reach + Sync + use<> {
        let (band_rows, cols) = (self.bands.band_rows, self.bands.cols);
        move |band| Reach {
            band,
            band_rows,
            cols,
        }
    }

    /// USL's G2P with the constitutive update, over pieces.
    fn g2p_usl<S: Shape>(&mut self) -> BandOut {
        let nodes = Ptr(self.nodes.as_mut_ptr());
        let (reach, simd, model) = (self.reach(), self.simd, self.model);
        let (grid, pv, dt, cfg) = (self.grid, self.pv, self.dt, self.cfg);
        let (mats, stiff) = (self.mats, self.stiff);
        over_pieces(self.team, &self.bands.pieces, |b, lo, hi| {
            macro_rules! run {
                ($m:expr) => {
                    // SAFETY (the kernel's contract): the pieces are disjoint, their points in
                    // the domain; the nodes are only read
                    dispatch(
                        simd,
                        G2pUsl::<S, { $m }> {
                            grid,
                            nodes,
                            pv,
                            lo,
                            hi,
                            reach: reach(b),
                            dt,
                            cfg,
                            mats,
                            stiff,
                            shape: PhantomData,
                        },
                    )
                };
            }
            match model {
                MODEL_ELASTIC => run!(MODEL_ELASTIC),
                MODEL_DECOHESIVE => run!(MODEL_DECOHESIVE),
                _ => run!(super::constitutive::MODEL_OTHER),
            }
        })
    }

    fn pass(&self) -> Pass<'a> {
        Pass {
            grid: self.grid,
            pv: self.pv,
            dt: self.dt,
            cfg: self.cfg,
        }
    }

    /// The second velocity field: of the mapped momentum (`remapped` false, USF) or of the
    /// re-mapped one (MUSL, whose ghost sums a boundary-modified shape folds first), then (a
    /// boundary-modified shape) the ghosts' coefficients.
    fn velocity_field<S: Shape>(&mut self, remapped: bool) {
        if S::BOUNDARY_MODIFIED && remapped {
            edges_g2(self.grid, self.grid2, true);
        }
        grid_velocity(
            self.nodes,
            self.grid2,
            self.grid,
            self.node_data,
            remapped,
            self.team,
        );
        if S::BOUNDARY_MODIFIED {
            edges_g2(self.grid, self.grid2, false);
        }
    }

    /// The stress from the second velocity field, over pieces (`MOVE`: MUSL's move too).
    fn stress<S: Shape, const MOVE: bool>(&mut self) -> BandOut {
        let g2 = Ptr(self.grid2.as_mut_ptr());
        let (pass, reach, mats, stiff) = (self.pass(), self.reach(), self.mats, self.stiff);
        over_pieces(self.team, &self.bands.pieces, |b, lo, hi| {
            // SAFETY: the pieces are disjoint, their points in the domain; grid2 is only read
            unsafe { pass.stress::<S, MOVE>(g2, mats, stiff, lo, hi, reach(b)) }
        })
    }

    /// USF's move of the points from the solved nodes, over pieces.
    fn move_points<S: Shape>(&mut self) -> BandOut {
        let nodes = Ptr(self.nodes.as_mut_ptr());
        let (pass, reach) = (self.pass(), self.reach());
        over_pieces(self.team, &self.bands.pieces, |b, lo, hi| {
            // SAFETY: as `stress`; the nodes are only read
            unsafe { pass.moves::<S>(nodes, lo, hi, reach(b)) }
        })
    }

    /// MUSL's velocity update and re-map of the point momentum into the cleared second field,
    /// coloured like P2G.
    fn remap<S: Shape>(&mut self) {
        chunks_mut(self.team, self.grid2, 4096, |_, c| c.fill([0.0; 2]));
        let (nodes, g2) = (Ptr(self.nodes.as_mut_ptr()), Ptr(self.grid2.as_mut_ptr()));
        let pass = self.pass();
        let starts = &self.bands.starts;
        over_bands_ordered(self.team, &self.bands.done, |b| {
            // SAFETY: as the P2G's (the re-map writes the rows the P2G wrote)
            unsafe { pass.remap::<S>(nodes, g2, starts[b], starts[b + 1]) };
            BandOut::ID
        });
    }
}
