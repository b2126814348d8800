//! The cost model of the generated RK4 step: its operations by kind ([`rk4_work`]) and its longest
//! loop-carried dependency chain ([`rk4_latency`]), both read from the stage rows as generated.

use crate::stage::{Expr, Value, stage_rows};
use qov_core::assembly::SymbolicSystem;

/// Operation latencies (any unit) for [`rk4_latency`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Latencies {
    /// Addition or subtraction.
    pub add: f64,
    /// Multiplication.
    pub mul: f64,
    /// Fused multiply-add (or a multiply then an add, without FMA).
    pub fma: f64,
}

/// Floating-point operations of generated code, by kind.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Work {
    /// Fused multiply-adds.
    pub fma: usize,
    /// Multiplications.
    pub mul: usize,
    /// Additions and subtractions.
    pub add: usize,
}

impl Work {
    /// All operations, a fused multiply-add counted once.
    pub fn operations(&self) -> usize {
        self.fma + self.mul + self.add
    }

    /// Floating-point operations, a fused multiply-add counted as two.
    pub fn flops(&self) -> usize {
        2 * self.fma + self.mul + self.add
    }
}

impl Expr {
    /// Adds this expression's operations to `work`.
    fn count(&self, work: &mut Work) {
        match self {
            Expr::Value(_) => {}
            Expr::Mul(..) => work.mul += 1,
            Expr::Fma(_, _, e) => {
                work.fma += 1;
                e.count(work);
            }
            Expr::Add(a, b) => {
                work.add += 1;
                a.count(work);
                b.count(work);
            }
        }
    }

    /// When the expression's value is ready, given when the stage's state and base values arrive.
    fn arrival(&self, state: &[f64], base: &[f64], l: &Latencies) -> f64 {
        let value = |v: &Value| match v {
            Value::State(j) => state[*j],
            Value::Base(r) => base[*r],
            Value::Input(_) => 0.0,
        };
        match self {
            Expr::Value(v) => value(v),
            Expr::Mul(_, v) => value(v) + l.mul,
            Expr::Fma(_, v, e) => value(v).max(e.arrival(state, base, l)) + l.fma,
            Expr::Add(a, b) => a.arrival(state, base, l).max(b.arrival(state, base, l)) + l.add,
        }
    }
}

/// The operations of one generated RK4 step (`...Rk4::step`): four stages and the combination before the
/// last one, counted from the code as generated for this sparsity pattern.
pub fn rk4_work(sys: &SymbolicSystem) -> Work {
    let mut work = Work::default();
    for row in stage_rows(sys) {
        row.count(&mut work);
    }
    let n = sys.states.len();
    Work {
        fma: 4 * work.fma + n,
        mul: 4 * work.mul + n,
        add: 4 * work.add + 2 * n,
    }
}

/// The steady-state time per generated RK4 step along its longest loop-carried dependency chain, for
/// the given operation latencies (the code's own sums, as generated; coefficients and inputs early).
pub fn rk4_latency(sys: &SymbolicSystem, l: &Latencies) -> f64 {
    let rows = stage_rows(sys);
    let n = sys.states.len();
    let stage = |state: &[f64], base: &[f64]| -> Vec<f64> {
        rows.iter().map(|e| e.arrival(state, base, l)).collect()
    };
    const STEPS: usize = 200;
    let mut x = vec![0.0; n];
    for _ in 0..STEPS {
        let s1 = stage(&x, &x);
        let s2 = stage(&s1, &x);
        let s3 = stage(&s2, &x);
        // base = fmadd(1/3, s1 - x + s3, (2/3) s2), as `...Rk4::step` writes it.
        let base: Vec<f64> = (0..n)
            .map(|i| {
                let sum = (s1[i].max(x[i]) + l.add).max(s3[i]) + l.add;
                sum.max(s2[i] + l.mul) + l.fma
            })
            .collect();
        x = stage(&s3, &base);
    }
    x.iter().copied().fold(0.0, f64::max) / STEPS as f64
}
