//! Stress recovery for output and comparison: the points' stresses smoothed through the grid.
//!
//! `sigma_i = sum_p N_ip m_p sigma_p / sum_p N_ip m_p` on the nodes (mass-weighted, with the run's
//! shape functions), and back to the points `sigma~_p = sum_i N_ip sigma_i` (a partition of unity,
//! so a uniform stress is kept exactly). The bilinear and GIMP shape functions leave a stress that
//! is constant across a cell in the direction of its gradient (each point sees the cell's constant
//! strain increment): the cell means are accurate to second order, the points to first. The
//! recovery averages each node's neighbourhood, which removes that cell-wise error inside the ice
//! and leaves a first-order error only in the cell along free edges and shores (a node there sees
//! the ice on one side only). It changes nothing in the run: the points keep their own stresses,
//! which the constitutive model advances; the recovered field is for reading (output,
//! comparison with references). Cost: one pass over the points to the nodes and one back (about a
//! P2G and a G2P of a step), and a grid-sized buffer; nothing per step.

use super::grid::Grid;
use super::particles::Particles;
use super::shape::{Bspline2, Gimp, Linear, Shape, ShapeKind};
use super::solver::Mpm;
use crate::tensor::Sym2;

/// The recovered stress of every point (Pa), in the points' current order.
pub fn recovered_stress(m: &Mpm) -> Vec<Sym2> {
    let (g, p) = (m.grid(), m.particles());
    match m.cfg().shape {
        ShapeKind::Linear => recover::<Linear>(g, p),
        ShapeKind::Gimp => recover::<Gimp>(g, p),
        ShapeKind::Bspline2 => recover::<Bspline2>(g, p),
    }
}

/// The weights of point `k`: base node and 1D weights along x and y.
fn weights<S: Shape>(g: &Grid, p: &Particles, k: usize) -> (usize, [f64; 3], [f64; 3]) {
    let inv = 1.0 / g.dx;
    let (lx, ly) = (p.half_width_x[k] / g.dx, p.half_width_y[k] / g.dx);
    // SAFETY: the model's points lie in the grid domain (checked at every step) and, for GIMP,
    // have half-widths in (0, dx/2] (checked likewise)
    let (bi, wx, _) = unsafe { S::eval((p.x[k] - g.x0) * inv, lx) };
    let (bj, wy, _) = unsafe { S::eval((p.y[k] - g.y0) * inv, ly) };
    (g.index(bi, bj), wx, wy)
}

fn recover<S: Shape>(g: &Grid, p: &Particles) -> Vec<Sym2> {
    let rl = g.row_len();
    // [mass, m sxx, m syy, m sxy] per node
    let mut nodes = vec![[0.0; 4]; g.len()];
    for k in 0..p.len() {
        let (base, wx, wy) = weights::<S>(g, p, k);
        let (m, s) = (p.mass[k], p.stress[k]);
        for jb in 0..S::N {
            for ia in 0..S::N {
                let w = wx[ia] * wy[jb] * m;
                let nd = &mut nodes[base + jb * rl + ia];
                nd[0] += w;
                nd[1] += w * s.xx;
                nd[2] += w * s.yy;
                nd[3] += w * s.xy;
            }
        }
    }
    for nd in &mut nodes {
        if nd[0] > 0.0 {
            let im = 1.0 / nd[0];
            nd[1] *= im;
            nd[2] *= im;
            nd[3] *= im;
        }
    }
    (0..p.len())
        .map(|k| {
            let (base, wx, wy) = weights::<S>(g, p, k);
            let mut s = [0.0; 3];
            for jb in 0..S::N {
                for ia in 0..S::N {
                    let w = wx[ia] * wy[jb];
                    let nd = &nodes[base + jb * rl + ia];
                    for c in 0..3 {
                        s[c] += w * nd[c + 1];
                    }
                }
            }
            Sym2::new(s[0], s[1], s[2])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::load_scene_text;

    /// A uniform stress is recovered exactly, and a linear one exactly inside the ice (up to round-off)
    /// for every shape: the smoothing is a weighted average whose weights reproduce linear fields
    /// where a node's neighbourhood is full.
    #[test]
    fn uniform_and_interior_linear_stresses_are_kept() {
        let text = include_str!("../../mpm/schulkes-calc1-nu0.toml");
        for shape in ["linear", "gimp", "bspline2"] {
            let sets = vec![
                format!("solver.shape=\"{shape}\""),
                "grid.cell=2500".into(),
                "output.times=[]".into(),
            ];
            let s = load_scene_text(text, std::path::Path::new("nu0.toml"), &sets).unwrap();
            let mut m = crate::mpm::run::build(&s, Some(1)).unwrap();
            let p = m.particles_mut();
            for k in 0..p.len() {
                p.stress[k] = Sym2::new(3.0, -2.0 + 1e-3 * p.y[k], 0.5 + 2e-4 * p.x[k]);
            }
            let r = recovered_stress(&m);
            let p = m.particles();
            for k in 0..p.len() {
                // a full neighbourhood: three cells (7.5 km) from every edge of the ice
                if p.x[k] > 7.5e3 && p.x[k] < 17.5e3 && p.y[k] > 7.5e3 && p.y[k] < 42.5e3 {
                    let d = r[k] - p.stress[k];
                    assert!(
                        d.max_abs() < 1e-9,
                        "{shape}: point {k} {:?} vs {:?}",
                        r[k],
                        p.stress[k]
                    );
                }
                assert!(
                    (r[k].xx - 3.0).abs() < 1e-12,
                    "{shape}: uniform sxx {}",
                    r[k].xx
                );
            }
        }
    }
}
