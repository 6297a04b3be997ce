//! The x86-64 lane types: [`F64x4`] (AVX2) and [`F64x8`] (AVX-512F), and the node-field vectors
//! [`Q4`], [`Q2`] both use. The only module of the crate that names `std::arch`.
//!
//! The types are private to [`super`]: a value of one exists only inside [`run_avx2`] or
//! [`run_avx512`], which [`super::dispatch`] calls after checking the CPU. Their methods are
//! `#[inline(always)]` wrappers of single instructions (or short shuffles), so that a kernel
//! generic over [`Lanes`] compiles, inside those two functions, to the level's instructions.

use super::{Kernel, Lanes, MAX_LANES, Pair, Quad, Simd};
use std::arch::x86_64::*;

/// Four `f64` lanes in a 256-bit register.
#[derive(Copy, Clone)]
pub(super) struct F64x4(__m256d);

/// Eight `f64` lanes in a 512-bit register.
#[derive(Copy, Clone)]
pub(super) struct F64x8(__m512d);

/// Four adjacent node fields.
#[derive(Copy, Clone)]
pub(super) struct Q4(__m256d);

/// Two adjacent node fields.
#[derive(Copy, Clone)]
pub(super) struct Q2(__m128d);

/// The widest level this CPU runs (detected once by `std`, then cached).
pub(super) fn cpu_level() -> Simd {
    if !std::arch::is_x86_feature_detected!("avx2") {
        Simd::Off
    } else if std::arch::is_x86_feature_detected!("avx512f") {
        Simd::Avx512
    } else {
        Simd::Avx2
    }
}

/// Runs `k` four lanes wide.
///
/// # Safety
/// The CPU has AVX2.
#[target_feature(enable = "avx2")]
pub(super) unsafe fn run_avx2<K: Kernel>(k: K) -> K::Output {
    k.run::<F64x4>()
}

/// Runs `k` eight lanes wide.
///
/// # Safety
/// The CPU has AVX2 and AVX-512F.
#[target_feature(enable = "avx2,avx512f")]
pub(super) unsafe fn run_avx512<K: Kernel>(k: K) -> K::Output {
    k.run::<F64x8>()
}

/// The 4x4 transpose of `(a, b, c, d)`: `([a0 b0 c0 d0], [a1 b1 c1 d1], ...)`.
#[inline(always)]
unsafe fn transpose4(a: __m256d, b: __m256d, c: __m256d, d: __m256d) -> [__m256d; 4] {
    unsafe {
        let (t0, t1) = (_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b));
        let (t2, t3) = (_mm256_unpacklo_pd(c, d), _mm256_unpackhi_pd(c, d));
        [
            _mm256_permute2f128_pd::<0x20>(t0, t2),
            _mm256_permute2f128_pd::<0x20>(t1, t3),
            _mm256_permute2f128_pd::<0x31>(t0, t2),
            _mm256_permute2f128_pd::<0x31>(t1, t3),
        ]
    }
}

