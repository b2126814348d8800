//! Units: each parameter checked against the quantity it is used as, and the dimensions and exact
//! polynomials of lever-arm and delay expressions.

use super::*;
use crate::symbolic::MAX_EXPANDED_TERMS;

impl<'a> Validator<'a> {
    /// Resolves a parameter used in `role`, checking its unit.
    pub(super) fn use_parameter(
        &mut self,
        ident: &Ident,
        role: Role,
        dim: Dimension,
    ) -> Option<usize> {
        let Some(&i) = self.params.get(ident.name.as_str()) else {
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
            Role::Length | Role::Delay => 1,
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
        let dim = self.dimension(e)?;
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
                    ExprNode::Negate(a) => stack.extend([Visit::Exit(e), Visit::Enter(a)]),
                    ExprNode::Binary(_, a, b) => {
                        stack.extend([Visit::Exit(e), Visit::Enter(b), Visit::Enter(a)]);
                    }
                },
                Visit::Exit(e) => {
                    let p = match &e.node {
                        ExprNode::Negate(_) => values.pop()?.neg(),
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

    /// The dimension of an expression; numbers are dimensionless. Reports unknown names and sums of unlike units.
    pub(super) fn dimension(&mut self, root: &Expr) -> Option<Dimension> {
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
                    ExprNode::Negate(a) => stack.extend([Visit::Exit(e), Visit::Enter(a)]),
                    ExprNode::Binary(_, a, b) => {
                        stack.extend([Visit::Exit(e), Visit::Enter(b), Visit::Enter(a)]);
                    }
                },
                Visit::Exit(e) => match &e.node {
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
}

/// A step of a post-order walk over an expression: first its operands, then the node itself.
enum Visit<'e> {
    Enter(&'e Expr),
    Exit(&'e Expr),
}
