//! Small plane tensors used everywhere: symmetric 2x2 (stress, strain) and unit directions.
//!
//! Components are tensor components: `xy` of a strain is half the engineering shear strain.
//! Units are whatever the quantity carries (Pa for stress, 1 for strain).

use serde::{Deserialize, Serialize};
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// Symmetric 2x2 tensor `[[xx, xy], [xy, yy]]`, laid out as three `f64` in this order (the
/// solver's vector P2G and G2P load and store four of them as three 4-wide vectors, eight as three
/// 8-wide ones).
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[repr(C)]
pub struct Sym2 {
    pub xx: f64,
    pub yy: f64,
    pub xy: f64,
}

/// Principal values `s1 >= s2` and the angle (rad, from +x, in (-pi/2, pi/2]) of the `s1` direction.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Principal {
    pub s1: f64,
    pub s2: f64,
    pub angle: f64,
}

impl Sym2 {
    pub const ZERO: Sym2 = Sym2 {
        xx: 0.0,
        yy: 0.0,
        xy: 0.0,
    };

    #[inline]
    pub const fn new(xx: f64, yy: f64, xy: f64) -> Self {
        Sym2 { xx, yy, xy }
    }

    /// `s * I`.
    #[inline]
    pub const fn iso(s: f64) -> Self {
        Sym2 {
            xx: s,
            yy: s,
            xy: 0.0,
        }
    }

    #[inline]
    pub fn trace(&self) -> f64 {
        self.xx + self.yy
    }

    /// Double contraction `A : B`.
    #[inline]
    pub fn ddot(&self, o: &Sym2) -> f64 {
        self.xx * o.xx + self.yy * o.yy + 2.0 * self.xy * o.xy
    }

    /// Frobenius norm.
    #[inline]
    pub fn norm(&self) -> f64 {
        self.ddot(self).sqrt()
    }

    /// `sym(a (x) b) = (a b^T + b a^T) / 2`.
    #[inline]
    pub fn sym_outer(a: [f64; 2], b: [f64; 2]) -> Self {
        Sym2 {
            xx: a[0] * b[0],
            yy: a[1] * b[1],
            xy: 0.5 * (a[0] * b[1] + a[1] * b[0]),
        }
    }

    /// `a . S . b`.
    #[inline]
    pub fn contract(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        a[0] * (self.xx * b[0] + self.xy * b[1]) + a[1] * (self.xy * b[0] + self.yy * b[1])
    }

    /// `S . a`.
    #[inline]
    pub fn apply(&self, a: [f64; 2]) -> [f64; 2] {
        [
            self.xx * a[0] + self.xy * a[1],
            self.xy * a[0] + self.yy * a[1],
        ]
    }

    /// `R(theta) S R(theta)^T`: the tensor rotated counter-clockwise by `theta` (rad).
    #[inline]
    pub fn rotated(&self, theta: f64) -> Self {
        let (s, c) = theta.sin_cos();
        self.rotated_sc(s, c)
    }

    /// As [`Sym2::rotated`] with `sin`, `cos` of the angle given.
    #[inline]
    pub fn rotated_sc(&self, s: f64, c: f64) -> Self {
        let (c2, s2, cs) = (c * c, s * s, c * s);
        Sym2 {
            xx: c2 * self.xx - 2.0 * cs * self.xy + s2 * self.yy,
            yy: s2 * self.xx + 2.0 * cs * self.xy + c2 * self.yy,
            xy: cs * (self.xx - self.yy) + (c2 - s2) * self.xy,
        }
    }

    /// As [`Sym2::rotated`] with `sin`, `cos` of twice the angle given: the mean stress is kept
    /// and the deviatoric part `[(xx - yy)/2, xy]` turns by `2 theta`. The same rotation as
    /// [`Sym2::rotated_sc`] to round-off, in 12 flops instead of 19 and with a shorter dependency
    /// chain. (The MPM's intact points turn by the increment form of the same rotation,
    /// `rotate_intact` in `mpm/solver.rs`.)
    #[inline(always)]
    pub fn rotated_double_sc(&self, s2: f64, c2: f64) -> Self {
        let p = 0.5 * (self.xx + self.yy);
        let d = 0.5 * (self.xx - self.yy);
        let dr = c2 * d - s2 * self.xy;
        Sym2 {
            xx: p + dr,
            yy: p - dr,
            xy: s2 * d + c2 * self.xy,
        }
    }

    /// Principal values and direction.
    pub fn principal(&self) -> Principal {
        let p = 0.5 * (self.xx + self.yy);
        let d = 0.5 * (self.xx - self.yy);
        let q = d.hypot(self.xy);
        let angle = if q == 0.0 {
            0.0
        } else {
            0.5 * self.xy.atan2(d)
        };
        Principal {
            s1: p + q,
            s2: p - q,
            angle,
        }
    }

    /// Tensor with principal values `s1`, `s2`, the `s1` direction at `angle` (rad).
    pub fn from_principal(s1: f64, s2: f64, angle: f64) -> Self {
        Sym2::new(s1, s2, 0.0).rotated(angle)
    }

    #[inline]
    pub fn is_finite(&self) -> bool {
        self.xx.is_finite() && self.yy.is_finite() && self.xy.is_finite()
    }

    #[inline]
    pub fn max_abs(&self) -> f64 {
        self.xx.abs().max(self.yy.abs()).max(self.xy.abs())
    }
}