/// The operations that are one instruction at either width (`$p`: the width's intrinsic prefix).
macro_rules! elementwise {
    ($t:ident, $v:ty, $set1:ident, $loadu:ident, $storeu:ident, $add:ident, $sub:ident,
     $mul:ident, $div:ident, $sqrt:ident, $max:ident) => {
        #[inline(always)]
        fn splat(v: f64) -> Self {
            $t(unsafe { $set1(v) })
        }
        #[inline(always)]
        unsafe fn load(p: *const f64) -> Self {
            $t(unsafe { $loadu(p) })
        }
        #[inline(always)]
        unsafe fn store(self, p: *mut f64) {
            unsafe { $storeu(p, self.0) }
        }
        #[inline(always)]
        fn add(self, b: Self) -> Self {
            $t(unsafe { $add(self.0, b.0) })
        }
        #[inline(always)]
        fn sub(self, b: Self) -> Self {
            $t(unsafe { $sub(self.0, b.0) })
        }
        #[inline(always)]
        fn mul(self, b: Self) -> Self {
            $t(unsafe { $mul(self.0, b.0) })
        }
        #[inline(always)]
        fn div(self, b: Self) -> Self {
            $t(unsafe { $div(self.0, b.0) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            $t(unsafe { $sqrt(self.0) })
        }
        #[inline(always)]
        fn max(self, b: Self) -> Self {
            $t(unsafe { $max(self.0, b.0) })
        }
        #[inline(always)]
        fn reduce_max(self) -> f64 {
            let mut v = [0.0f64; MAX_LANES];
            unsafe { $storeu(v.as_mut_ptr(), self.0) };
            v[1..Self::N].iter().fold(v[0], |m, &x| m.max(x))
        }
    };
}

impl Lanes for F64x4 {
    const N: usize = 4;
    type Mask = __m256d;
    type Quad = Q4;
    type Pair = Q2;

    elementwise!(
        F64x4,
        __m256d,
        _mm256_set1_pd,
        _mm256_loadu_pd,
        _mm256_storeu_pd,
        _mm256_add_pd,
        _mm256_sub_pd,
        _mm256_mul_pd,
        _mm256_div_pd,
        _mm256_sqrt_pd,
        _mm256_max_pd
    );

    #[inline(always)]
    fn neg(self) -> Self {
        F64x4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F64x4(unsafe { _mm256_and_pd(self.0, _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX))) })
    }
    #[inline(always)]
    fn trunc(self) -> Self {
        F64x4(unsafe { _mm256_round_pd::<{ _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC }>(self.0) })
    }
    #[inline(always)]
    fn lt(self, b: Self) -> __m256d {
        unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn le(self, b: Self) -> __m256d {
        unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn ge(self, b: Self) -> __m256d {
        unsafe { _mm256_cmp_pd::<_CMP_GE_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn gt(self, b: Self) -> __m256d {
        unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn and(a: __m256d, b: __m256d) -> __m256d {
        unsafe { _mm256_and_pd(a, b) }
    }
    #[inline(always)]
    fn and_not(a: __m256d, b: __m256d) -> __m256d {
        unsafe { _mm256_andnot_pd(b, a) }
    }
    #[inline(always)]
    fn select(m: __m256d, a: Self, b: Self) -> Self {
        F64x4(unsafe { _mm256_blendv_pd(b.0, a.0, m) })
    }
    #[inline(always)]
    fn bits(m: __m256d) -> u64 {
        (unsafe { _mm256_movemask_pd(m) }) as u64
    }
    #[inline(always)]
    fn mask(b: u64) -> __m256d {
        unsafe {
            let lanes = _mm256_setr_epi64x(1, 2, 4, 8);
            let v = _mm256_and_si256(_mm256_set1_epi64x(b as i64), lanes);
            _mm256_castsi256_pd(_mm256_cmpeq_epi64(v, lanes))
        }
    }
    #[inline(always)]
    unsafe fn store_index(self, idx: *mut u32) {
        unsafe { _mm_storeu_si128(idx as *mut __m128i, _mm256_cvttpd_epi32(self.0)) }
    }
    #[inline(always)]
    fn all_equal(self) -> bool {
        unsafe {
            let first = _mm256_permute4x64_pd::<0>(self.0);
            _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_EQ_OQ>(self.0, first)) == 0xF
        }
    }
    #[inline(always)]
    unsafe fn zero_bytes(p: *const u8) -> __m256d {
        unsafe {
            let b = _mm_cvtsi32_si128((p as *const i32).read_unaligned());
            let v = _mm256_cvtepu8_epi64(b);
            _mm256_castsi256_pd(_mm256_cmpeq_epi64(v, _mm256_setzero_si256()))
        }
    }
    #[inline(always)]
    unsafe fn gather_quads(q: &[*const f64; MAX_LANES]) -> [Self; 4] {
        unsafe {
            let (r0, r1) = (_mm256_loadu_pd(q[0]), _mm256_loadu_pd(q[1]));
            let (r2, r3) = (_mm256_loadu_pd(q[2]), _mm256_loadu_pd(q[3]));
            let [a, b, c, d] = transpose4(r0, r1, r2, r3);
            [F64x4(a), F64x4(b), F64x4(c), F64x4(d)]
        }
    }
    #[inline(always)]
    unsafe fn splat_quad(q: *const f64) -> [Self; 4] {
        unsafe {
            [
                F64x4(_mm256_broadcast_sd(&*q)),
                F64x4(_mm256_broadcast_sd(&*q.add(1))),
                F64x4(_mm256_broadcast_sd(&*q.add(2))),
                F64x4(_mm256_broadcast_sd(&*q.add(3))),
            ]
        }
    }
    #[inline(always)]
    unsafe fn scatter_quads(q: &[*mut f64; MAX_LANES], v: [Self; 4]) {
        unsafe {
            let rows = transpose4(v[0].0, v[1].0, v[2].0, v[3].0);
            for (l, r) in rows.into_iter().enumerate() {
                _mm256_storeu_pd(q[l], r);
            }
        }
    }
    #[inline(always)]
    unsafe fn load_sym(p: *const f64) -> [Self; 3] {
        // xx yy xy of four points: m0 = [xx0 yy0 xy0 xx1], m1 = [yy1 xy1 xx2 yy2],
        // m2 = [xy2 xx3 yy3 xy3]; blends gather each component (lanes out of order), permutes
        // put them in order
        unsafe {
            let (m0, m1, m2) = (
                _mm256_loadu_pd(p),
                _mm256_loadu_pd(p.add(4)),
                _mm256_loadu_pd(p.add(8)),
            );
            let t = _mm256_blend_pd::<0b0010>(_mm256_blend_pd::<0b0100>(m0, m1), m2);
            let u = _mm256_blend_pd::<0b0100>(_mm256_blend_pd::<0b1001>(m0, m1), m2);
            let v = _mm256_blend_pd::<0b1001>(_mm256_blend_pd::<0b0010>(m0, m1), m2);
            [
                F64x4(_mm256_permute4x64_pd::<0x6C>(t)),
                F64x4(_mm256_permute_pd::<0b0101>(u)),
                F64x4(_mm256_permute4x64_pd::<0xC6>(v)),
            ]
        }
    }
    #[inline(always)]
    unsafe fn store_sym(p: *mut f64, v: [Self; 3]) {
        // the permutes of `load_sym` are their own inverses
        unsafe {
            let t = _mm256_permute4x64_pd::<0x6C>(v[0].0);
            let u = _mm256_permute_pd::<0b0101>(v[1].0);
            let w = _mm256_permute4x64_pd::<0xC6>(v[2].0);
            let a = _mm256_blend_pd::<0b0100>(_mm256_blend_pd::<0b0010>(t, u), w);
            let b = _mm256_blend_pd::<0b0100>(_mm256_blend_pd::<0b0010>(u, w), t);
            let c = _mm256_blend_pd::<0b0100>(_mm256_blend_pd::<0b0010>(w, t), u);
            _mm256_storeu_pd(p, a);
            _mm256_storeu_pd(p.add(4), b);
            _mm256_storeu_pd(p.add(8), c);
        }
    }
    #[inline(always)]
    unsafe fn store_quads(v: [Self; 4], dst: *mut f64) {
        unsafe {
            let rows = transpose4(v[0].0, v[1].0, v[2].0, v[3].0);
            for (l, r) in rows.into_iter().enumerate() {
                _mm256_storeu_pd(dst.add(4 * l), r);
            }
        }
    }
    #[inline(always)]
    unsafe fn store_pairs(v: [Self; 2], dst: *mut f64) {
        unsafe {
            let lo = _mm256_unpacklo_pd(v[0].0, v[1].0);
            let hi = _mm256_unpackhi_pd(v[0].0, v[1].0);
            _mm256_storeu_pd(dst, _mm256_permute2f128_pd::<0x20>(lo, hi));
            _mm256_storeu_pd(dst.add(4), _mm256_permute2f128_pd::<0x31>(lo, hi));
        }
    }
}

impl F64x8 {
    #[inline(always)]
    fn halves(self) -> (__m256d, __m256d) {
        unsafe {
            (
                _mm512_castpd512_pd256(self.0),
                _mm512_extractf64x4_pd::<1>(self.0),
            )
        }
    }
    #[inline(always)]
    fn join(lo: __m256d, hi: __m256d) -> Self {
        F64x8(unsafe { _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(lo), hi) })
    }
    #[inline(always)]
    fn bitwise(self, m: i64, xor: bool) -> Self {
        unsafe {
            let (a, m) = (_mm512_castpd_si512(self.0), _mm512_set1_epi64(m));
            F64x8(_mm512_castsi512_pd(if xor {
                _mm512_xor_si512(a, m)
            } else {
                _mm512_and_si512(a, m)
            }))
        }
    }
}

impl Lanes for F64x8 {
    const N: usize = 8;
    type Mask = __mmask8;
    type Quad = Q4;
    type Pair = Q2;

    elementwise!(
        F64x8,
        __m512d,
        _mm512_set1_pd,
        _mm512_loadu_pd,
        _mm512_storeu_pd,
        _mm512_add_pd,
        _mm512_sub_pd,
        _mm512_mul_pd,
        _mm512_div_pd,
        _mm512_sqrt_pd,
        _mm512_max_pd
    );

    #[inline(always)]
    fn neg(self) -> Self {
        self.bitwise(i64::MIN, true)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.bitwise(i64::MAX, false)
    }
    #[inline(always)]
    fn trunc(self) -> Self {
        F64x8(unsafe { _mm512_roundscale_pd::<{ _MM_FROUND_TO_ZERO | _MM_FROUND_NO_EXC }>(self.0) })
    }
    #[inline(always)]
    fn lt(self, b: Self) -> __mmask8 {
        unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn le(self, b: Self) -> __mmask8 {
        unsafe { _mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn ge(self, b: Self) -> __mmask8 {
        unsafe { _mm512_cmp_pd_mask::<_CMP_GE_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn gt(self, b: Self) -> __mmask8 {
        unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn and(a: __mmask8, b: __mmask8) -> __mmask8 {
        a & b
    }
    #[inline(always)]
    fn and_not(a: __mmask8, b: __mmask8) -> __mmask8 {
        a & !b
    }
    #[inline(always)]
    fn select(m: __mmask8, a: Self, b: Self) -> Self {
        F64x8(unsafe { _mm512_mask_blend_pd(m, b.0, a.0) })
    }
    #[inline(always)]
    fn bits(m: __mmask8) -> u64 {
        m as u64
    }
    #[inline(always)]
    fn mask(b: u64) -> __mmask8 {
        b as __mmask8
    }
    #[inline(always)]
    unsafe fn store_index(self, idx: *mut u32) {
        unsafe { _mm256_storeu_si256(idx as *mut __m256i, _mm512_cvttpd_epi32(self.0)) }
    }
    #[inline(always)]
    fn all_equal(self) -> bool {
        unsafe {
            let first = _mm512_permutexvar_pd(_mm512_setzero_si512(), self.0);
            _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, first) == 0xFF
        }
    }
    #[inline(always)]
    unsafe fn zero_bytes(p: *const u8) -> __mmask8 {
        unsafe {
            let b = _mm_cvtsi64_si128((p as *const i64).read_unaligned());
            _mm512_cmpeq_epi64_mask(_mm512_cvtepu8_epi64(b), _mm512_setzero_si512())
        }
    }
    #[inline(always)]
    unsafe fn gather_quads(q: &[*const f64; MAX_LANES]) -> [Self; 4] {
        unsafe {
            let (r0, r1) = (_mm256_loadu_pd(q[0]), _mm256_loadu_pd(q[1]));
            let (r2, r3) = (_mm256_loadu_pd(q[2]), _mm256_loadu_pd(q[3]));
            let (r4, r5) = (_mm256_loadu_pd(q[4]), _mm256_loadu_pd(q[5]));
            let (r6, r7) = (_mm256_loadu_pd(q[6]), _mm256_loadu_pd(q[7]));
            let lo = transpose4(r0, r1, r2, r3);
            let hi = transpose4(r4, r5, r6, r7);
            [
                F64x8::join(lo[0], hi[0]),
                F64x8::join(lo[1], hi[1]),
                F64x8::join(lo[2], hi[2]),
                F64x8::join(lo[3], hi[3]),
            ]
        }
    }
    #[inline(always)]
    unsafe fn splat_quad(q: *const f64) -> [Self; 4] {
        unsafe {
            [
                F64x8(_mm512_set1_pd(*q)),
                F64x8(_mm512_set1_pd(*q.add(1))),
                F64x8(_mm512_set1_pd(*q.add(2))),
                F64x8(_mm512_set1_pd(*q.add(3))),
            ]
        }
    }
    #[inline(always)]
    unsafe fn scatter_quads(q: &[*mut f64; MAX_LANES], v: [Self; 4]) {
        unsafe {
            let h = [v[0].halves(), v[1].halves(), v[2].halves(), v[3].halves()];
            let lo = transpose4(h[0].0, h[1].0, h[2].0, h[3].0);
            let hi = transpose4(h[0].1, h[1].1, h[2].1, h[3].1);
            for l in 0..4 {
                _mm256_storeu_pd(q[l], lo[l]);
                _mm256_storeu_pd(q[4 + l], hi[l]);
            }
        }
    }
    #[inline(always)]
    unsafe fn load_sym(p: *const f64) -> [Self; 3] {
        unsafe {
            let (a, b, c) = (
                _mm512_loadu_pd(p),
                _mm512_loadu_pd(p.add(8)),
                _mm512_loadu_pd(p.add(16)),
            );
            let mut out = [F64x8(a); 3];
            for (o, [ab, tc]) in SYM8_LOAD.into_iter().enumerate() {
                let t = _mm512_permutex2var_pd(a, idx8(ab), b);
                out[o] = F64x8(_mm512_permutex2var_pd(t, idx8(tc), c));
            }
            out
        }
    }
    #[inline(always)]
    unsafe fn store_sym(p: *mut f64, v: [Self; 3]) {
        unsafe {
            for (k, [first, second]) in SYM8_STORE.into_iter().enumerate() {
                let t = _mm512_permutex2var_pd(v[0].0, idx8(first), v[1].0);
                _mm512_storeu_pd(
                    p.add(8 * k),
                    _mm512_permutex2var_pd(t, idx8(second), v[2].0),
                );
            }
        }
    }
    #[inline(always)]
    unsafe fn store_quads(v: [Self; 4], dst: *mut f64) {
        unsafe {
            let h = [v[0].halves(), v[1].halves(), v[2].halves(), v[3].halves()];
            let lo = transpose4(h[0].0, h[1].0, h[2].0, h[3].0);
            let hi = transpose4(h[0].1, h[1].1, h[2].1, h[3].1);
            for l in 0..4 {
                _mm256_storeu_pd(dst.add(4 * l), lo[l]);
                _mm256_storeu_pd(dst.add(16 + 4 * l), hi[l]);
            }
        }
    }
    #[inline(always)]
    unsafe fn store_pairs(v: [Self; 2], dst: *mut f64) {
        unsafe {
            let lo = _mm512_setr_epi64(0, 8, 1, 9, 2, 10, 3, 11);
            let hi = _mm512_setr_epi64(4, 12, 5, 13, 6, 14, 7, 15);
            _mm512_storeu_pd(dst, _mm512_permutex2var_pd(v[0].0, lo, v[1].0));
            _mm512_storeu_pd(dst.add(8), _mm512_permutex2var_pd(v[0].0, hi, v[1].0));
        }
    }
}

/// An index vector of a two-source permute.
#[inline(always)]
unsafe fn idx8(i: [i64; 8]) -> __m512i {
    unsafe { _mm512_loadu_epi64(i.as_ptr()) }
}

/// [`F64x8::load_sym`]'s permutes: component `o` of point `i` is element `e = 3 i + o` of the 24;
/// the first permute takes it from `a:b` (elements 0-15), the second keeps those and takes the rest
/// from `c` (element `e - 16`, index `8 + e - 16` of `t:c`).
const SYM8_LOAD: [[[i64; 8]; 2]; 3] = {
    let mut t = [[[0i64; 8]; 2]; 3];
    let mut o = 0;
    while o < 3 {
        let mut i = 0;
        while i < 8 {
            let e = (3 * i + o) as i64;
            t[o][0][i] = if e < 16 { e } else { 0 };
            t[o][1][i] = if e < 16 { i as i64 } else { 8 + e - 16 };
            i += 1;
        }
        o += 1;
    }
    t
};

/// [`F64x8::store_sym`]'s permutes for the output vectors `k` (elements `8 k ..`): element `e` is
/// component `e % 3` of point `e / 3`; `xx` (index `i`) and `yy` (`8 + i`) come from `xx:yy`, then
/// `xy` (`8 + i`) from `t:xy`.
const SYM8_STORE: [[[i64; 8]; 2]; 3] = {
    let mut t = [[[0i64; 8]; 2]; 3];
    let mut k = 0;
    while k < 3 {
        let mut l = 0;
        while l < 8 {
            let e = (8 * k + l) as i64;
            t[k][0][l] = match e % 3 {
                0 => e / 3,
                1 => 8 + e / 3,
                _ => 0,
            };
            t[k][1][l] = if e % 3 == 2 { 8 + e / 3 } else { l as i64 };
            l += 1;
        }
        k += 1;
    }
    t
};

impl Quad for Q4 {
    #[inline(always)]
    fn zero() -> Self {
        Q4(unsafe { _mm256_setzero_pd() })
    }
    #[inline(always)]
    unsafe fn load(p: *const f64) -> Self {
        Q4(unsafe { _mm256_loadu_pd(p) })
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f64) {
        unsafe { _mm256_storeu_pd(p, self.0) }
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Q4(unsafe { _mm256_add_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn scale(self, w: f64) -> Self {
        Q4(unsafe { _mm256_mul_pd(self.0, _mm256_set1_pd(w)) })
    }
}

impl Pair for Q2 {
    #[inline(always)]
    fn zero() -> Self {
        Q2(unsafe { _mm_setzero_pd() })
    }
    #[inline(always)]
    unsafe fn load(p: *const f64) -> Self {
        Q2(unsafe { _mm_loadu_pd(p) })
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f64) {
        unsafe { _mm_storeu_pd(p, self.0) }
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Q2(unsafe { _mm_add_pd(self.0, b.0) })
    }
}
