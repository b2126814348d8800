//! Polynomials in named symbols with exact rational coefficients.

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Signed, ToPrimitive, Zero};
use std::cmp::Ordering;
use std::collections::BTreeMap;

/// The most terms a lever arm's expanded polynomial may have (checked where the model is validated).
pub const MAX_EXPANDED_TERMS: usize = 64;

/// The most products of two terms one [`with_term_products`] scope may compute (the symbolic assembly
/// of one model runs in one; the largest built-in model needs under 2,000).
pub const MAX_TERM_PRODUCTS: u64 = 1_000_000;

/// Polynomial arithmetic that needed more products of terms than its scope allowed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the expansion needs more than {limit} products of terms")]
pub struct ExpansionTooLarge {
    /// The scope's limit.
    pub limit: u64,
}

std::thread_local! {
    /// The products of terms left in the current scope, if one is open on this thread.
    static REMAINING: std::cell::Cell<Option<u64>> = const { std::cell::Cell::new(None) };
    /// Whether the current scope ran out.
    static EXCEEDED: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Restores the enclosing scope's state when a scope ends, also by unwinding.
struct Scope {
    remaining: Option<u64>,
    exceeded: bool,
}

impl Drop for Scope {
    fn drop(&mut self) {
        REMAINING.with(|r| r.set(self.remaining));
        EXCEEDED.with(|e| e.set(self.exceeded));
    }
}

/// Runs `f`, allowing the polynomial arithmetic it does on this thread at most `limit` products of two
/// terms (sums count one per term added); past it every product and sum is zero, and the result is
/// [`ExpansionTooLarge`] instead of `f`'s.
pub fn with_term_products<T>(limit: u64, f: impl FnOnce() -> T) -> Result<T, ExpansionTooLarge> {
    let _scope = Scope {
        remaining: REMAINING.with(|r| r.replace(Some(limit))),
        exceeded: EXCEEDED.with(|e| e.replace(false)),
    };
    let out = f();
    if EXCEEDED.with(std::cell::Cell::get) {
        Err(ExpansionTooLarge { limit })
    } else {
        Ok(out)
    }
}

/// Charges `work` products to the open scope; true when the scope has run out (then nothing is computed).
fn exhausted(work: usize) -> bool {
    REMAINING.with(|r| match r.get() {
        None => false,
        Some(left) => {
            let work = work as u64;
            if EXCEEDED.with(std::cell::Cell::get) || work > left {
                EXCEEDED.with(|e| e.set(true));
                r.set(Some(0));
                true
            } else {
                r.set(Some(left - work));
                false
            }
        }
    })
}

/// An exact rational coefficient.
pub type Rational = BigRational;

/// Compares names so that embedded numbers sort by value: `k2 < k10`, `c4 < cst`.
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (mut x, mut y) = (a.as_bytes(), b.as_bytes());
    while !x.is_empty() && !y.is_empty() {
        if x[0].is_ascii_digit() && y[0].is_ascii_digit() {
            let nx = x.iter().take_while(|c| c.is_ascii_digit()).count();
            let ny = y.iter().take_while(|c| c.is_ascii_digit()).count();
            let (dx, dy) = (&x[..nx], &y[..ny]);
            let tx = dx.iter().skip_while(|&&c| c == b'0').count();
            let ty = dy.iter().skip_while(|&&c| c == b'0').count();
            let ord = tx
                .cmp(&ty)
                .then_with(|| dx[nx - tx..].cmp(&dy[ny - ty..]))
                .then_with(|| nx.cmp(&ny));
            if ord != Ordering::Equal {
                return ord;
            }
            x = &x[nx..];
            y = &y[ny..];
        } else {
            if x[0] != y[0] {
                return x[0].cmp(&y[0]);
            }
            x = &x[1..];
            y = &y[1..];
        }
    }
    x.len().cmp(&y.len())
}

/// A product of symbols raised to positive powers, kept sorted by [`natural_cmp`].
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub struct Monomial(Vec<(String, u32)>);

impl Monomial {
    /// The empty product, 1.
    pub fn one() -> Self {
        Monomial(Vec::new())
    }

    /// A single symbol.
    pub fn symbol(name: &str) -> Self {
        Monomial(vec![(name.to_string(), 1)])
    }

    /// The factors as (symbol, power), in canonical order.
    pub fn factors(&self) -> &[(String, u32)] {
        &self.0
    }

