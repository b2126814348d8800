//! Units: each parameter checked against the quantity it is used as, the dimensions and exact
//! polynomials of lever-arm and delay expressions, and the exact expressions of element coefficients
//! and derived parameters.

use super::*;
use crate::model::coefficient::Op;
use crate::symbolic::{MAX_EXPANDED_TERMS, SymExpr};

/// The most evaluation steps a coefficient may take once its derived parameters are written out.
pub const MAX_COEFFICIENT_STEPS: usize = 4096;

/// The highest power of one symbol or base unit an expression may reach (`a^16^16^16` is refused).
pub const MAX_DEGREE: u32 = 1024;

/// The highest power of any symbol in a polynomial.
fn degree(p: &Poly) -> u32 {
    p.terms()
        .flat_map(|(m, _)| m.factors().iter().map(|(_, e)| *e))
        .max()
        .unwrap_or(0)
}

/// The error for an expression whose powers grow past [`MAX_DEGREE`].
fn too_high(at: crate::lang::span::Span) -> Diagnostic {
    Diagnostic::new(
        at,
        format!("powers too high: the expression reaches a power beyond {MAX_DEGREE}"),
    )
    .with_label("the limit is passed here")
    .with_hint("raise to smaller powers, or declare a parameter for the value")
}

impl<'a> Validator<'a> {
    /// Resolves a parameter used in `role`, checking its unit.
    pub(super) fn use_parameter(
        &mut self,
        ident: &Ident,
        role: Role,
        dim: Dimension,
    ) -> Option<usize> {
        let Some(&i) = self.params.get(ident.name.as_str()) else {
            if let Some(&j) = self.derived.get(ident.name.as_str()) {
                let d = &self.ir.derived[j];
                let (at, text) = (d.name.span, d.expr.to_text());
                self.error(
                    Diagnostic::new(
                        ident.span,
                        format!(
                            "`{}` is a derived parameter; {} names a plain parameter",
                            ident.name,
                            dim.quantity()
                        ),
                    )
                    .with_label("a derived parameter")
                    .with_note(at, "derived here")
                    .with_hint(format!(
                        "declare `{}` with a value instead of `{text}`",
                        ident.name
                    )),
                );
                return None;
            }
            let hint = did_you_mean(
                &ident.name,
                self.ir.parameters.iter().map(|p| p.name.name.as_str()),
            )
            .unwrap_or_else(|| {
                format!(
                    "declare it: `param {} = VALUE {}`",
                    ident.name,
                    dim.unit_name()
                )
            });
            self.error(
                Diagnostic::new(ident.span, format!("unknown parameter `{}`", ident.name))
                    .with_label("not a declared parameter")
                    .with_hint(hint),
            );
            return None;
        };
        let p = &self.ir.parameters[i];
        if p.unit != dim {
            self.error(
                Diagnostic::new(
                    ident.span,
                    format!(
                        "unit mismatch: `{}` is used as {} ({}) but declared in {}",
                        ident.name,
                        dim.quantity(),
                        dim.unit_name(),
                        p.unit_text
                    ),
                )
                .with_label(format!("expected {}", dim.unit_name()))
                .with_note(p.unit_span, "unit declared")
                .with_hint(format!(
                    "declare `{}` in {}, or use a parameter that is {}",
                    ident.name,
                    dim.unit_name(),
                    dim.quantity()
                )),
            );
            return Some(i);
        }
        // The strictest use decides which values are allowed.
        let rank = |r: Role| match r {
            Role::Unused => 0,
            Role::Length | Role::Delay | Role::Factor => 1,
            Role::Damping => 2,
            _ => 3,
        };
        if rank(role) > rank(self.roles[i]) {
            self.roles[i] = role;
            self.role_spans[i] = Some(ident.clone());
        }
        Some(i)
    }

