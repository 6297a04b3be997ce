//! The fixed regular square background grid (the seed keeps one grid for the whole run, its MPM
//! step 4) and its boundary conditions.
//!
//! `nx` x `ny` square cells of side `dx` (m) from the origin `(x0, y0)`; nodes `(i, j)`,
//! `0 <= i <= nx`, `0 <= j <= ny`, at `(x0 + i dx, y0 + j dy)`, plus one layer of ghost nodes on
//! each side (`i = -1`, `i = nx + 1`, ...), so that every stencil of a point inside the closed
//! domain `[x0, x0 + nx dx] x [y0, y0 + ny dx]` has all its nodes in storage. Nodes are stored
//! row-major, array-of-structs ([`Node`]), like the C yardstick.

use serde::Serialize;

/// Nodal accumulators. After the momentum solve `px, py` hold `v^{n+1}` (m/s) and `fx, fy` hold
/// `v^{n+1} - v^n` (m/s).
///
/// The fields are ordered in the pairs the bilinear fast paths of the solver update together
/// (`[m, a]`, `[px, py]`, `[fx, fy]`, each 16-byte aligned), so that they compile to 2-wide vector
/// arithmetic.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
#[repr(C, align(16))]
pub struct Node {
    /// Mass `m_i = sum_p N_ip m_p` (kg).
    pub m: f64,
    /// Area `a_i = sum_p N_ip A_p` (m2) on which the surface tractions (N/m2) act.
    pub a: f64,
    /// Momentum `sum_p N_ip m_p v_p` (kg m/s).
    pub px: f64,
    pub py: f64,
    /// Internal force `f_i = -sum_p sigma_p . gradN_ip A_p h_p` (N).
    pub fx: f64,
    pub fy: f64,
}

/// Boundary condition of one side of the grid.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Boundary {
    /// Straight rigid shoreline: no normal velocity, free tangential slip (the seed's shores).
    Slip,
    /// Rigid wall that holds the ice: both velocity components zero.
    NoSlip,
    /// Unilateral shoreline (a variant, not the seed's stated condition): the ice cannot move into
    /// the shore but may leave it (`v_n <= 0` along the outward normal of the ice, i.e. away from
    /// the shore is free); free slip along it. A node whose solved velocity points into the shore
    /// is re-solved with the normal component fixed to 0.
    Contact,
    /// No condition: the nodes are free. A point that leaves the grid is still an error (or
    /// removed, if the scene asks).
    Open,
}

impl Boundary {
    pub const NAMES: &'static [&'static str] = &["slip", "no-slip", "contact", "open"];
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "slip" => Some(Boundary::Slip),
            "no-slip" | "noslip" => Some(Boundary::NoSlip),
            "contact" => Some(Boundary::Contact),
            "open" => Some(Boundary::Open),
            _ => None,
        }
    }
}

/// Boundary conditions of the four sides.
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
pub struct Sides {
    pub left: Boundary,
    pub right: Boundary,
    pub bottom: Boundary,
    pub top: Boundary,
}

/// Grid geometry.
#[derive(Copy, Clone, Debug, PartialEq, Serialize)]
pub struct Grid {
    /// Origin (m).
    pub x0: f64,
    pub y0: f64,
    /// Cell side (m).
    pub dx: f64,
    /// Cells along x and y.
    pub nx: usize,
    pub ny: usize,
    pub sides: Sides,
}

impl Grid {
    /// Stored nodes per row (nodes plus a ghost on each side).
    #[inline]
    pub fn row_len(&self) -> usize {
        self.nx + 3
    }
    /// Stored node rows.
    #[inline]
    pub fn rows(&self) -> usize {
        self.ny + 3
    }
    /// Stored nodes.
    #[inline]
    pub fn len(&self) -> usize {
        self.row_len() * self.rows()
    }
    pub fn is_empty(&self) -> bool {
        false
    }
    /// Upper corner of the domain (m).
    pub fn x1(&self) -> f64 {
        self.x0 + self.nx as f64 * self.dx
    }
    pub fn y1(&self) -> f64 {
        self.y0 + self.ny as f64 * self.dx
    }
    /// Storage index of node `(i, j)` (`i, j >= -1`).
    #[inline(always)]
    pub fn index(&self, i: i32, j: i32) -> usize {
        (j + 1) as usize * self.row_len() + (i + 1) as usize
    }
    /// Whether `(x, y)` lies in the closed domain (false for NaN).
    #[inline(always)]
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.x0 && x <= self.x1() && y >= self.y0 && y <= self.y1()
    }

    /// Which velocity components of stored node `(i, j)` (node indices, ghosts included) are held
    /// at zero: `(vx fixed, vy fixed)`. A side's condition applies to its boundary node line and
    /// the ghost line beyond it.
    #[inline(always)]
    pub fn fixed(&self, i: i32, j: i32) -> (bool, bool) {
        let (mut fx, mut fy) = (false, false);
        let mut apply = |b: Boundary, normal_x: bool| match b {
            Boundary::Slip => {
                if normal_x {
                    fx = true
                } else {
                    fy = true
                }
            }
            Boundary::NoSlip => {
                fx = true;
                fy = true
            }
            Boundary::Contact | Boundary::Open => {}
        };
        if i <= 0 {
            apply(self.sides.left, true);
        }
        if i >= self.nx as i32 {
            apply(self.sides.right, true);
        }
        if j <= 0 {
            apply(self.sides.bottom, false);
        }
        if j >= self.ny as i32 {
            apply(self.sides.top, false);
        }
        (fx, fy)
    }

    /// Unilateral (`Boundary::Contact`) constraints of node `(i, j)`: for each component, the sign
    /// `s` such that `s v >= 0` must hold (`+1`: may not move in -x/-y, i.e. into a left/bottom
    /// shore; `-1` for a right/top shore), or 0 for none.
    #[inline]
    pub fn contact(&self, i: i32, j: i32) -> (i8, i8) {
        let (mut cx, mut cy) = (0i8, 0i8);
        if i <= 0 && self.sides.left == Boundary::Contact {
            cx = 1;
        }
        if i >= self.nx as i32 && self.sides.right == Boundary::Contact {
            cx = -1;
        }
        if j <= 0 && self.sides.bottom == Boundary::Contact {
            cy = 1;
        }
        if j >= self.ny as i32 && self.sides.top == Boundary::Contact {
            cy = -1;
        }
        (cx, cy)
    }

    /// Whether any side is a unilateral shore.
    pub fn has_contact(&self) -> bool {
        let s = self.sides;
        [s.left, s.right, s.bottom, s.top].contains(&Boundary::Contact)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_and_fixity() {
        let g = Grid {
            x0: 0.0,
            y0: 0.0,
            dx: 1.0,
            nx: 4,
            ny: 3,
            sides: Sides {
                left: Boundary::Slip,
                right: Boundary::Open,
                bottom: Boundary::NoSlip,
                top: Boundary::Open,
            },
        };
        assert_eq!(g.index(-1, -1), 0);
        assert_eq!(g.index(5, 4), g.len() - 1);
        assert_eq!(g.fixed(0, 2), (true, false));
        assert_eq!(g.fixed(-1, 2), (true, false));
        assert_eq!(g.fixed(2, 0), (true, true));
        assert_eq!(g.fixed(4, 3), (false, false));
        assert!(g.contains(4.0, 3.0) && !g.contains(f64::NAN, 1.0) && !g.contains(-1e-9, 1.0));
    }
}
