//! SIMD written once: the lane types the MPM kernels are generic over, and the one place that picks
//! the vector level at run time.
//!
//! A kernel is written one time as a generic function over [`Lanes`] (`N` points side by side, one
//! per lane) and wrapped in a [`Kernel`]; [`dispatch`] runs it at the level a model chose once
//! ([`simd_level`]): `f64` itself (one lane, any CPU), four lanes of AVX2 or eight of AVX-512F. The
//! x86 lane types and every `std::arch` call live in [`x86`] (this folder only); they are reachable
//! only through [`dispatch`], after the CPU has been checked, so safe code cannot run an
//! instruction the CPU lacks.
//!
//! Every operation is the IEEE operation of the scalar code, lane by lane (no fused multiply-add,
//! no reassociation): a kernel gives bit for bit the same results at every level. The few operations
//! with a choice are fixed here: [`Lanes::max`] is x86's `maxpd` (`b` unless `a > b`, so `b` when
//! either is NaN: `f64::max`'s result whenever `b` is a number) and [`Lanes::trunc`] rounds toward
//! zero (the sign of a zero result may differ between levels; the kernels only use it through
//! `t - 1` and integer conversions, where it cannot show).

#[cfg(target_arch = "x86_64")]
mod x86;

/// `N` lanes of `f64`: the operations the MPM kernels need.
///
/// # Safety (of the `unsafe fn`s)
/// Pointers point to enough readable (writable) `f64` for the access stated; they need no
/// alignment.
#[allow(clippy::missing_safety_doc)]
pub trait Lanes: Copy + 'static {
    /// Lanes (1, 4 or 8; at most [`MAX_LANES`]).
    const N: usize;
    /// A lane mask (the result of a comparison).
    type Mask: Copy;
    /// Four adjacent node fields (`[m, a, px, py]` or `[px, py, fx, fy]`) of one node.
    type Quad: Quad;
    /// Two adjacent node fields (`[fx, fy]`).
    type Pair: Pair;

    fn splat(v: f64) -> Self;
    /// `p[0..N]`.
    unsafe fn load(p: *const f64) -> Self;
    /// To `p[0..N]`.
    unsafe fn store(self, p: *mut f64);
    fn add(self, b: Self) -> Self;
    fn sub(self, b: Self) -> Self;
    fn mul(self, b: Self) -> Self;
    fn div(self, b: Self) -> Self;
    fn sqrt(self) -> Self;
    /// `if self > b { self } else { b }` (x86 `maxpd`).
    fn max(self, b: Self) -> Self;
    /// The sign bit flipped (`-x`).
    fn neg(self) -> Self;
    fn abs(self) -> Self;
    /// Rounded toward zero.
    fn trunc(self) -> Self;
    fn lt(self, b: Self) -> Self::Mask;
    fn le(self, b: Self) -> Self::Mask;
    fn ge(self, b: Self) -> Self::Mask;
    fn gt(self, b: Self) -> Self::Mask;
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// `a` and not `b`.
    fn and_not(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Per lane `if m { a } else { b }`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Bit `l`: lane `l` of `m` is set.
    fn bits(m: Self::Mask) -> u64;
    /// The mask whose lane `l` is bit `l` of `b`.
    fn mask(b: u64) -> Self::Mask;
    /// The largest lane (the lanes are numbers).
    fn reduce_max(self) -> f64;
    /// Whether every lane equals lane 0.
    fn all_equal(self) -> bool;
    /// The lanes whose byte `p[l]` is zero.
    unsafe fn zero_bytes(p: *const u8) -> Self::Mask;
    /// Each lane (an integer in `[0, 2^31)`) as `u32`, to `idx[0..N]`.
    unsafe fn store_index(self, idx: *mut u32);
    /// Lane `l` of `[a, b, c, d]` (four vectors) is `q[l][0..4]` (four adjacent `f64` at each
    /// pointer): `N` loads and a transpose.
    unsafe fn gather_quads(q: &[*const f64; MAX_LANES]) -> [Self; 4];
    /// Every lane of `[a, b, c, d]` is `q[0..4]` (one node for all lanes).
    unsafe fn splat_quad(q: *const f64) -> [Self; 4];
    /// The inverse of [`Lanes::gather_quads`]: `q[l][k]` = lane `l` of `v[k]`.
    unsafe fn scatter_quads(q: &[*mut f64; MAX_LANES], v: [Self; 4]);
    /// `N` consecutive [`crate::tensor::Sym2`] (`xx yy xy` each) at `p` as `[xx, yy, xy]` over the lanes.
    unsafe fn load_sym(p: *const f64) -> [Self; 3];
    /// The inverse of [`Lanes::load_sym`].
    unsafe fn store_sym(p: *mut f64, v: [Self; 3]);
    /// `dst[4 l + k]` = lane `l` of `v[k]` (the transpose of `N` quads).
    unsafe fn store_quads(v: [Self; 4], dst: *mut f64);
    /// `dst[2 l + k]` = lane `l` of `v[k]`.
    unsafe fn store_pairs(v: [Self; 2], dst: *mut f64);
}