    /// Converts a lever-arm expression to a polynomial in parameters, checking it is a length.
    pub(super) fn lever_arm(&mut self, e: &Expr) -> Option<Poly> {
        let has_params = !e.parameters().is_empty();
        let dim = self.dimension(e, false)?;
        if has_params && dim != Dimension::LENGTH {
            self.error(
                Diagnostic::new(
                    e.span,
                    format!(
                        "a lever arm must be a length (m), this is {}",
                        dim.unit_name()
                    ),
                )
                .with_label("expected m")
                .with_hint("use parameters declared in m"),
            );
            return None;
        }
        for p in e.parameters() {
            self.use_parameter(
                &p,
                Role::Length,
                self.ir.parameters[*self.params.get(p.name.as_str())?].unit,
            );
        }
        self.polynomial(e)
    }

    /// The exact polynomial of a lever arm, within [`MAX_EXPANDED_TERMS`] terms; the first error ends it.
    pub(super) fn polynomial(&mut self, root: &Expr) -> Option<Poly> {
        // Post-order over an explicit stack: no recursion, whatever the expression's depth.
        let mut stack = vec![Visit::Enter(root)];
        let mut values: Vec<Poly> = Vec::new();
        while let Some(visit) = stack.pop() {
            match visit {
                Visit::Enter(e) => match &e.node {
                    ExprNode::Number(s) => match Poly::parse_decimal(s) {
                        Some(c) => values.push(Poly::constant(c)),
                        None => {
                            // Without this error the lever arm would be dropped silently.
                            self.error(
                                Diagnostic::new(e.span, format!("`{s}` cannot be used as an exact lever arm"))
                                    .with_hint("lever arms are exact: round the number so that it needs no power of ten beyond 10^400"),
                            );
                            return None;
                        }
                    },
                    ExprNode::Parameter(p) => values.push(Poly::symbol(p)),
                    ExprNode::Negate(a) | ExprNode::Power(a, _) => {
                        stack.extend([Visit::Exit(e), Visit::Enter(a)]);
                    }
                    ExprNode::Binary(_, a, b) => {
                        stack.extend([Visit::Exit(e), Visit::Enter(b), Visit::Enter(a)]);
                    }
                },
                Visit::Exit(e) => {
                    let p = match &e.node {
                        ExprNode::Negate(_) => values.pop()?.neg(),
                        ExprNode::Power(a, n) => {
                            let base = values.pop()?;
                            let base = if *n >= 0 {
                                base
                            } else {
                                match base.as_constant() {
                                    Some(c) if !num_traits::Zero::is_zero(&c) => Poly::constant(
                                        <crate::symbolic::Rational as num_traits::One>::one() / c,
                                    ),
                                    Some(_) => {
                                        self.error(Diagnostic::new(a.span, "division by zero"));
                                        return None;
                                    }
                                    None => {
                                        self.error(
                                            Diagnostic::new(e.span, "a lever arm may be divided only by a number")
                                                .with_hint("a negative power divides: declare a parameter for the quotient instead"),
                                        );
                                        return None;
                                    }
                                }
                            };
                            let mut p = Poly::one();
                            for _ in 0..n.unsigned_abs() {
                                p = p.mul(&base);
                                if p.len() > MAX_EXPANDED_TERMS {
                                    break;
                                }
                            }
                            p
                        }
                        ExprNode::Binary(op, _, b) => {
                            let pb = values.pop()?;
                            let pa = values.pop()?;
                            match op {
                                '+' => pa.add(&pb),
                                '-' => pa.sub(&pb),
                                '*' => pa.mul(&pb),
                                _ => match pb.as_constant() {
                                    Some(c) if !num_traits::Zero::is_zero(&c) => pa.scale(
                                        &(<crate::symbolic::Rational as num_traits::One>::one()
                                            / c),
                                    ),
                                    Some(_) => {
                                        self.error(Diagnostic::new(b.span, "division by zero"));
                                        return None;
                                    }
                                    None => {
                                        self.error(
                                            Diagnostic::new(b.span, "a lever arm may be divided only by a number")
                                                .with_hint("declare a parameter for the quotient, e.g. `param half_track = 0.75 m`"),
                                        );
                                        return None;
                                    }
                                },
                            }
                        }
                        ExprNode::Number(_) | ExprNode::Parameter(_) => continue,
                    };
                    if degree(&p) > MAX_DEGREE {
                        self.error(too_high(e.span));
                        return None;
                    }
                    // Every partial result stays within the limit, so no product costs more than its square.
                    if p.len() > MAX_EXPANDED_TERMS {
                        self.error(
                            Diagnostic::new(
                                e.span,
                                format!(
                                    "lever arm too large: it expands to {} terms, more than the limit of {MAX_EXPANDED_TERMS}",
                                    p.len()
                                ),
                            )
                            .with_label("expands to too many terms")
                            .with_hint("lever arms are exact polynomials: multiply out fewer sums, or declare a parameter for the offset"),
                        );
                        return None;
                    }
                    values.push(p);
                }
            }
        }
        values.pop()
    }

