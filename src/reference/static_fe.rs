//! Static plane-stress finite-element reference of the rectangle test (independent of the MPM).
//!
//! Solves `div sigma + b = 0` on `[0, W] x [0, H]` with `b = t_a / h` (N/m3: the wind stress spread
//! over the thickness; at the static state `v = 0`, so the water drag vanishes), plane-stress
//! elasticity `sigma = E/(1-nu^2)[(1-nu) e + nu tr(e) I]`, `u_x = 0` on the left edge, `u_y = 0` on the
//! bottom edge (slip shores), traction-free top and right edges.
//!
//! Discretisation: uniform bilinear quadrilaterals (Q4, 2x2 Gauss quadrature; exact for the
//! rectangular elements used), the stiffness applied element by element (matrix-free; all elements
//! share one 8x8 matrix), solved by Jacobi-preconditioned conjugate gradients to a relative residual
//! of 1e-12. Stresses are evaluated at any point from the displacement of the element holding it.

use crate::material::Elastic;
use crate::tensor::Sym2;

/// A solved mesh.
#[derive(Clone, Debug)]
pub struct StaticFe {
    pub nex: usize,
    pub ney: usize,
    pub width: f64,
    pub height: f64,
    pub elastic: Elastic,
    /// Nodal displacements `[u_x, u_y]` interleaved, node `j (nex + 1) + i` (m).
    pub u: Vec<f64>,
    /// CG iterations used.
    pub iterations: usize,
}

/// Shape-function derivatives of the Q4 on `[-1, 1]^2`, nodes counter-clockwise from (-1, -1).
fn dn(xi: f64, eta: f64) -> ([f64; 4], [f64; 4]) {
    (
        [
            -(1.0 - eta) / 4.0,
            (1.0 - eta) / 4.0,
            (1.0 + eta) / 4.0,
            -(1.0 + eta) / 4.0,
        ],
        [
            -(1.0 - xi) / 4.0,
            -(1.0 + xi) / 4.0,
            (1.0 + xi) / 4.0,
            (1.0 - xi) / 4.0,
        ],
    )
}

/// Strain-displacement matrix (3 x 8, engineering shear) at `(xi, eta)` of an `a x b` element.
fn bmat(xi: f64, eta: f64, a: f64, b: f64) -> [[f64; 8]; 3] {
    let (dxi, deta) = dn(xi, eta);
    let mut bm = [[0.0; 8]; 3];
    for k in 0..4 {
        let dx = dxi[k] * 2.0 / a;
        let dy = deta[k] * 2.0 / b;
        bm[0][2 * k] = dx;
        bm[1][2 * k + 1] = dy;
        bm[2][2 * k] = dy;
        bm[2][2 * k + 1] = dx;
    }
    bm
}

/// Plane-stress D on `[e_xx, e_yy, gamma_xy]`.
fn dmat(el: &Elastic) -> [[f64; 3]; 3] {
    let d = el.plate_modulus();
    [
        [d, d * el.nu, 0.0],
        [d * el.nu, d, 0.0],
        [0.0, 0.0, d * (1.0 - el.nu) / 2.0],
    ]
}

