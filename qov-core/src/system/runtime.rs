//! Small helpers the generated code calls, so that it reads the same on every target.

/// `a * b + c`: one fused multiply-add where the target has FMA, a multiply and an add elsewhere.
///
/// `f64::mul_add` is a single instruction only when the `fma` target feature is enabled; without it, it
/// calls the C library's `fma`, which is far slower than the two operations. Hence the switch.
#[inline(always)]
pub fn fmadd(a: f64, b: f64, c: f64) -> f64 {
    #[cfg(target_feature = "fma")]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(target_feature = "fma"))]
    {
        a * b + c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fmadd_is_a_times_b_plus_c() {
        assert_eq!(fmadd(2.0, 3.0, 1.0), 7.0);
        assert_eq!(fmadd(-0.5, 4.0, 2.0), 0.0);
    }
}