    /// The dimension of an expression; numbers are dimensionless. Reports unknown names and sums of unlike
    /// units, and derived parameters unless `derived` allows them (coefficients and derived parameters do).
    pub(super) fn dimension(&mut self, root: &Expr, derived: bool) -> Option<Dimension> {
        // Post-order over an explicit stack; each value carries whether its subexpression names a parameter.
        let mut stack = vec![Visit::Enter(root)];
        let mut values: Vec<(Option<Dimension>, bool)> = Vec::new();
        while let Some(visit) = stack.pop() {
            match visit {
                Visit::Enter(e) => match &e.node {
                    ExprNode::Number(_) => values.push((Some(Dimension::ONE), false)),
                    ExprNode::Parameter(p) => {
                        let dim = match self.params.get(p.as_str()) {
                            Some(&i) => Some(self.ir.parameters[i].unit),
                            None if derived && self.derived.contains_key(p.as_str()) => {
                                Some(self.ir.derived[self.derived[p.as_str()]].unit)
                            }
                            None if self.derived.contains_key(p.as_str()) => {
                                let d = &self.ir.derived[self.derived[p.as_str()]];
                                let text = d.expr.to_text();
                                let at = d.name.span;
                                self.error(
                                    Diagnostic::new(e.span, format!("`{p}` is a derived parameter, which lever arms and delays cannot use"))
                                        .with_label("a derived parameter")
                                        .with_note(at, "derived here")
                                        .with_hint(format!("write its expression `{text}` here instead")),
                                );
                                None
                            }
                            None => {
                                let hint = did_you_mean(
                                    p,
                                    self.ir.parameters.iter().map(|q| q.name.name.as_str()),
                                )
                                .unwrap_or_else(|| {
                                    format!("declare it with `param {p} = VALUE UNIT`")
                                });
                                self.error(
                                    Diagnostic::new(e.span, format!("unknown parameter `{p}`"))
                                        .with_label("not a declared parameter")
                                        .with_hint(hint),
                                );
                                None
                            }
                        };
                        values.push((dim, true));
                    }
                    ExprNode::Negate(a) | ExprNode::Power(a, _) => {
                        stack.extend([Visit::Exit(e), Visit::Enter(a)]);
                    }
                    ExprNode::Binary(_, a, b) => {
                        stack.extend([Visit::Exit(e), Visit::Enter(b), Visit::Enter(a)]);
                    }
                },
                Visit::Exit(e) => match &e.node {
                    ExprNode::Power(_, n) => {
                        let (d, params) = values.pop()?;
                        let limit = MAX_DEGREE as i64;
                        let fits = |x: i32| (x as i64 * *n as i64).abs() <= limit;
                        if let Some(d) = d
                            && !(fits(d.mass) && fits(d.length) && fits(d.time))
                        {
                            self.error(too_high(e.span));
                            return None;
                        }
                        values.push((d.map(|d| d.pow(*n)), params));
                    }
                    ExprNode::Binary(op, ..) => {
                        let (db, params_b) = values.pop()?;
                        let (da, params_a) = values.pop()?;
                        let dim = match (da, db) {
                            (Some(da), Some(db)) => match op {
                                '*' => Some(da * db),
                                '/' => Some(da / db),
                                _ => {
                                    if !params_a {
                                        Some(db)
                                    } else if !params_b || da == db {
                                        Some(da)
                                    } else {
                                        self.error(
                                            Diagnostic::new(
                                                e.span,
                                                format!(
                                                    "cannot add {} and {}",
                                                    da.unit_name(),
                                                    db.unit_name()
                                                ),
                                            )
                                            .with_hint(
                                                "both sides of `+` and `-` need the same unit",
                                            ),
                                        );
                                        None
                                    }
                                }
                            },
                            _ => None,
                        };
                        values.push((dim, params_a || params_b));
                    }
                    // A negation keeps its operand's value.
                    ExprNode::Negate(_) | ExprNode::Number(_) | ExprNode::Parameter(_) => {}
                },
            }
        }
        values.pop()?.0
    }
    /// Resolves the derived parameters: unique names, no cycles, known names, units that match the
    /// expressions; fills `self.resolved` in declaration order.
    pub(super) fn derived_parameters(&mut self) {
        let ir = self.ir;
        for (i, d) in ir.derived.iter().enumerate() {
            let first = match (
                self.params.get(d.name.name.as_str()),
                self.derived.get(d.name.name.as_str()),
            ) {
                (Some(&j), _) => Some(ir.parameters[j].name.span),
                (None, Some(&j)) => Some(ir.derived[j].name.span),
                (None, None) => None,
            };
            match first {
                Some(at) => self.error(
                    Diagnostic::new(
                        d.name.span,
                        format!("parameter `{}` is declared twice", d.name.name),
                    )
                    .with_label("declared again")
                    .with_note(at, "first declared")
                    .with_hint("give each parameter its own name"),
                ),
                None => {
                    self.derived.insert(d.name.name.as_str(), i);
                }
            }
        }
        // The derived parameters each one names, then an order in which every one follows those it names.
        let deps: Vec<Vec<usize>> = ir
            .derived
            .iter()
            .map(|d| {
                let mut v: Vec<usize> = d
                    .expr
                    .parameters()
                    .iter()
                    .filter(|p| !self.params.contains_key(p.name.as_str()))
                    .filter_map(|p| self.derived.get(p.name.as_str()).copied())
                    .collect();
                v.sort_unstable();
                v.dedup();
                v
            })
            .collect();
        let n = ir.derived.len();
        let mut waiting: Vec<usize> = deps.iter().map(Vec::len).collect();
        let mut users: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (i, ds) in deps.iter().enumerate() {
            for &j in ds {
                users[j].push(i);
            }
        }
        let mut ready: Vec<usize> = (0..n).filter(|&i| waiting[i] == 0).rev().collect();
        let mut order = Vec::with_capacity(n);
        while let Some(i) = ready.pop() {
            order.push(i);
            for &u in &users[i] {
                waiting[u] -= 1;
                if waiting[u] == 0 {
                    ready.push(u);
                }
            }
        }
        // What is left waits on a cycle: report each cycle once, at its first parameter.
        let mut reported = vec![false; n];
        for start in 0..n {
            if waiting[start] == 0 || reported[start] {
                continue;
            }
            let mut path = vec![start];
            let mut at = start;
            let cycle = loop {
                let Some(&next) = deps[at].iter().find(|&&j| waiting[j] > 0) else {
                    break None;
                };
                if let Some(k) = path.iter().position(|&p| p == next) {
                    break Some(path[k..].to_vec());
                }
                path.push(next);
                at = next;
            };
            let Some(cycle) = cycle else { continue };
            if cycle.iter().any(|&c| reported[c]) {
                continue;
            }
            for &c in &cycle {
                reported[c] = true;
            }
            let names: Vec<&str> = cycle
                .iter()
                .chain(std::iter::once(&cycle[0]))
                .map(|&c| ir.derived[c].name.name.as_str())
                .collect();
            let head = &ir.derived[cycle[0]];
            let mut d = Diagnostic::new(
                head.expr.span,
                format!(
                    "derived parameter `{}` depends on itself: {}",
                    head.name.name,
                    names.join(" -> ")
                ),
            )
            .with_label("part of a cycle")
            .with_hint("give one of them a value instead of an expression");
            if cycle.len() > 1 {
                d = d.with_note(ir.derived[cycle[1]].span, "next in the cycle");
            }
            self.error(d);
        }
        for i in order {
            let d = &ir.derived[i];
            let Some(found) = self.dimension(&d.expr, true) else {
                continue;
            };
            if found != d.unit && !d.expr.parameters().is_empty() {
                self.error(
                    Diagnostic::new(
                        d.expr.span,
                        format!(
                            "unit mismatch: `{}` is in {}, but `{}` is declared in {}",
                            d.expr.to_text(),
                            found.unit_name(),
                            d.name.name,
                            d.unit_text
                        ),
                    )
                    .with_label(format!("this is {}", found.unit_name()))
                    .with_note(d.unit_span, "unit declared")
                    .with_hint(format!(
                        "declare `{}` in {}, or check the units of the parameters in the expression",
                        d.name.name,
                        found.unit_name()
                    )),
                );
                continue;
            }
            self.resolved[i] = self.expression_coefficient(&d.expr);
        }
    }

