//! Physical units of parameters as dimensions over mass, length and time.

use serde::Serialize;
use std::fmt;

/// A physical dimension as integer exponents of mass (kg), length (m) and time (s).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize)]
pub struct Dimension {
    /// Exponent of mass.
    pub mass: i32,
    /// Exponent of length.
    pub length: i32,
    /// Exponent of time.
    pub time: i32,
}

impl Dimension {
    /// Dimensionless.
    pub const ONE: Dimension = Dimension::new(0, 0, 0);
    /// kg: masses and inerter coefficients.
    pub const MASS: Dimension = Dimension::new(1, 0, 0);
    /// m: lever arms and lengths.
    pub const LENGTH: Dimension = Dimension::new(0, 1, 0);
    /// s: delays.
    pub const TIME: Dimension = Dimension::new(0, 0, 1);
    /// N/m = kg/s^2: spring stiffness.
    pub const STIFFNESS: Dimension = Dimension::new(1, 0, -2);
    /// N*s/m = kg/s: damping coefficient.
    pub const DAMPING: Dimension = Dimension::new(1, 0, -1);
    /// kg*m^2: moment of inertia.
    pub const INERTIA: Dimension = Dimension::new(1, 2, 0);
    /// m/s: speed.
    pub const SPEED: Dimension = Dimension::new(0, 1, -1);

    /// A dimension from its exponents.
    pub const fn new(mass: i32, length: i32, time: i32) -> Self {
        Dimension { mass, length, time }
    }

    /// The dimension raised to an integer power.
    pub fn pow(self, p: i32) -> Dimension {
        Dimension::new(self.mass * p, self.length * p, self.time * p)
    }

    /// The conventional unit spelling for this dimension (e.g. `N*s/m` for damping).
    pub fn unit_name(self) -> String {
        for (name, dim) in NAMED {
            if *dim == self {
                return (*name).to_string();
            }
        }
        let mut num = Vec::new();
        let mut den = Vec::new();
        for (sym, e) in [("kg", self.mass), ("m", self.length), ("s", self.time)] {
            match e.cmp(&0) {
                std::cmp::Ordering::Greater => num.push(power(sym, e)),
                std::cmp::Ordering::Less => den.push(power(sym, -e)),
                std::cmp::Ordering::Equal => {}
            }
        }
        let n = if num.is_empty() {
            "1".to_string()
        } else {
            num.join("*")
        };
        if den.is_empty() {
            n
        } else {
            format!("{n}/{}", den.join("/"))
        }
    }

    /// What a quantity of this dimension is usually called, for messages.
    pub fn quantity(self) -> &'static str {
        match self {
            Dimension::MASS => "a mass",
            Dimension::LENGTH => "a length",
            Dimension::TIME => "a time",
            Dimension::STIFFNESS => "a stiffness",
            Dimension::DAMPING => "a damping coefficient",
            Dimension::INERTIA => "a moment of inertia",
            Dimension::SPEED => "a speed",
            Dimension::ONE => "a dimensionless number",
            _ => "a quantity",
        }
    }
}

fn power(sym: &str, e: i32) -> String {
    if e == 1 {
        sym.to_string()
    } else {
        format!("{sym}^{e}")
    }
}

impl std::ops::Mul for Dimension {
    type Output = Dimension;

    /// The dimension of a product.
    fn mul(self, o: Dimension) -> Dimension {
        Dimension::new(
            self.mass + o.mass,
            self.length + o.length,
            self.time + o.time,
        )
    }
}

impl std::ops::Div for Dimension {
    type Output = Dimension;

    /// The dimension of a quotient.
    fn div(self, o: Dimension) -> Dimension {
        Dimension::new(
            self.mass - o.mass,
            self.length - o.length,
            self.time - o.time,
        )
    }
}

impl fmt::Display for Dimension {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.unit_name())
    }
}

