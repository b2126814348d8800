//! Coefficients: an element's coefficient or a derived parameter's value, an exact expression over the
//! model's parameters with a compiled form for evaluating it at parameter values.

use crate::symbolic::SymExpr;

/// One step of a coefficient's evaluation on a value stack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Op {
    /// Push a number.
    Number(f64),
    /// Push the value of the parameter with this index.
    Parameter(usize),
    /// Negate the top value.
    Negate,
    /// Combine the two top values with one of `+ - * /`.
    Binary(char),
    /// Raise the top value to an integer power.
    Power(i32),
}

/// An exact expression over the model's parameters: an element's coefficient or a derived parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Coefficient {
    /// The expression as written (`2 * kt`), or the parameter's name.
    pub text: String,
    /// The expression over the model's parameter symbols, derived parameters replaced by theirs.
    pub expr: SymExpr,
    /// The parameter it is, when it is a single one.
    pub parameter: Option<usize>,
    /// The indices of the parameters it reads, ascending.
    pub reads: Vec<usize>,
    program: Vec<Op>,
}

impl Coefficient {
    /// The coefficient that is the parameter `index`, named `name`.
    pub fn parameter(index: usize, name: &str) -> Self {
        Coefficient {
            text: name.to_string(),
            expr: SymExpr::from_poly(crate::symbolic::Poly::symbol(name)),
            parameter: Some(index),
            reads: vec![index],
            program: vec![Op::Parameter(index)],
        }
    }

    /// A coefficient from its parts; `program` evaluates `expr` numerically.
    pub(crate) fn from_parts(text: String, expr: SymExpr, program: Vec<Op>) -> Self {
        let mut reads: Vec<usize> = program
            .iter()
            .filter_map(|op| match op {
                Op::Parameter(i) => Some(*i),
                _ => None,
            })
            .collect();
        reads.sort_unstable();
        reads.dedup();
        let parameter = match program.as_slice() {
            [Op::Parameter(i)] => Some(*i),
            _ => None,
        };
        Coefficient {
            text,
            expr,
            parameter,
            reads,
            program,
        }
    }

    /// The steps that evaluate it, for inlining into another coefficient.
    pub(crate) fn program(&self) -> &[Op] {
        &self.program
    }

    /// Its value at the parameter values `values` (declaration order).
    pub fn value(&self, values: &[f64]) -> f64 {
        if let [Op::Parameter(i)] = self.program.as_slice() {
            return values[*i];
        }
        let mut stack: Vec<f64> = Vec::with_capacity(8);
        for op in &self.program {
            match *op {
                Op::Number(x) => stack.push(x),
                Op::Parameter(i) => stack.push(values[i]),
                Op::Negate => {
                    if let Some(x) = stack.last_mut() {
                        *x = -*x;
                    }
                }
                Op::Power(n) => {
                    if let Some(x) = stack.last_mut() {
                        *x = x.powi(n);
                    }
                }
                Op::Binary(op) => {
                    let b = stack.pop().unwrap_or(f64::NAN);
                    let a = stack.pop().unwrap_or(f64::NAN);
                    stack.push(match op {
                        '+' => a + b,
                        '-' => a - b,
                        '*' => a * b,
                        _ => a / b,
                    });
                }
            }
        }
        stack.pop().unwrap_or(f64::NAN)
    }

    /// Whether it reads the parameter `index`.
    pub fn reads(&self, index: usize) -> bool {
        self.reads.binary_search(&index).is_ok()
    }

    /// The text to show where the coefficient multiplies something: its name, or `(expr)` without spaces.
    pub fn factor_text(&self) -> String {
        let text = self.text.replace(' ', "");
        if text.chars().all(|c| c.is_alphanumeric() || c == '_') {
            text
        } else {
            format!("({text})")
        }
    }
}

/// A derived parameter of a validated model: `param NAME = EXPR UNIT`.
#[derive(Debug, Clone, PartialEq)]
pub struct DerivedInfo {
    /// Its name.
    pub name: String,
    /// Its value as an expression of the model's parameters.
    pub value: Coefficient,
    /// The unit as written.
    pub unit_text: String,
    /// What it is.
    pub description: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn programs_evaluate_in_postfix_order() {
        // (p0 - 2) * p1^-2, at p0 = 5, p1 = 4: 3/16.
        let c = Coefficient::from_parts(
            "(a - 2) * b^-2".into(),
            SymExpr::zero(),
            vec![
                Op::Parameter(0),
                Op::Number(2.0),
                Op::Binary('-'),
                Op::Parameter(1),
                Op::Power(-2),
                Op::Binary('*'),
            ],
        );
        assert_eq!(c.value(&[5.0, 4.0]), 3.0 / 16.0);
        assert_eq!(c.reads, vec![0, 1]);
        assert_eq!(c.parameter, None);
        assert_eq!(Coefficient::parameter(1, "b").value(&[5.0, 4.0]), 4.0);
    }
}