    /// Whether this is the constant monomial 1.
    pub fn is_one(&self) -> bool {
        self.0.is_empty()
    }

    /// The product of two monomials.
    pub fn mul(&self, other: &Monomial) -> Monomial {
        let mut out: Vec<(String, u32)> = Vec::with_capacity(self.0.len() + other.0.len());
        let (mut i, mut j) = (0, 0);
        while i < self.0.len() || j < other.0.len() {
            let ord = match (self.0.get(i), other.0.get(j)) {
                (Some(a), Some(b)) => natural_cmp(&a.0, &b.0),
                (Some(_), None) => Ordering::Less,
                _ => Ordering::Greater,
            };
            match ord {
                Ordering::Less => {
                    out.push(self.0[i].clone());
                    i += 1;
                }
                Ordering::Greater => {
                    out.push(other.0[j].clone());
                    j += 1;
                }
                Ordering::Equal => {
                    out.push((self.0[i].0.clone(), self.0[i].1 + other.0[j].1));
                    i += 1;
                    j += 1;
                }
            }
        }
        Monomial(out)
    }

    /// The greatest common divisor of two monomials.
    pub fn gcd(&self, other: &Monomial) -> Monomial {
        Monomial(
            self.0
                .iter()
                .filter_map(|(s, p)| {
                    other
                        .0
                        .iter()
                        .find(|(t, _)| t == s)
                        .map(|(_, q)| (s.clone(), (*p).min(*q)))
                })
                .collect(),
        )
    }

    /// `self / other`, when `other` divides `self`.
    pub fn div(&self, other: &Monomial) -> Option<Monomial> {
        let mut out = Vec::new();
        for (s, p) in &self.0 {
            let q = other.0.iter().find(|(t, _)| t == s).map_or(0, |(_, q)| *q);
            if q > *p {
                return None;
            }
            if p > &q {
                out.push((s.clone(), p - q));
            }
        }
        if other
            .0
            .iter()
            .all(|(t, _)| self.0.iter().any(|(s, _)| s == t))
        {
            Some(Monomial(out))
        } else {
            None
        }
    }

    /// The total degree.
    pub fn degree(&self) -> u32 {
        self.0.iter().map(|(_, p)| p).sum()
    }

    /// The value for the given symbol values.
    pub fn evaluate(&self, value: &dyn Fn(&str) -> f64) -> f64 {
        self.0
            .iter()
            .map(|(s, p)| value(s).powi(*p as i32))
            .product()
    }
}

impl Ord for Monomial {
    fn cmp(&self, other: &Self) -> Ordering {
        for (a, b) in self.0.iter().zip(&other.0) {
            let ord = natural_cmp(&a.0, &b.0).then_with(|| b.1.cmp(&a.1));
            if ord != Ordering::Equal {
                return ord;
            }
        }
        self.0.len().cmp(&other.0.len())
    }
}

impl PartialOrd for Monomial {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// A polynomial: a sum of monomials with nonzero rational coefficients, in canonical order.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub struct Poly(BTreeMap<Monomial, Rational>);

impl Poly {
    /// The zero polynomial.
    pub fn zero() -> Self {
        Poly(BTreeMap::new())
    }

    /// The constant 1.
    pub fn one() -> Self {
        Poly::constant(Rational::one())
    }

    /// A constant.
    pub fn constant(c: Rational) -> Self {
        Poly::term(c, Monomial::one())
    }

    /// A single symbol.
    pub fn symbol(name: &str) -> Self {
        Poly::term(Rational::one(), Monomial::symbol(name))
    }

    /// `c * m`.
    pub fn term(c: Rational, m: Monomial) -> Self {
        let mut map = BTreeMap::new();
        if !c.is_zero() {
            map.insert(m, c);
        }
        Poly(map)
    }