/// Preferred spellings, first match wins when printing.
const NAMED: &[(&str, Dimension)] = &[
    ("kg", Dimension::MASS),
    ("m", Dimension::LENGTH),
    ("s", Dimension::TIME),
    ("N/m", Dimension::STIFFNESS),
    ("N*s/m", Dimension::DAMPING),
    ("kg*m^2", Dimension::INERTIA),
    ("m/s", Dimension::SPEED),
    ("1", Dimension::ONE),
];

/// The unit spellings the language accepts, for hints.
pub const ACCEPTED_UNITS: &str =
    "kg, N/m, N*s/m, kg*m^2, m, s, m/s, N, rad, 1 (and products/quotients of kg, m, s, N)";

/// Parses a unit such as `N*s/m`, `kg*m^2`, `Ns/m`, `kg m^2` or `1` into its dimension.
///
/// Factors are `kg`, `g`-free SI symbols `m`, `s`, `N` (= kg*m/s^2), `rad` and `1`, joined by `*`, `/`
/// or a space, each optionally raised with `^n`; everything after the first `/` divides.
pub fn parse_unit(text: &str) -> Result<Dimension, String> {
    let text = text.trim();
    if text.is_empty() {
        return Err("empty unit".into());
    }
    let mut dim = Dimension::ONE;
    let mut dividing = false;
    let mut rest = text;
    let mut first = true;
    while !rest.is_empty() {
        let op = rest.chars().next().unwrap_or(' ');
        if !first {
            match op {
                '*' | ' ' => rest = &rest[1..],
                '/' => {
                    dividing = true;
                    rest = &rest[1..];
                }
                _ => {}
            }
        } else if op == '/' {
            return Err(format!("`{text}` starts with `/`"));
        }
        rest = rest.trim_start();
        first = false;
        let end = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '^' || c == '-'))
            .unwrap_or(rest.len());
        let factor = &rest[..end];
        rest = &rest[end..];
        if factor.is_empty() {
            return Err(format!("`{text}` has an operator with nothing after it"));
        }
        let (sym, exp) = match factor.split_once('^') {
            Some((s, e)) => (
                s,
                e.parse::<i32>()
                    .map_err(|_| format!("`{e}` is not an integer exponent"))?,
            ),
            None => (factor, 1),
        };
        let base = match sym {
            "kg" => Dimension::MASS,
            "m" => Dimension::LENGTH,
            "s" => Dimension::TIME,
            "N" => Dimension::new(1, 1, -2),
            "Ns" => Dimension::new(1, 1, -1),
            "rad" | "1" => Dimension::ONE,
            other => return Err(format!("`{other}` is not a known unit symbol")),
        };
        let d = base.pow(exp);
        dim = if dividing { dim / d } else { dim * d };
    }
    Ok(dim)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_common_units() {
        assert_eq!(parse_unit("kg"), Ok(Dimension::MASS));
        assert_eq!(parse_unit("N/m"), Ok(Dimension::STIFFNESS));
        assert_eq!(parse_unit("N*s/m"), Ok(Dimension::DAMPING));
        assert_eq!(parse_unit("Ns/m"), Ok(Dimension::DAMPING));
        assert_eq!(parse_unit("kg*m^2"), Ok(Dimension::INERTIA));
        assert_eq!(parse_unit("kg m^2"), Ok(Dimension::INERTIA));
        assert_eq!(parse_unit("m/s"), Ok(Dimension::SPEED));
        assert_eq!(parse_unit("kg/s^2"), Ok(Dimension::STIFFNESS));
        assert_eq!(parse_unit("1"), Ok(Dimension::ONE));
        assert!(parse_unit("furlong").is_err());
        assert!(parse_unit("N/").is_err());
        assert!(parse_unit("/m").is_err());
    }

    #[test]
    fn names_round_trip() {
        for (name, dim) in NAMED {
            assert_eq!(parse_unit(name).as_ref(), Ok(dim));
            assert_eq!(dim.unit_name(), *name);
        }
        assert_eq!(Dimension::new(1, 1, -3).unit_name(), "kg*m/s^3");
    }
}
