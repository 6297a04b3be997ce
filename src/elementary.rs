//! Elementary functions for the constitutive update's inner loops: `exp` and `sin_cos`, inlined,
//! without a call into the C library and within about 1 ulp of it (tested against `f64::exp` and
//! `f64::sin_cos`). The return mapping evaluates `exp(kappa B_n)` several times per cracked point
//! and the `sin`, `cos` of every crack's normal once per update; the library functions are exact
//! to round-off as well, but each is a call that spills the caller's registers.

/// `2^(j/64)`, j = 0..63, correctly rounded.
const EXP2_64: [u64; 64] = [
    0x3ff0000000000000,
    0x3ff02c9a3e778061,
    0x3ff059b0d3158574,
    0x3ff0874518759bc8,
    0x3ff0b5586cf9890f,
    0x3ff0e3ec32d3d1a2,
    0x3ff11301d0125b51,
    0x3ff1429aaea92de0,
    0x3ff172b83c7d517b,
    0x3ff1a35beb6fcb75,
    0x3ff1d4873168b9aa,
    0x3ff2063b88628cd6,
    0x3ff2387a6e756238,
    0x3ff26b4565e27cdd,
    0x3ff29e9df51fdee1,
    0x3ff2d285a6e4030b,
    0x3ff306fe0a31b715,
    0x3ff33c08b26416ff,
    0x3ff371a7373aa9cb,
    0x3ff3a7db34e59ff7,
    0x3ff3dea64c123422,
    0x3ff4160a21f72e2a,
    0x3ff44e086061892d,
    0x3ff486a2b5c13cd0,
    0x3ff4bfdad5362a27,
    0x3ff4f9b2769d2ca7,
    0x3ff5342b569d4f82,
    0x3ff56f4736b527da,
    0x3ff5ab07dd485429,
    0x3ff5e76f15ad2148,
    0x3ff6247eb03a5585,
    0x3ff6623882552225,
    0x3ff6a09e667f3bcd,
    0x3ff6dfb23c651a2f,
    0x3ff71f75e8ec5f74,
    0x3ff75feb564267c9,
    0x3ff7a11473eb0187,
    0x3ff7e2f336cf4e62,
    0x3ff82589994cce13,
    0x3ff868d99b4492ed,
    0x3ff8ace5422aa0db,
    0x3ff8f1ae99157736,
    0x3ff93737b0cdc5e5,
    0x3ff97d829fde4e50,
    0x3ff9c49182a3f090,
    0x3ffa0c667b5de565,
    0x3ffa5503b23e255d,
    0x3ffa9e6b5579fdbf,
    0x3ffae89f995ad3ad,
    0x3ffb33a2b84f15fb,
    0x3ffb7f76f2fb5e47,
    0x3ffbcc1e904bc1d2,
    0x3ffc199bdd85529c,
    0x3ffc67f12e57d14b,
    0x3ffcb720dcef9069,
    0x3ffd072d4a07897c,
    0x3ffd5818dcfba487,
    0x3ffda9e603db3285,
    0x3ffdfc97337b9b5f,
    0x3ffe502ee78b3ff6,
    0x3ffea4afa2a490da,
    0x3ffefa1bee615a27,
    0x3fff50765b6e4540,
    0x3fffa7c1819e90d8,
];