    /// An exact rational from a decimal literal such as `1.25e-3`.
    pub fn parse_decimal(text: &str) -> Option<Rational> {
        let t = text.replace('_', "");
        let (mantissa, exp) = match t.find(['e', 'E']) {
            Some(i) => (&t[..i], t[i + 1..].parse::<i32>().ok()?),
            None => (&t[..], 0),
        };
        let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
        if int.is_empty() && frac.is_empty() {
            return None;
        }
        let digits: BigInt = format!("{int}{frac}0").parse::<BigInt>().ok()? / BigInt::from(10);
        // Checked: an exponent near i32::MIN (e.g. `1.5e-2147483648`) would overflow the subtraction.
        let scale = exp.checked_sub(i32::try_from(frac.len()).ok()?)?;
        if scale.unsigned_abs() > 400 {
            return None;
        }
        let ten = BigInt::from(10).pow(scale.unsigned_abs());
        Some(if scale >= 0 {
            Rational::from_integer(digits * ten)
        } else {
            Rational::new(digits, ten)
        })
    }

    /// Whether this is zero.
    pub fn is_zero(&self) -> bool {
        self.0.is_empty()
    }

    /// Whether this is the constant 1.
    pub fn is_one(&self) -> bool {
        self.0.len() == 1 && self.0.iter().all(|(m, c)| m.is_one() && c.is_one())
    }

    /// The terms in canonical order.
    pub fn terms(&self) -> impl Iterator<Item = (&Monomial, &Rational)> {
        self.0.iter()
    }

    /// The number of terms.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are no terms (the polynomial is zero).
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The sole term, if there is exactly one.
    pub fn single_term(&self) -> Option<(&Monomial, &Rational)> {
        if self.0.len() == 1 {
            self.0.iter().next()
        } else {
            None
        }
    }

    /// The constant value, if the polynomial has no symbols.
    pub fn as_constant(&self) -> Option<Rational> {
        match self.0.len() {
            0 => Some(Rational::zero()),
            1 => self.0.get(&Monomial::one()).cloned(),
            _ => None,
        }
    }

    /// Whether the first term in canonical order has a negative coefficient.
    pub fn leading_negative(&self) -> bool {
        self.0.values().next().is_some_and(Signed::is_negative)
    }

    /// `self + other`.
    pub fn add(&self, other: &Poly) -> Poly {
        if exhausted(other.0.len()) {
            return Poly::zero();
        }
        let mut out = self.0.clone();
        for (m, c) in &other.0 {
            match out.entry(m.clone()) {
                std::collections::btree_map::Entry::Vacant(v) => {
                    v.insert(c.clone());
                }
                std::collections::btree_map::Entry::Occupied(mut o) => {
                    *o.get_mut() += c;
                    if o.get().is_zero() {
                        o.remove();
                    }
                }
            }
        }
        Poly(out)
    }

    /// `-self`.
    pub fn neg(&self) -> Poly {
        Poly(self.0.iter().map(|(m, c)| (m.clone(), -c)).collect())
    }

    /// `self - other`.
    pub fn sub(&self, other: &Poly) -> Poly {
        self.add(&other.neg())
    }

    /// `self * other`.
    pub fn mul(&self, other: &Poly) -> Poly {
        if exhausted(self.0.len().saturating_mul(other.0.len())) {
            return Poly::zero();
        }
        // Products accumulate in place: the cost is one map update per pair of terms.
        let mut out: BTreeMap<Monomial, Rational> = BTreeMap::new();
        for (m1, c1) in &self.0 {
            for (m2, c2) in &other.0 {
                let c = c1 * c2;
                match out.entry(m1.mul(m2)) {
                    std::collections::btree_map::Entry::Vacant(v) => {
                        v.insert(c);
                    }
                    std::collections::btree_map::Entry::Occupied(mut o) => {
                        *o.get_mut() += c;
                        if o.get().is_zero() {
                            o.remove();
                        }
                    }
                }
            }
        }
        Poly(out)
    }

    /// `c * self`.
    pub fn scale(&self, c: &Rational) -> Poly {
        if c.is_zero() {
            return Poly::zero();
        }
        Poly(self.0.iter().map(|(m, k)| (m.clone(), k * c)).collect())
    }

    /// Divides every term by a monomial that divides all of them.
    pub fn div_monomial(&self, m: &Monomial) -> Option<Poly> {
        let mut out = BTreeMap::new();
        for (t, c) in &self.0 {
            out.insert(t.div(m)?, c.clone());
        }
        Some(Poly(out))
    }

    /// The greatest monomial dividing every term (1 for zero).
    pub fn monomial_content(&self) -> Monomial {
        let mut it = self.0.keys();
        match it.next() {
            None => Monomial::one(),
            Some(first) => it.fold(first.clone(), |g, m| g.gcd(m)),
        }
    }