impl StaticFe {
    /// Solves the rectangle `width x height` (m) on `nex x ney` elements for the body force `body`
    /// (N/m3).
    pub fn solve(
        width: f64,
        height: f64,
        nex: usize,
        ney: usize,
        elastic: Elastic,
        body: [f64; 2],
    ) -> Result<StaticFe, String> {
        if nex == 0 || ney == 0 || !(width > 0.0 && height > 0.0) {
            return Err(format!("bad mesh {nex} x {ney} of {width} x {height} m"));
        }
        elastic.validate()?;
        let (a, b) = (width / nex as f64, height / ney as f64);
        let d = dmat(&elastic);
        // element stiffness, 2x2 Gauss
        let g = 1.0 / 3f64.sqrt();
        let mut ke = [[0.0; 8]; 8];
        for &xi in &[-g, g] {
            for &eta in &[-g, g] {
                let bm = bmat(xi, eta, a, b);
                let jac = a * b / 4.0;
                for r in 0..8 {
                    for c in 0..8 {
                        let mut s = 0.0;
                        for p in 0..3 {
                            for q in 0..3 {
                                s += bm[p][r] * d[p][q] * bm[q][c];
                            }
                        }
                        ke[r][c] += s * jac;
                    }
                }
            }
        }
        let nnx = nex + 1;
        let nn = nnx * (ney + 1);
        let ndof = 2 * nn;
        let conn = |ex: usize, ey: usize| -> [usize; 4] {
            let n0 = ey * nnx + ex;
            [n0, n0 + 1, n0 + nnx + 1, n0 + nnx]
        };
        // load: consistent nodal forces of a uniform body force, a b / 4 per element node
        let mut f = vec![0.0; ndof];
        for ey in 0..ney {
            for ex in 0..nex {
                for n in conn(ex, ey) {
                    f[2 * n] += body[0] * a * b / 4.0;
                    f[2 * n + 1] += body[1] * a * b / 4.0;
                }
            }
        }
        // fixed dofs: u_x on i = 0, u_y on j = 0
        let mut fixed = vec![false; ndof];
        for j in 0..=ney {
            fixed[2 * (j * nnx)] = true;
        }
        for i in 0..=nex {
            fixed[2 * i + 1] = true;
        }
        for (k, fx) in fixed.iter().enumerate() {
            if *fx {
                f[k] = 0.0;
            }
        }
        let matvec = |x: &[f64], y: &mut [f64]| {
            y.iter_mut().for_each(|v| *v = 0.0);
            for ey in 0..ney {
                for ex in 0..nex {
                    let c = conn(ex, ey);
                    let mut xe = [0.0; 8];
                    for k in 0..4 {
                        xe[2 * k] = x[2 * c[k]];
                        xe[2 * k + 1] = x[2 * c[k] + 1];
                    }
                    for r in 0..8 {
                        let mut s = 0.0;
                        for cc in 0..8 {
                            s += ke[r][cc] * xe[cc];
                        }
                        y[2 * c[r / 2] + r % 2] += s;
                    }
                }
            }
            for (k, fx) in fixed.iter().enumerate() {
                if *fx {
                    y[k] = x[k];
                }
            }
        };
        let mut diag = vec![0.0; ndof];
        for ey in 0..ney {
            for ex in 0..nex {
                let c = conn(ex, ey);
                for r in 0..8 {
                    diag[2 * c[r / 2] + r % 2] += ke[r][r];
                }
            }
        }
        for (k, fx) in fixed.iter().enumerate() {
            if *fx {
                diag[k] = 1.0;
            }
        }
        // preconditioned CG
        let mut x = vec![0.0; ndof];
        let mut r = f.clone();
        let mut z: Vec<f64> = r.iter().zip(&diag).map(|(r, d)| r / d).collect();
        let mut p = z.clone();
        let mut q = vec![0.0; ndof];
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let mut rz = dot(&r, &z);
        let fnorm = dot(&f, &f).sqrt();
        let mut it = 0;
        let max_it = 20 * ndof;
        while dot(&r, &r).sqrt() > 1e-12 * fnorm {
            if it >= max_it {
                return Err(format!("CG did not converge in {max_it} iterations"));
            }
            matvec(&p, &mut q);
            let alpha = rz / dot(&p, &q);
            for k in 0..ndof {
                x[k] += alpha * p[k];
                r[k] -= alpha * q[k];
            }
            for k in 0..ndof {
                z[k] = r[k] / diag[k];
            }
            let rz2 = dot(&r, &z);
            let beta = rz2 / rz;
            rz = rz2;
            for k in 0..ndof {
                p[k] = z[k] + beta * p[k];
            }
            it += 1;
        }
        Ok(StaticFe {
            nex,
            ney,
            width,
            height,
            elastic,
            u: x,
            iterations: it,
        })
    }