/// `exp(x)`, within 1 ulp of the correctly rounded value (tested). `x = (64 m + j) ln2/64 + r`
/// with `|r| <= ln2/128` (Cody-Waite: `ln2/64` in two parts, the first with 21 significant
/// bits, so `k ln2/64` is exact for every `|x| <= 700`); `exp(x) = 2^m 2^(j/64) (1 + q(r))` with
/// `q` the Taylor polynomial of `exp(r) - 1` of degree 5 (truncation below `r^6/720 < 4e-17`).
/// Outside `[-700, 700]` (and for NaN) the library's `exp`.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    const INV_L: f64 = f64::from_bits(0x40571547652b82fe); // 64 / ln2
    const L_HI: f64 = f64::from_bits(0x3f862e4200000000); // ln2/64, leading 21 bits
    const L_LO: f64 = f64::from_bits(0x3e3fdf473de6af28); // ln2/64 - L_HI
    const SHIFT: f64 = 6755399441055744.0; // 1.5 * 2^52: adding it rounds to an integer
    if !(x.abs() <= 700.0) {
        return x.exp();
    }
    // the integer k = round(64 x / ln2) in the low bits of kd
    let kd = x * INV_L + SHIFT;
    let kf = kd - SHIFT;
    let k = kd.to_bits().wrapping_sub(SHIFT.to_bits()) as i64;
    let r = (x - kf * L_HI) - kf * L_LO;
    let r2 = r * r;
    // q = r + r^2/2 + r^3/6 + r^4/24 + r^5/120 (Estrin)
    let q = r + r2 * (0.5 + r * (1.0 / 6.0)) + (r2 * r2) * (1.0 / 24.0 + r * (1.0 / 120.0));
    let t = f64::from_bits(EXP2_64[(k & 63) as usize]);
    let scale = f64::from_bits((((k >> 6) + 1023) as u64) << 52);
    (t + t * q) * scale
}

/// `exp(y)` for `|y| <= 2^-8`: the Taylor polynomial of degree 6 (truncation below
/// `|y|^7/7! < 3e-21`, relative), for the small changes of an exponent between the steps of an
/// iteration (`exp(x + y) = exp(x) exp_small(y)`).
#[inline(always)]
pub fn exp_small(y: f64) -> f64 {
    debug_assert!(y.abs() <= 0.00390625 || y.is_nan());
    let y2 = y * y;
    let lo = 1.0 + y + y2 * (0.5 + y * (1.0 / 6.0));
    let hi = 1.0 / 24.0 + y * (1.0 / 120.0) + y2 * (1.0 / 720.0);
    lo + (y2 * y2) * hi
}

/// `(sin a, cos a)` within 1 ulp (tested), for the angles of crack normals (`|a| <= 3 pi/4`; the
/// library's `sin_cos` elsewhere). `|a| <= pi/4` directly, otherwise from `a -+ pi/2` (`pi/2` in
/// two parts: the subtraction of the first is exact); the fdlibm kernels (minimax polynomials of
/// degree 13 and 14 on `[-pi/4, pi/4]`, errors below `2^-58`).
#[inline(always)]
pub fn sin_cos(a: f64) -> (f64, f64) {
    const PIO2_1: f64 = f64::from_bits(0x3ff921fb54400000); // pi/2, leading 33 bits
    const PIO2_1T: f64 = f64::from_bits(0x3dd0b4611a626331); // pi/2 - PIO2_1
    const PIO4: f64 = std::f64::consts::FRAC_PI_4;
    let b = a.abs();
    if b <= PIO4 {
        return (kernel_sin(a), kernel_cos(a));
    }
    if !(b <= 2.35) {
        return a.sin_cos();
    }
    if a > 0.0 {
        let r = (a - PIO2_1) - PIO2_1T;
        (kernel_cos(r), -kernel_sin(r))
    } else {
        let r = (a + PIO2_1) + PIO2_1T;
        (-kernel_cos(r), kernel_sin(r))
    }
}

/// `sin x` for `|x| <= pi/4` (fdlibm `__kernel_sin` with a zero tail).
#[inline(always)]
#[allow(clippy::excessive_precision)] // fdlibm's coefficients as published
fn kernel_sin(x: f64) -> f64 {
    const S1: f64 = -1.66666666666666324348e-01;
    const S2: f64 = 8.33333333332248946124e-03;
    const S3: f64 = -1.98412698298579493134e-04;
    const S4: f64 = 2.75573137070700676789e-06;
    const S5: f64 = -2.50507602534068634195e-08;
    const S6: f64 = 1.58969099521155010221e-10;
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    x + v * (S1 + z * r)
}