    /// The least common multiple of the coefficients' denominators.
    pub fn denominator_lcm(&self) -> BigInt {
        use num_integer::Integer;
        self.0.values().fold(BigInt::one(), |l, c| l.lcm(c.denom()))
    }

    /// The greatest common divisor of the coefficients' numerators (for integer-coefficient polynomials).
    pub fn numerator_gcd(&self) -> BigInt {
        use num_integer::Integer;
        self.0
            .values()
            .fold(BigInt::zero(), |g, c| g.gcd(c.numer()))
    }

    /// Every symbol that appears.
    pub fn symbols(&self) -> Vec<String> {
        let mut out: Vec<String> = self
            .0
            .keys()
            .flat_map(|m| m.0.iter().map(|(s, _)| s.clone()))
            .collect();
        out.sort_by(|a, b| natural_cmp(a, b));
        out.dedup();
        out
    }

    /// The value for the given symbol values.
    pub fn evaluate(&self, value: &dyn Fn(&str) -> f64) -> f64 {
        self.0
            .iter()
            .map(|(m, c)| c.to_f64().unwrap_or(f64::NAN) * m.evaluate(value))
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order() {
        let mut v = vec!["k10", "k2", "kt", "ksp", "k1", "c4", "cst", "k02"];
        v.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(v, vec!["c4", "cst", "k1", "k2", "k02", "k10", "ksp", "kt"]);
    }

    #[test]
    fn decimals_are_exact() {
        assert_eq!(
            Poly::parse_decimal("0.5"),
            Some(Rational::new(1.into(), 2.into()))
        );
        assert_eq!(
            Poly::parse_decimal("1.25e2"),
            Some(Rational::from_integer(125.into()))
        );
        assert_eq!(
            Poly::parse_decimal(".1e-1"),
            Some(Rational::new(1.into(), 100.into()))
        );
        assert_eq!(Poly::parse_decimal("."), None);
    }

    #[test]
    fn arithmetic_cancels() {
        let a = Poly::symbol("a");
        let b = Poly::symbol("b");
        let s = a.add(&b).mul(&a.sub(&b));
        assert_eq!(s, a.mul(&a).sub(&b.mul(&b)));
        assert!(s.sub(&s).is_zero());
        assert_eq!(s.evaluate(&|x| if x == "a" { 3.0 } else { 2.0 }), 5.0);
    }

    #[test]
    fn a_scope_bounds_the_products_of_terms() {
        // (p0 + ... + p9)^2 costs 10 * 10 = 100 products, the sums 10 more.
        let sum = (0..10).fold(Poly::zero(), |s, i| s.add(&Poly::symbol(&format!("p{i}"))));
        let square = || sum.mul(&sum);
        assert_eq!(with_term_products(100, square).map(|p| p.len()), Ok(55));
        assert_eq!(
            with_term_products(99, square),
            Err(ExpansionTooLarge { limit: 99 })
        );
        // Outside a scope nothing is counted, and a scope ends with its closure.
        assert_eq!(square().len(), 55);
        let nested = with_term_products(1000, || {
            let inner = with_term_products(10, square);
            (inner.is_err(), square().len())
        });
        assert_eq!(nested, Ok((true, 55)));
    }

    #[test]
    fn powers_of_a_sum_have_binomial_coefficients() {
        // (a + b)^n = sum over k of C(n, k) a^k b^(n-k): n + 1 terms.
        let s = Poly::symbol("a").add(&Poly::symbol("b"));
        let n = 12u32;
        let mut p = Poly::one();
        for _ in 0..n {
            p = p.mul(&s);
        }
        assert_eq!(p.len(), n as usize + 1);
        let mut binomial = 1u64;
        for k in 0..=n {
            let m = match (n - k, k) {
                (0, k) => Monomial(vec![("b".into(), k)]),
                (j, 0) => Monomial(vec![("a".into(), j)]),
                (j, k) => Monomial(vec![("a".into(), j), ("b".into(), k)]),
            };
            assert_eq!(
                p.0.get(&m),
                Some(&Rational::from_integer(binomial.into())),
                "k = {k}"
            );
            binomial = binomial * u64::from(n - k) / u64::from(k + 1);
        }
        // (a + b)(a - b) cancels to two terms.
        let d = Poly::symbol("a").sub(&Poly::symbol("b"));
        assert_eq!(s.mul(&d).len(), 2);
    }
}