    /// An element's coefficient: a parameter checked as before, or an expression whose unit must be the
    /// element's and whose value at the defaults must suit it.
    pub(super) fn element_coefficient(&mut self, e: &ir::Element) -> Option<Coefficient> {
        let role = e.kind.role();
        let dim = e.kind.dimension();
        if let Some(id) = e.coefficient.as_parameter()
            && !self.derived.contains_key(id.name.as_str())
        {
            return self
                .use_parameter(&id, role, dim)
                .map(|i| Coefficient::parameter(i, &id.name));
        }
        let found = self.dimension(&e.coefficient, true)?;
        let text = e.coefficient.to_text();
        // A plain number is taken in the element's SI unit.
        let plain = e.coefficient.parameters().is_empty();
        if found != dim && !plain {
            self.error(
                Diagnostic::new(
                    e.coefficient.span,
                    format!(
                        "unit mismatch: the {} coefficient `{text}` is in {}, but must be {} ({})",
                        e.kind.keyword(),
                        found.unit_name(),
                        dim.quantity(),
                        dim.unit_name()
                    ),
                )
                .with_label(format!(
                    "expected {}, found {}",
                    dim.unit_name(),
                    found.unit_name()
                ))
                .with_hint(format!(
                    "check the units of the parameters in the expression: it must come out in {}",
                    dim.unit_name()
                )),
            );
            return None;
        }
        let coefficient = self.expression_coefficient(&e.coefficient)?;
        for &i in &coefficient.reads {
            let name = self.ir.parameters[i].name.name.clone();
            let unit = self.ir.parameters[i].unit;
            self.use_parameter(&Ident::new(name, e.coefficient.span), Role::Factor, unit);
        }
        let defaults: Vec<f64> = self.ir.parameters.iter().map(|p| p.value).collect();
        let value = coefficient.value(&defaults);
        if let Err(why) = coefficient_check(e.kind, &text, value) {
            self.error(
                Diagnostic::new(e.coefficient.span, why)
                    .with_label("at the default values")
                    .with_hint("check the signs and values of the parameters in the expression"),
            );
            return None;
        }
        Some(coefficient)
    }