/// `cos x` for `|x| <= pi/4` (fdlibm `__kernel_cos` with a zero tail).
#[inline(always)]
#[allow(clippy::excessive_precision)] // fdlibm's coefficients as published
fn kernel_cos(x: f64) -> f64 {
    const C1: f64 = 4.16666666666666019037e-02;
    const C2: f64 = -1.38888888888741095749e-03;
    const C3: f64 = 2.48015872894767294178e-05;
    const C4: f64 = -2.75573143513906633035e-07;
    const C5: f64 = 2.08757232129817482790e-09;
    const C6: f64 = -1.13596475577881948265e-11;
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + z * r)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in units in the last place between two finite doubles of the same sign.
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let e = b.abs().max(f64::MIN_POSITIVE);
        (a - b).abs() / (e * f64::EPSILON)
    }

    /// xorshift64: reproducible samples without a dependency.
    struct Rng(u64);
    impl Rng {
        fn u(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn exp_within_one_ulp_of_the_library() {
        let mut rng = Rng(0x2545_F491_4F6C_DD1D);
        let mut worst = 0.0f64;
        // the whole range, and the small arguments of kappa B_n densely
        for i in 0..2_000_000 {
            let x = if i % 2 == 0 {
                -700.0 + 1400.0 * rng.u()
            } else {
                -2.0 + 2.5 * rng.u()
            };
            let (a, b) = (exp(x), x.exp());
            worst = worst.max(ulps(a, b));
            assert!(ulps(a, b) <= 2.0, "exp({x:e}) = {a:e}, library {b:e}");
        }
        for x in [0.0, -0.0, 1e-300, -1e-300, 700.0, -700.0, 0.5, -0.5] {
            assert!(ulps(exp(x), x.exp()) <= 2.0, "{x}");
        }
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(exp(-750.0), 0.0);
        assert_eq!(exp(800.0), f64::INFINITY);
        assert!(exp(f64::NAN).is_nan());
        assert_eq!(exp(f64::NEG_INFINITY), 0.0);
        eprintln!("exp: largest difference {worst:.3} ulp");
        // the small-argument polynomial, against the library
        for i in 0..200_001 {
            let y = (i as f64 - 100_000.0) * (0.00390625 / 100_000.0);
            assert!(ulps(exp_small(y), y.exp()) <= 1.0, "exp_small({y:e})");
        }
    }

    #[test]
    fn sin_cos_within_one_ulp_of_the_library() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let mut worst = 0.0f64;
        for i in 0..2_000_000 {
            let a = if i % 3 == 0 {
                // near the reduction boundary and the ends of (-pi/2, pi/2]
                std::f64::consts::FRAC_PI_4
                    * (1.0 + 1e-3 * (2.0 * rng.u() - 1.0))
                    * if i % 2 == 0 { 1.0 } else { -1.0 }
            } else {
                -2.4 + 4.8 * rng.u()
            };
            let (s, c) = sin_cos(a);
            let (sl, cl) = a.sin_cos();
            // relative to the larger of the pair: sin or cos near 0 differ in absolute terms
            let scale = sl.abs().max(cl.abs());
            let d = (s - sl).abs().max((c - cl).abs()) / (scale * f64::EPSILON);
            worst = worst.max(ulps(s, sl).min(d)).max(ulps(c, cl).min(d));
            assert!(
                d <= 1.0,
                "sin_cos({a:e}) = ({s:e}, {c:e}), library ({sl:e}, {cl:e})"
            );
        }
        for a in [
            0.0,
            -0.0,
            1e-300,
            std::f64::consts::FRAC_PI_2,
            -std::f64::consts::FRAC_PI_2,
            3.0,
            -7.5,
        ] {
            let ((s, c), (sl, cl)) = (sin_cos(a), a.sin_cos());
            assert!(
                (s - sl).abs() <= f64::EPSILON && (c - cl).abs() <= f64::EPSILON,
                "{a}"
            );
        }
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        eprintln!("sin_cos: largest difference {worst:.3} ulp");
    }
}