/// The widest lane type's lane count.
pub const MAX_LANES: usize = 8;

/// Four adjacent `f64` of a node, updated together (the pointers as [`Lanes`]').
#[allow(clippy::missing_safety_doc)]
pub trait Quad: Copy {
    fn zero() -> Self;
    unsafe fn load(p: *const f64) -> Self;
    unsafe fn store(self, p: *mut f64);
    fn add(self, b: Self) -> Self;
    /// Each element times `w`.
    fn scale(self, w: f64) -> Self;
}

/// Two adjacent `f64` of a node (the pointers as [`Lanes`]').
#[allow(clippy::missing_safety_doc)]
pub trait Pair: Copy {
    fn zero() -> Self;
    unsafe fn load(p: *const f64) -> Self;
    unsafe fn store(self, p: *mut f64);
    fn add(self, b: Self) -> Self;
}

/// A kernel written once for every lane type; [`dispatch`] runs it at a level. Implementations
/// mark `run` `#[inline(always)]`, so that it compiles inside the level's target-feature function.
pub trait Kernel {
    type Output;
    fn run<L: Lanes>(self) -> Self::Output;
}

/// The vector level of a model's kernels, chosen once by [`simd_level`]. The results are bit for bit
/// the same at every level.
#[derive(Copy, Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Simd {
    /// One lane (`f64`): any CPU.
    Off,
    /// Four lanes (AVX2).
    Avx2,
    /// Eight lanes (AVX-512F).
    Avx512,
}

impl Simd {
    /// Whether the vector lanes run (any level but `Off`).
    pub fn on(self) -> bool {
        self != Simd::Off
    }
}

/// Runs `k` at `level`. A level above what the CPU runs ([`simd_level`] with no cap) runs at the
/// CPU's level instead.
#[inline]
pub fn dispatch<K: Kernel>(level: Simd, k: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    {
        match level.min(cpu_level()) {
            // SAFETY: the CPU has the level's features (`cpu_level`)
            Simd::Avx512 => return unsafe { x86::run_avx512(k) },
            Simd::Avx2 => return unsafe { x86::run_avx2(k) },
            Simd::Off => {}
        }
    }
    let _ = level;
    k.run::<f64>()
}

/// The widest level this CPU runs.
fn cpu_level() -> Simd {
    #[cfg(target_arch = "x86_64")]
    return x86::cpu_level();
    #[cfg(not(target_arch = "x86_64"))]
    Simd::Off
}

