//! Values kept per lane type: made when a batch of that type first wants them.

use std::sync::OnceLock;

/// Values made for the sweep's two lane types ([`super::LANES`] of f64, [`super::LANES_F32`] of f32)
/// when a batch first wants them and kept for the next: a [`super::Setup`]'s packed rows, the Wk
/// filter's.
#[derive(Debug)]
pub(super) struct ByLanes<W, N> {
    pub(super) f64: OnceLock<W>,
    pub(super) f32: OnceLock<N>,
}

impl<W: 'static, N: 'static> ByLanes<W, N> {
    /// `make()`'s value: with `keep` and X one of the kept types (W or N), made once and kept; else
    /// made into `fresh`.
    pub(super) fn kept<'a, X: 'static>(
        &'a self,
        keep: bool,
        fresh: &'a mut Option<X>,
        make: impl FnOnce() -> X,
    ) -> &'a X {
        let wide: &dyn std::any::Any = &self.f64;
        let narrow: &dyn std::any::Any = &self.f32;
        match wide
            .downcast_ref::<OnceLock<X>>()
            .or_else(|| narrow.downcast_ref())
        {
            Some(cell) if keep => cell.get_or_init(make),
            _ => fresh.insert(make()),
        }
    }
}

impl<W, N> Default for ByLanes<W, N> {
    fn default() -> Self {
        ByLanes {
            f64: OnceLock::new(),
            f32: OnceLock::new(),
        }
    }
}

impl<W, N> Clone for ByLanes<W, N> {
    /// Empty: a cache, made again when wanted.
    fn clone(&self) -> Self {
        Self::default()
    }
}