impl Add for Sym2 {
    type Output = Sym2;
    #[inline]
    fn add(self, o: Sym2) -> Sym2 {
        Sym2::new(self.xx + o.xx, self.yy + o.yy, self.xy + o.xy)
    }
}
impl Sub for Sym2 {
    type Output = Sym2;
    #[inline]
    fn sub(self, o: Sym2) -> Sym2 {
        Sym2::new(self.xx - o.xx, self.yy - o.yy, self.xy - o.xy)
    }
}
impl Neg for Sym2 {
    type Output = Sym2;
    #[inline]
    fn neg(self) -> Sym2 {
        Sym2::new(-self.xx, -self.yy, -self.xy)
    }
}
impl Mul<Sym2> for f64 {
    type Output = Sym2;
    #[inline]
    fn mul(self, o: Sym2) -> Sym2 {
        Sym2::new(self * o.xx, self * o.yy, self * o.xy)
    }
}
impl Mul<f64> for Sym2 {
    type Output = Sym2;
    #[inline]
    fn mul(self, s: f64) -> Sym2 {
        s * self
    }
}
impl AddAssign for Sym2 {
    #[inline]
    fn add_assign(&mut self, o: Sym2) {
        *self = *self + o;
    }
}
impl SubAssign for Sym2 {
    #[inline]
    fn sub_assign(&mut self, o: Sym2) {
        *self = *self - o;
    }
}

/// Unit vector at angle `theta` (rad) from +x.
#[inline]
pub fn unit(theta: f64) -> [f64; 2] {
    let (s, c) = theta.sin_cos();
    [c, s]
}

/// `(sin theta, cos theta)`, trig-free for the small angles of a spin increment: for
/// `|theta| < 1e-4` the Taylor polynomials to `theta^3` and `theta^4`, for `|theta| < 2^-8` those to `theta^7` (sine) and `theta^8` (cosine), whose
/// truncation errors (`< theta^8/40320` relative, below 1e-19) lie under the f64 round-off, so the
/// rotation stays orthogonal to round-off; larger angles take `f64::sin_cos`.
#[inline(always)]
pub fn small_sin_cos(theta: f64) -> (f64, f64) {
    let a = theta.abs();
    if a < 1e-4 {
        // truncation errors below theta^4/120 < 1e-18 (sine) and theta^6/720 (cosine), relative
        let x2 = theta * theta;
        (
            theta * (1.0 - x2 * (1.0 / 6.0)),
            1.0 - x2 * 0.5 * (1.0 - x2 * (1.0 / 12.0)),
        )
    } else if a < 0.00390625 {
        let x2 = theta * theta;
        let s = theta
            * (1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0) * (1.0 - x2 * (1.0 / 42.0))));
        let c = 1.0
            - x2 * 0.5
                * (1.0 - x2 * (1.0 / 12.0) * (1.0 - x2 * (1.0 / 30.0) * (1.0 - x2 * (1.0 / 56.0))));
        (s, c)
    } else {
        theta.sin_cos()
    }
}

/// Wraps an angle of an undirected line (a crack normal `n` and `-n` are the same lead)
/// into (-pi/2, pi/2]. An angle already there is returned as it is (the common case: a crack
/// normal turned by a spin increment); others by the remainder modulo pi.
#[inline]
pub fn wrap_line_angle(theta: f64) -> f64 {
    let pi = std::f64::consts::PI;
    if theta > -0.5 * pi && theta <= 0.5 * pi {
        return theta;
    }
    let mut a = theta.rem_euclid(pi);
    if a > 0.5 * pi {
        a -= pi;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn principal_roundtrip(xx in -1e3..1e3f64, yy in -1e3..1e3f64, xy in -1e3..1e3f64) {
            let s = Sym2::new(xx, yy, xy);
            let p = s.principal();
            prop_assert!(p.s1 >= p.s2);
            let back = Sym2::from_principal(p.s1, p.s2, p.angle);
            prop_assert!((back - s).norm() <= 1e-9 * (1.0 + s.norm()));
            // s1 direction is an eigenvector
            let n = unit(p.angle);
            let sn = s.apply(n);
            prop_assert!((sn[0] - p.s1 * n[0]).abs() + (sn[1] - p.s1 * n[1]).abs() <= 1e-9 * (1.0 + s.norm()));
        }

        #[test]
        fn rotation_preserves_invariants(xx in -1e3..1e3f64, yy in -1e3..1e3f64, xy in -1e3..1e3f64, th in -7.0..7.0f64) {
            let s = Sym2::new(xx, yy, xy);
            let r = s.rotated(th);
            prop_assert!((r.trace() - s.trace()).abs() <= 1e-9 * (1.0 + s.norm()));
            prop_assert!((r.norm() - s.norm()).abs() <= 1e-9 * (1.0 + s.norm()));
            // n.S.n in the rotated frame equals (R^T n).S.(R^T n)
            let n = unit(0.3);
            let m = unit(0.3 - th);
            prop_assert!((r.contract(n, n) - s.contract(m, m)).abs() <= 1e-9 * (1.0 + s.norm()));
        }
    }

    #[test]
    fn wrap() {
        let pi = std::f64::consts::PI;
        assert!((wrap_line_angle(pi) - 0.0).abs() < 1e-15);
        assert!((wrap_line_angle(0.75 * pi) + 0.25 * pi).abs() < 1e-15);
        assert!((wrap_line_angle(-0.75 * pi) - 0.25 * pi).abs() < 1e-15);
    }
}