/// The widest [`Simd`] level this CPU runs (x86-64: AVX2, AVX-512F), capped by the environment
/// variable `SEAICE_SIMD` (`off`: one lane, `avx2`: four lanes, `avx512`: no cap; for comparisons:
/// the results are the same either way). Another value is ignored, with a warning on stderr (once).
pub fn simd_level() -> Simd {
    let cap = match std::env::var("SEAICE_SIMD") {
        Ok(v) if v == "off" => Simd::Off,
        Ok(v) if v == "avx2" => Simd::Avx2,
        Ok(v) if v == "avx512" || v.is_empty() => Simd::Avx512,
        Ok(v) => {
            static WARNED: std::sync::Once = std::sync::Once::new();
            WARNED.call_once(|| {
                eprintln!(
                    "warning: SEAICE_SIMD={v:?} is not one of off, avx2, avx512: ignored (the widest level the CPU has)"
                )
            });
            Simd::Avx512
        }
        Err(_) => Simd::Avx512,
    };
    cpu_level().min(cap)
}

/// One lane: the scalar code itself.
impl Lanes for f64 {
    const N: usize = 1;
    type Mask = bool;
    type Quad = [f64; 4];
    type Pair = [f64; 2];

    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }
    #[inline(always)]
    unsafe fn load(p: *const f64) -> Self {
        unsafe { *p }
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f64) {
        unsafe { *p = self }
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        self + b
    }
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        self - b
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        self * b
    }
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        self / b
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn max(self, b: Self) -> Self {
        if self > b { self } else { b }
    }
    #[inline(always)]
    fn neg(self) -> Self {
        -self
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn trunc(self) -> Self {
        // a conversion instead of a libm call (baseline x86-64 has no `roundsd`); the kernels'
        // values are finite and far inside the i64 range
        debug_assert!(self.abs() < 9.0e18);
        (unsafe { self.to_int_unchecked::<i64>() }) as f64
    }
    #[inline(always)]
    fn lt(self, b: Self) -> bool {
        self < b
    }
    #[inline(always)]
    fn le(self, b: Self) -> bool {
        self <= b
    }
    #[inline(always)]
    fn ge(self, b: Self) -> bool {
        self >= b
    }
    #[inline(always)]
    fn gt(self, b: Self) -> bool {
        self > b
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a & b
    }
    #[inline(always)]
    fn and_not(a: bool, b: bool) -> bool {
        a & !b
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m { a } else { b }
    }
    #[inline(always)]
    fn bits(m: bool) -> u64 {
        m as u64
    }
    #[inline(always)]
    fn mask(b: u64) -> bool {
        b & 1 != 0
    }
    #[inline(always)]
    fn reduce_max(self) -> f64 {
        self
    }
    #[inline(always)]
    fn all_equal(self) -> bool {
        true
    }
    #[inline(always)]
    unsafe fn zero_bytes(p: *const u8) -> bool {
        unsafe { *p == 0 }
    }
    #[inline(always)]
    unsafe fn store_index(self, idx: *mut u32) {
        debug_assert!((0.0..4.3e9).contains(&self));
        unsafe { *idx = self.to_int_unchecked::<u32>() }
    }
    #[inline(always)]
    unsafe fn gather_quads(q: &[*const f64; MAX_LANES]) -> [Self; 4] {
        unsafe { Self::splat_quad(q[0]) }
    }
    #[inline(always)]
    unsafe fn splat_quad(q: *const f64) -> [Self; 4] {
        unsafe { [*q, *q.add(1), *q.add(2), *q.add(3)] }
    }
    #[inline(always)]
    unsafe fn scatter_quads(q: &[*mut f64; MAX_LANES], v: [Self; 4]) {
        for (k, v) in v.into_iter().enumerate() {
            unsafe { *q[0].add(k) = v };
        }
    }
    #[inline(always)]
    unsafe fn load_sym(p: *const f64) -> [Self; 3] {
        unsafe { [*p, *p.add(1), *p.add(2)] }
    }
    #[inline(always)]
    unsafe fn store_sym(p: *mut f64, v: [Self; 3]) {
        for (k, v) in v.into_iter().enumerate() {
            unsafe { *p.add(k) = v };
        }
    }
    #[inline(always)]
    unsafe fn store_quads(v: [Self; 4], dst: *mut f64) {
        for (k, v) in v.into_iter().enumerate() {
            unsafe { *dst.add(k) = v };
        }
    }
    #[inline(always)]
    unsafe fn store_pairs(v: [Self; 2], dst: *mut f64) {
        unsafe {
            *dst = v[0];
            *dst.add(1) = v[1];
        }
    }
}

