//! Coastlines from a land mask on the grid's cells (`[grid.mask]`: 1 ocean, 0 land).
//!
//! A node's condition follows from the cells around it (those inside the grid):
//! - all land: the node takes no motion (`v = 0`);
//! - all ocean: no condition from the mask (the grid's sides still apply);
//! - both (a coast node): the shore condition `slip` (default), `no-slip` or `contact`, with the
//!   coast normal `g = sum_land d_c - sum_ocean d_c` (`d_c = (+-1, +-1)` the direction from the
//!   node to the cell's centre), pointing into the land:
//!   - `g` along an axis (a straight coast): slip fixes the normal component, contact makes it
//!     unilateral (the ice may leave the coast, not enter it), no-slip fixes both;
//!   - three land cells of four (a concave corner, two coasts meeting): both components are fixed
//!     (slip, no-slip) or unilateral (contact), as at the corner of two straight shores;
//!   - one land cell of four (a convex corner of land): slip along the diagonal (`v . n = 0`,
//!     `n = g / |g|`) or, with contact, `v . n <= 0`; no-slip fixes both;
//!   - two land cells across a diagonal (a pinch): both fixed.
//!
//! Ghost nodes take the condition of their neighbouring boundary node. A mask that draws the
//! straight shores of the grid's sides (a land column left of a `slip` left side, ...) gives
//! their conditions: the nodes on the coast line fix the normal component, the corner node
//! both, the nodes in the land hold no mass.

use super::grid::Grid;
use super::node_data::NodeBc;
use super::particles::Particles;
use crate::io::grid_file::{FileError, GridFile, Layout};
use std::path::Path;

/// The condition on coast nodes.
#[derive(Copy, Clone, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Shore {
    Slip,
    NoSlip,
    Contact,
}

impl Shore {
    pub const NAMES: &'static [&'static str] = &["slip", "no-slip", "contact"];
    pub fn parse(s: &str) -> Option<Shore> {
        match s {
            "slip" => Some(Shore::Slip),
            "no-slip" | "noslip" => Some(Shore::NoSlip),
            "contact" => Some(Shore::Contact),
            _ => None,
        }
    }
}

/// Ocean and land cells of a grid.
#[derive(Clone, Debug, PartialEq)]
pub struct LandMask {
    pub nx: usize,
    pub ny: usize,
    /// Per cell, row-major (`j * nx + i`): ocean.
    pub ocean: Vec<bool>,
    pub shore: Shore,
}

impl LandMask {
    /// Reads variable `var` of `path`, on `(y, x)` with the grid's cell centres as coordinates
    /// (to 1e-6 of a cell), values 0 (land) or 1 (ocean).
    pub fn open(path: &Path, var: &str, grid: &Grid, shore: Shore) -> Result<LandMask, FileError> {
        let layout = Layout {
            time: false,
            start: crate::io::cf_time::Epoch(0.0),
            interpolate: false,
        };
        let g = GridFile::open(path, &[var], layout)?;
        let err = |v: &str, m: String| FileError {
            file: g.file.clone(),
            variable: Some(v.to_string()),
            message: m,
        };
        for (name, axis, n, o) in [("x", &g.x, grid.nx, grid.x0), ("y", &g.y, grid.ny, grid.y0)] {
            let centres = |k: usize| o + (k as f64 + 0.5) * grid.dx;
            if axis.n != n || (0..n).any(|k| (axis.values[k] - centres(k)).abs() > 1e-6 * grid.dx) {
                return Err(err(
                    name,
                    format!(
                        "the mask must be on the grid's cells: {n} values {} .. {} m (the cell centres), the file has {} values {} .. {} m",
                        centres(0),
                        centres(n - 1),
                        axis.n,
                        axis.values[0],
                        axis.values[axis.n - 1]
                    ),
                ));
            }
        }
        let vals = &g.vars[0].1;
        if let Some(k) = vals.iter().position(|&v| v != 0.0 && v != 1.0) {
            return Err(err(
                var,
                format!(
                    "value {} at y index {}, x index {}: the mask is 1 (ocean) or 0 (land)",
                    vals[k],
                    k / grid.nx,
                    k % grid.nx
                ),
            ));
        }
        Ok(LandMask {
            nx: grid.nx,
            ny: grid.ny,
            ocean: vals.iter().map(|&v| v == 1.0).collect(),
            shore,
        })
    }