    fn locate(&self, x: f64, y: f64) -> (usize, usize, f64, f64) {
        let (a, b) = (self.width / self.nex as f64, self.height / self.ney as f64);
        let ex = ((x / a).floor().max(0.0) as usize).min(self.nex - 1);
        let ey = ((y / b).floor().max(0.0) as usize).min(self.ney - 1);
        let xi = 2.0 * (x - ex as f64 * a) / a - 1.0;
        let eta = 2.0 * (y - ey as f64 * b) / b - 1.0;
        (ex, ey, xi, eta)
    }

    fn element_u(&self, ex: usize, ey: usize) -> [f64; 8] {
        let nnx = self.nex + 1;
        let n0 = ey * nnx + ex;
        let c = [n0, n0 + 1, n0 + nnx + 1, n0 + nnx];
        let mut ue = [0.0; 8];
        for k in 0..4 {
            ue[2 * k] = self.u[2 * c[k]];
            ue[2 * k + 1] = self.u[2 * c[k] + 1];
        }
        ue
    }

    /// Stress (Pa) at `(x, y)` (m, clamped into the rectangle).
    pub fn stress_at(&self, x: f64, y: f64) -> Sym2 {
        let (ex, ey, xi, eta) = self.locate(x, y);
        let (a, b) = (self.width / self.nex as f64, self.height / self.ney as f64);
        let bm = bmat(xi.clamp(-1.0, 1.0), eta.clamp(-1.0, 1.0), a, b);
        let ue = self.element_u(ex, ey);
        let mut e = [0.0; 3];
        for p in 0..3 {
            for c in 0..8 {
                e[p] += bm[p][c] * ue[c];
            }
        }
        self.elastic.stress(Sym2::new(e[0], e[1], 0.5 * e[2]))
    }

    /// Stress (Pa) of element `(ex, ey)` at its centre, where the Q4 strain is superconvergent
    /// (second order on a uniform mesh, against first order elsewhere in the element).
    fn centre_stress(&self, ex: usize, ey: usize) -> Sym2 {
        let (a, b) = (self.width / self.nex as f64, self.height / self.ney as f64);
        let bm = bmat(0.0, 0.0, a, b);
        let ue = self.element_u(ex, ey);
        let mut e = [0.0; 3];
        for p in 0..3 {
            for c in 0..8 {
                e[p] += bm[p][c] * ue[c];
            }
        }
        self.elastic.stress(Sym2::new(e[0], e[1], 0.5 * e[2]))
    }

    /// Recovered stress (Pa) at `(x, y)` (m, clamped into the rectangle): the element-centre
    /// stresses interpolated bilinearly between the centres, extrapolated linearly from the two
    /// nearest centre rows or columns in the half-elements along the edges. Second order in the
    /// mesh size where the solution is smooth (the raw [`StaticFe::stress_at`] is first order:
    /// its strain is constant across an element in the direction of differentiation), and exact
    /// for a linear stress field (the nu = 0 solution). Needs at least 2 x 2 elements.
    pub fn stress_recovered(&self, x: f64, y: f64) -> Sym2 {
        let (a, b) = (self.width / self.nex as f64, self.height / self.ney as f64);
        let (x, y) = (x.clamp(0.0, self.width), y.clamp(0.0, self.height));
        // centre-grid coordinates: centre (i, j) at ((i + 1/2) a, (j + 1/2) b)
        let (gx, gy) = (x / a - 0.5, y / b - 0.5);
        let i = (gx.floor().max(0.0) as usize).min(self.nex.saturating_sub(2));
        let j = (gy.floor().max(0.0) as usize).min(self.ney.saturating_sub(2));
        let (tx, ty) = (gx - i as f64, gy - j as f64);
        let c = |di: usize, dj: usize| self.centre_stress(i + di, j + dj);
        let (s00, s10, s01, s11) = (c(0, 0), c(1, 0), c(0, 1), c(1, 1));
        let lerp = |p: f64, q: f64, t: f64| p + (q - p) * t;
        let mix =
            |f: fn(&Sym2) -> f64| lerp(lerp(f(&s00), f(&s10), tx), lerp(f(&s01), f(&s11), tx), ty);
        Sym2::new(mix(|s| s.xx), mix(|s| s.yy), mix(|s| s.xy))
    }