impl Quad for [f64; 4] {
    #[inline(always)]
    fn zero() -> Self {
        [0.0; 4]
    }
    #[inline(always)]
    unsafe fn load(p: *const f64) -> Self {
        unsafe { (p as *const [f64; 4]).read_unaligned() }
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f64) {
        unsafe { (p as *mut [f64; 4]).write_unaligned(self) }
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        [
            self[0] + b[0],
            self[1] + b[1],
            self[2] + b[2],
            self[3] + b[3],
        ]
    }
    #[inline(always)]
    fn scale(self, w: f64) -> Self {
        self.map(|v| v * w)
    }
}

impl Pair for [f64; 2] {
    #[inline(always)]
    fn zero() -> Self {
        [0.0; 2]
    }
    #[inline(always)]
    unsafe fn load(p: *const f64) -> Self {
        unsafe { (p as *const [f64; 2]).read_unaligned() }
    }
    #[inline(always)]
    unsafe fn store(self, p: *mut f64) {
        unsafe { (p as *mut [f64; 2]).write_unaligned(self) }
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        [self[0] + b[0], self[1] + b[1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each operation over eight inputs at one level: `out[op][k]` for input `k`.
    struct Ops([f64; 8], [f64; 8]);

    const OPS: usize = 13;

    impl Kernel for Ops {
        type Output = [[u64; 8]; OPS];
        #[inline(always)]
        fn run<L: Lanes>(self) -> Self::Output {
            let mut out = [[0u64; 8]; OPS];
            let (a, b) = (&self.0, &self.1);
            let mut k = 0;
            while k + L::N <= 8 {
                // SAFETY: k + N <= 8 elements of each array
                unsafe {
                    let (x, y) = (L::load(a.as_ptr().add(k)), L::load(b.as_ptr().add(k)));
                    let ops = [
                        x.add(y),
                        x.sub(y),
                        x.mul(y),
                        x.div(y),
                        x.abs().sqrt(),
                        x.max(y),
                        x.neg(),
                        x.abs(),
                        L::select(x.abs().lt(L::splat(1e9)), x.abs(), L::splat(0.5))
                            .add(L::splat(0.25))
                            .trunc(),
                        L::select(x.lt(y), x, y),
                        L::select(L::and(x.le(y), y.ge(x)), L::splat(1.0), L::splat(2.0)),
                        L::select(L::and_not(x.gt(y), L::mask(0)), x, y),
                        L::select(L::mask(u64::MAX), y, x),
                    ];
                    for (o, v) in ops.into_iter().enumerate() {
                        let mut buf = [0.0f64; 8];
                        v.store(buf.as_mut_ptr());
                        for l in 0..L::N {
                            // a NaN's sign and payload are not specified (constant folding
                            // may differ from the instruction)
                            let v = if buf[l].is_nan() { f64::NAN } else { buf[l] };
                            out[o][k + l] = v.to_bits();
                        }
                    }
                    let lanes = if L::N == 64 {
                        u64::MAX
                    } else {
                        (1 << L::N) - 1
                    };
                    assert_eq!(L::bits(L::mask(0b1010_0110)), 0b1010_0110 & lanes);
                }
                k += L::N;
            }
            out
        }
    }

    #[test]
    fn every_level_computes_the_scalar_operations_bit_for_bit() {
        let a = [1.5, -0.0, f64::NAN, 3.0, -7.25, 1e300, 2.5, -2.5];
        let b = [0.5, 0.0, 1.0, f64::NAN, -7.25, -1e-300, 2.75, f64::INFINITY];
        let scalar = Ops(a, b).run::<f64>();
        for level in [Simd::Avx2, Simd::Avx512] {
            if level <= simd_level() {
                assert_eq!(dispatch(level, Ops(a, b)), scalar, "{level:?}");
            }
        }
    }
}
