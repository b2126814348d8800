//! The floating-point type a batch runs in ([`Real`]: f64, or f32 for twice the lanes), the lane-wise
//! operations the kernel builds on, and [`Lanes`], one entry of z for every lane.

/// The floating-point type a batch runs in: `f64`, or `f32` for twice the lanes per vector instruction
/// (see [`Plan::run_lanes_in`] for what it costs in accuracy).
pub trait Real:
    Copy
    + PartialOrd
    + std::fmt::Debug
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Neg<Output = Self>
    + std::ops::AddAssign
    + Send
    + Sync
    + 'static
    + sealed::Sealed
{
    /// Zero.
    const ZERO: Self;
    /// Positive infinity.
    const INFINITY: Self;
    /// Whether the type is narrower than f64, the scalar path's: its running sums are then folded into
    /// f64 every [`FOLD`] samples, and a statistic that is not finite hands the run back (it may be
    /// finite in f64).
    const NARROW: bool;
    /// Whether the state's step rows are packed as their difference from the identity, the state
    /// added back: in f32 a coefficient near 1 would round away most of the step's small part.
    const INCREMENT: bool;
    /// The nearest value of the type.
    fn of(v: f64) -> Self;
    /// The value as an f64 (exact).
    fn get(self) -> f64;
    /// a * b + c, fused.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// The absolute value.
    fn abs(self) -> Self;
    /// The larger of the two (either, for a NaN: a NaN lane is caught by the finiteness check).
    ///
    /// f64 takes `f64::max`, as the scalar reducer does (it can differ from a compare and select only
    /// in the sign of a zero tie and for a NaN); f32 a compare and select, which the compiler turns
    /// into a masked store of the lanes that changed: each form is the faster one for its type.
    fn max(self, b: Self) -> Self;
    /// The smaller of the two (as [`Real::max`]).
    fn min(self, b: Self) -> Self;
    /// Whether the value is neither infinite nor NaN.
    fn is_finite(self) -> bool;
}

mod sealed {
    /// Only f32 and f64 are [`super::Real`].
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

/// [`Real`] for a float type: `$of` converts from f64, `$max` and `$min` are its running max and min
/// (see [`Real::max`]).
macro_rules! real {
    ($t:ident, narrow: $narrow:expr, of: $of:expr, max: $max:expr, min: $min:expr) => {
        impl Real for $t {
            const ZERO: Self = 0.0;
            const INFINITY: Self = $t::INFINITY;
            const NARROW: bool = $narrow;
            const INCREMENT: bool = $narrow;
            #[inline(always)]
            fn of(v: f64) -> Self {
                ($of)(v)
            }
            #[inline(always)]
            fn get(self) -> f64 {
                f64::from(self)
            }
            #[inline(always)]
            fn mul_add(self, b: Self, c: Self) -> Self {
                $t::mul_add(self, b, c)
            }
            #[inline(always)]
            fn abs(self) -> Self {
                $t::abs(self)
            }
            #[inline(always)]
            fn max(self, b: Self) -> Self {
                ($max)(self, b)
            }
            #[inline(always)]
            fn min(self, b: Self) -> Self {
                ($min)(self, b)
            }
            #[inline(always)]
            fn is_finite(self) -> bool {
                $t::is_finite(self)
            }
        }
    };
}

real!(f64, narrow: false, of: |v: f64| v, max: f64::max, min: f64::min);
real!(
    f32,
    narrow: true,
    of: |v: f64| v as f32,
    max: |a: f32, b: f32| if a > b { a } else { b },
    min: |a: f32, b: f32| if a < b { a } else { b }
);

/// max(a, b) lane-wise ([`Real::max`]).
#[inline(always)]
pub(super) fn max<T: Real>(a: T, b: T) -> T {
    a.max(b)
}

/// min(a, b) lane-wise ([`Real::min`]).
#[inline(always)]
pub(super) fn min<T: Real>(a: T, b: T) -> T {
    a.min(b)
}

/// The samples a narrow [`Real`]'s running sums take before they are folded into f64: few enough
/// that their rounding stays at f32's precision of a sum of 64 terms (about 4e-6 relative at worst).
pub(super) const FOLD: usize = 64;

/// Adds the lanes' running sums `sums` into `into` (f64) and zeroes them.
#[inline(always)]
pub(super) fn fold<T: Real, const L: usize>(sums: &mut [T; L], into: &mut [f64; L]) {
    for l in 0..L {
        into[l] += sums[l].get();
        sums[l] = T::ZERO;
    }
}

/// Fused a * b + c where the machine has FMA, else a * b + c.
#[inline(always)]
pub(super) fn fma<T: Real>(a: T, b: T, c: T) -> T {
    #[cfg(target_feature = "fma")]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(target_feature = "fma"))]
    {
        a * b + c
    }
}

/// One entry of z (or of a matrix) for every lane, aligned to a cache line: a vector load of it never
/// straddles two lines (`Vec` alone aligns to 16 bytes, which splits every other AVX2 load of a row).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub(super) struct Lanes<T, const L: usize>(pub(super) [T; L]);

impl<T, const L: usize> std::ops::Deref for Lanes<T, L> {
    type Target = [T; L];
    #[inline(always)]
    fn deref(&self) -> &[T; L] {
        &self.0
    }
}

impl<T, const L: usize> std::ops::DerefMut for Lanes<T, L> {
    #[inline(always)]
    fn deref_mut(&mut self) -> &mut [T; L] {
        &mut self.0
    }
}

/// Writes `values` into z's entries `z` (as many as both have), broadcast to every lane.
#[inline(always)]
pub(super) fn broadcast<T: Real, const L: usize>(z: &mut [Lanes<T, L>], values: &[T]) {
    for (c, &v) in z.iter_mut().zip(values) {
        *c = Lanes([v; L]);
    }
}