    /// The exact expression and evaluation steps of an expression over parameters, derived parameters
    /// written out; the first error ends it.
    pub(super) fn expression_coefficient(&mut self, root: &Expr) -> Option<Coefficient> {
        let mut stack = vec![Visit::Enter(root)];
        let mut values: Vec<(SymExpr, Vec<Op>)> = Vec::new();
        while let Some(visit) = stack.pop() {
            match visit {
                Visit::Enter(e) => match &e.node {
                    ExprNode::Number(s) => {
                        let (Some(c), Some(x)) = (Poly::parse_decimal(s), ir::parse_number(s))
                        else {
                            self.error(
                                Diagnostic::new(e.span, format!("`{s}` cannot be used as an exact coefficient"))
                                    .with_hint("coefficients are exact: round the number so that it needs no power of ten beyond 10^400"),
                            );
                            return None;
                        };
                        values.push((SymExpr::from_poly(Poly::constant(c)), vec![Op::Number(x)]));
                    }
                    ExprNode::Parameter(p) => {
                        if let Some(&i) = self.params.get(p.as_str()) {
                            values.push((
                                SymExpr::from_poly(Poly::symbol(p)),
                                vec![Op::Parameter(i)],
                            ));
                        } else {
                            let j = *self.derived.get(p.as_str())?;
                            let c = self.resolved[j].as_ref()?;
                            values.push((c.expr.clone(), c.program().to_vec()));
                        }
                    }
                    ExprNode::Negate(a) | ExprNode::Power(a, _) => {
                        stack.extend([Visit::Exit(e), Visit::Enter(a)]);
                    }
                    ExprNode::Binary(_, a, b) => {
                        stack.extend([Visit::Exit(e), Visit::Enter(b), Visit::Enter(a)]);
                    }
                },
                Visit::Exit(e) => {
                    let (value, program) = match &e.node {
                        ExprNode::Negate(_) => {
                            let (x, mut p) = values.pop()?;
                            p.push(Op::Negate);
                            (x.neg(), p)
                        }
                        ExprNode::Power(a, n) => {
                            let (x, mut p) = values.pop()?;
                            let base = if *n >= 0 {
                                x
                            } else if x.is_zero() {
                                self.error(
                                    Diagnostic::new(a.span, "division by zero")
                                        .with_label("this is 0"),
                                );
                                return None;
                            } else {
                                SymExpr::ratio(x.denominator().clone(), x.numerator().clone())
                            };
                            let mut r = SymExpr::one();
                            for _ in 0..n.unsigned_abs() {
                                r = r.mul(&base);
                                if r.numerator().len() + r.denominator().len() > MAX_EXPANDED_TERMS
                                {
                                    break;
                                }
                            }
                            p.push(Op::Power(*n));
                            (r, p)
                        }
                        ExprNode::Binary(op, _, b) => {
                            let (y, q) = values.pop()?;
                            let (x, mut p) = values.pop()?;
                            p.extend(q);
                            p.push(Op::Binary(*op));
                            let v = match op {
                                '+' => x.add(&y),
                                '-' => x.sub(&y),
                                '*' => x.mul(&y),
                                _ => {
                                    if y.is_zero() {
                                        self.error(
                                            Diagnostic::new(b.span, "division by zero")
                                                .with_label("this is 0"),
                                        );
                                        return None;
                                    }
                                    x.mul(&SymExpr::ratio(
                                        y.denominator().clone(),
                                        y.numerator().clone(),
                                    ))
                                }
                            };
                            (v, p)
                        }
                        ExprNode::Number(_) | ExprNode::Parameter(_) => continue,
                    };
                    if degree(value.numerator()).max(degree(value.denominator())) > MAX_DEGREE {
                        self.error(too_high(e.span));
                        return None;
                    }
                    let terms = value.numerator().len() + value.denominator().len();
                    if terms > MAX_EXPANDED_TERMS || program.len() > MAX_COEFFICIENT_STEPS {
                        self.error(
                            Diagnostic::new(
                                e.span,
                                format!(
                                    "expression too large: it expands to {terms} terms and {} steps, more than the limits of {MAX_EXPANDED_TERMS} and {MAX_COEFFICIENT_STEPS}",
                                    program.len()
                                ),
                            )
                            .with_label("expands too far")
                            .with_hint("coefficients are exact quotients of polynomials: multiply out fewer sums and powers"),
                        );
                        return None;
                    }
                    values.push((value, program));
                }
            }
        }
        let (expr, program) = values.pop()?;
        Some(Coefficient::from_parts(root.to_text(), expr, program))
    }
}

/// Checks a coefficient's value for an element of `kind`; the error names the expression and the value.
pub(crate) fn coefficient_check(kind: ElementKind, text: &str, value: f64) -> Result<(), String> {
    let (ok, what) = match kind {
        ElementKind::Spring => (value > 0.0, "a stiffness, must be positive"),
        ElementKind::Damper => (value >= 0.0, "a damping coefficient, must not be negative"),
        ElementKind::Inerter => (value > 0.0, "an inertance, must be positive"),
    };
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(format!(
            "the {} coefficient `{text}` is {value}; it is {what}",
            kind.keyword()
        ))
    }
}

/// A step of a post-order walk over an expression: first its operands, then the node itself.
enum Visit<'e> {
    Enter(&'e Expr),
    Exit(&'e Expr),
}