    /// Whether cell `(i, j)` is ocean.
    pub fn is_ocean(&self, i: usize, j: usize) -> bool {
        self.ocean[j * self.nx + i]
    }

    /// The first point (index) in a land cell, with its cell.
    pub fn point_on_land(&self, grid: &Grid, p: &Particles) -> Option<(usize, usize, usize)> {
        (0..p.len()).find_map(|k| {
            let i = (((p.x[k] - grid.x0) / grid.dx).floor().max(0.0) as usize).min(self.nx - 1);
            let j = (((p.y[k] - grid.y0) / grid.dx).floor().max(0.0) as usize).min(self.ny - 1);
            (!self.is_ocean(i, j)).then_some((k, i, j))
        })
    }

    /// The mask's condition of node `(i, j)` (`0 <= i <= nx`, `0 <= j <= ny`), `None` if it
    /// imposes none.
    fn node(&self, i: usize, j: usize) -> Option<NodeBc> {
        let (mut land, mut ocean) = (0, 0);
        let mut g = [0.0f64; 2];
        for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            // cell (i - 1 + di, j - 1 + dj), direction (2 di - 1, 2 dj - 1) from the node
            let (Some(ci), Some(cj)) = ((i + di).checked_sub(1), (j + dj).checked_sub(1)) else {
                continue;
            };
            if ci >= self.nx || cj >= self.ny {
                continue;
            }
            let d = [2.0 * di as f64 - 1.0, 2.0 * dj as f64 - 1.0];
            let s = if self.is_ocean(ci, cj) {
                ocean += 1;
                -1.0
            } else {
                land += 1;
                1.0
            };
            g = [g[0] + s * d[0], g[1] + s * d[1]];
        }
        let fixed = NodeBc {
            fixed: (true, true),
            ..Default::default()
        };
        if land == 0 {
            return None;
        }
        if ocean == 0 || self.shore == Shore::NoSlip || g == [0.0, 0.0] {
            return Some(fixed);
        }
        let sign = |v: f64| -> i8 {
            // the contact sign s of s v >= 0: away from the land
            if v > 0.0 {
                -1
            } else if v < 0.0 {
                1
            } else {
                0
            }
        };
        let axis = g[0] == 0.0 || g[1] == 0.0;
        Some(match (axis, land > ocean, self.shore) {
            (true, _, Shore::Slip) | (false, true, Shore::Slip) => NodeBc {
                fixed: (g[0] != 0.0, g[1] != 0.0),
                ..Default::default()
            },
            (true, _, _) | (false, true, _) => NodeBc {
                contact: (sign(g[0]), sign(g[1])),
                ..Default::default()
            },
            (false, false, s) => {
                let r = g[0].hypot(g[1]);
                NodeBc {
                    normal: Some(([g[0] / r, g[1] / r], s == Shore::Contact)),
                    ..Default::default()
                }
            }
        })
    }

    /// The condition of every stored node of `grid` (ghosts included, [`Grid::index`] order): the
    /// mask's, combined with the grid's sides (fixed components of either; a diagonal coast on a
    /// side that fixes or constrains a component is fixed).
    pub fn node_conditions(&self, grid: &Grid) -> Vec<NodeBc> {
        let mut out = Vec::with_capacity(grid.len());
        for j in -1..=grid.ny as i32 + 1 {
            for i in -1..=grid.nx as i32 + 1 {
                let base = NodeBc::of_grid(grid, i, j);
                let ci = i.clamp(0, grid.nx as i32) as usize;
                let cj = j.clamp(0, grid.ny as i32) as usize;
                let bc = match self.node(ci, cj) {
                    None => base,
                    Some(m) if m.normal.is_some() => {
                        if base == NodeBc::default() {
                            m
                        } else {
                            NodeBc {
                                fixed: (true, true),
                                ..Default::default()
                            }
                        }
                    }
                    Some(m) => {
                        let fixed = (base.fixed.0 || m.fixed.0, base.fixed.1 || m.fixed.1);
                        let pick = |a: i8, b: i8| if b != 0 { b } else { a };
                        NodeBc {
                            fixed,
                            contact: (
                                pick(base.contact.0, m.contact.0),
                                pick(base.contact.1, m.contact.1),
                            ),
                            normal: None,
                        }
                    }
                };
                out.push(bc);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mpm::grid::{Boundary, Sides};

    fn grid(nx: usize, ny: usize, side: Boundary) -> Grid {
        Grid {
            x0: 0.0,
            y0: 0.0,
            dx: 1.0,
            nx,
            ny,
            sides: Sides {
                left: side,
                right: Boundary::Open,
                bottom: side,
                top: Boundary::Open,
            },
        }
    }

    /// A land column on the left and a land row at the bottom of a grid with open sides give the
    /// nodes of the first ocean cells the conditions that slip (contact, no-slip) sides give the
    /// grid without them.
    #[test]
    fn a_mask_drawing_the_left_and_bottom_shores_gives_the_sides_conditions() {
        for (shore, side) in [
            (Shore::Slip, Boundary::Slip),
            (Shore::Contact, Boundary::Contact),
            (Shore::NoSlip, Boundary::NoSlip),
        ] {
            let (nx, ny) = (6, 5);
            let today = grid(nx, ny, side);
            let grown = grid(nx + 1, ny + 1, Boundary::Open);
            let ocean = (0..(nx + 1) * (ny + 1))
                .map(|k| k % (nx + 1) != 0 && k / (nx + 1) != 0)
                .collect();
            let m = LandMask {
                nx: nx + 1,
                ny: ny + 1,
                ocean,
                shore,
            };
            let c = m.node_conditions(&grown);
            for j in 0..=ny as i32 {
                for i in 0..=nx as i32 {
                    let got = c[grown.index(i + 1, j + 1)];
                    let want = NodeBc::of_grid(&today, i, j);
                    assert_eq!(got, want, "{shore:?} node ({i}, {j})");
                }
            }
            // the nodes inside the land take no motion
            assert_eq!(c[grown.index(0, 3)].fixed, (true, true));
            assert_eq!(c[grown.index(-1, 3)].fixed, (true, true));
        }
    }

    #[test]
    fn corners_and_diagonal_coasts() {
        // one land cell in the middle of the ocean: its four corner nodes are convex corners
        let g = grid(3, 3, Boundary::Open);
        let mut ocean = vec![true; 9];
        ocean[4] = false;
        let m = LandMask {
            nx: 3,
            ny: 3,
            ocean: ocean.clone(),
            shore: Shore::Slip,
        };
        let c = m.node_conditions(&g);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        // node (1, 1) is the land cell's lower-left corner: the normal points up-right, into it
        let n = c[g.index(1, 1)].normal.unwrap();
        assert!((n.0[0] - s).abs() < 1e-15 && (n.0[1] - s).abs() < 1e-15 && !n.1);
        assert_eq!(c[g.index(0, 0)], NodeBc::default());
        let contact = LandMask {
            shore: Shore::Contact,
            ..m.clone()
        }
        .node_conditions(&g);
        assert!(contact[g.index(2, 1)].normal.unwrap().1);
        // an L of land (the bottom row and the left column): node (1, 1) has three land cells
        // of four, fixed under slip
        let g = grid(4, 4, Boundary::Open);
        let ocean: Vec<bool> = (0..16).map(|k| k % 4 != 0 && k / 4 != 0).collect();
        let m = LandMask {
            nx: 4,
            ny: 4,
            ocean,
            shore: Shore::Slip,
        };
        let c = m.node_conditions(&g);
        assert_eq!(c[g.index(1, 1)].fixed, (true, true));
        // the coast above the bottom row's land: vy fixed; under contact, may move up only
        assert_eq!(c[g.index(2, 1)].fixed, (false, true));
        let c = LandMask {
            shore: Shore::Contact,
            ..m
        }
        .node_conditions(&g);
        assert_eq!(c[g.index(2, 1)].contact, (0, 1));
        assert_eq!(c[g.index(1, 3)].contact, (1, 0));
        assert_eq!(c[g.index(1, 1)].contact, (1, 1));
    }
}