    /// Displacement (m) at `(x, y)`.
    pub fn displacement_at(&self, x: f64, y: f64) -> [f64; 2] {
        let (ex, ey, xi, eta) = self.locate(x, y);
        let ue = self.element_u(ex, ey);
        let n = [
            (1.0 - xi) * (1.0 - eta) / 4.0,
            (1.0 + xi) * (1.0 - eta) / 4.0,
            (1.0 + xi) * (1.0 + eta) / 4.0,
            (1.0 - xi) * (1.0 + eta) / 4.0,
        ];
        let mut u = [0.0; 2];
        for k in 0..4 {
            u[0] += n[k] * ue[2 * k];
            u[1] += n[k] * ue[2 * k + 1];
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nu0_reproduces_the_exact_1d_solution() {
        // nu = 0: sigma_yy = b_y (H - y) exactly, u_y = b_y (H y - y^2/2) / E, other stresses 0;
        // the bilinear mesh is exact at the nodes for this quadratic displacement
        let el = Elastic::new(1.0e6, 0.0);
        let by = -0.0515 / 2.0;
        let fe = StaticFe::solve(25e3, 50e3, 5, 10, el, [0.0, by]).unwrap();
        let uy = fe.displacement_at(25e3, 50e3)[1];
        let exact = by * (50e3 * 50e3 - 0.5 * 50e3 * 50e3) / 1e6;
        assert!((uy - exact).abs() < 1e-9 * exact.abs(), "{uy} vs {exact}");
        // Q4 strain e_yy is constant along y in an element: exact at the element centre
        let s = fe.stress_at(12.5e3, 27.5e3);
        assert!(
            (s.yy - by * 22.5e3).abs() < 1e-6 && s.xx.abs() < 1e-9 && s.xy.abs() < 1e-9,
            "{s:?}"
        );
        // the recovered stress is exact for this linear field everywhere, the edges included
        for (x, y) in [
            (0.0, 0.0),
            (1.0e3, 2.0e3),
            (12.5e3, 31.0e3),
            (25e3, 50e3),
            (24e3, 49.9e3),
        ] {
            let s = fe.stress_recovered(x, y);
            assert!((s.yy - by * (50e3 - y)).abs() < 1e-6, "({x}, {y}): {s:?}");
        }
    }

    /// With nu = 0.36 the recovered stress converges at second order at points inside the
    /// rectangle and at its edges (against first order for the raw element stress): the change from
    /// mesh h to h/2 falls by about 4 from one halving to the next.
    #[test]
    fn recovered_stress_converges_at_second_order() {
        let by = -0.0515 / 2.0;
        let fe: Vec<StaticFe> = [(10, 20), (20, 40), (40, 80)]
            .iter()
            .map(|&(nx, ny)| {
                StaticFe::solve(25e3, 50e3, nx, ny, Elastic::seed(), [0.0, by]).unwrap()
            })
            .collect();
        for (x, y) in [
            (7.3e3, 13.1e3),
            (0.0, 20.0e3),
            (25e3, 31.7e3),
            (11.1e3, 50e3),
        ] {
            let s: Vec<f64> = fe.iter().map(|f| f.stress_recovered(x, y).yy).collect();
            let ratio = (s[1] - s[0]).abs() / (s[2] - s[1]).abs();
            assert!(ratio > 3.0, "({x}, {y}): {s:?}, ratio {ratio}");
        }
    }
}
