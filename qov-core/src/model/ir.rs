//! The model IR: what a .qov file or a `#[derive(Model)]` declares, before names are resolved or checked.
//!
//! Every item keeps the [`Span`] of the text that declared it so that validation can point at it.

use crate::lang::span::Span;
use crate::model::units::Dimension;
use serde::Serialize;

/// A name as written, with its place.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ident {
    /// The name.
    pub name: String,
    /// Where it was written.
    pub span: Span,
}

impl Ident {
    /// A name at a span.
    pub fn new(name: impl Into<String>, span: Span) -> Self {
        Ident {
            name: name.into(),
            span,
        }
    }
}

/// A whole model as declared.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct ModelIr {
    /// The model's name (`model quarter_7dof`), if declared.
    pub name: Option<Ident>,
    /// The model's description string.
    pub description: Option<String>,
    /// Parameters, in declaration order.
    pub parameters: Vec<Parameter>,
    /// Derived parameters (`param NAME = EXPR UNIT`), in declaration order.
    pub derived: Vec<DerivedParameter>,
    /// Bodies, in declaration order (this fixes the DOF and state order).
    pub bodies: Vec<Body>,
    /// Named points on rigid bodies.
    pub points: Vec<Point>,
    /// Massless nodes between elements in series, in declaration order.
    pub nodes: Vec<Node>,
    /// Prescribed-displacement inputs (road channels).
    pub roads: Vec<Road>,
    /// Springs, dampers and inerters.
    pub elements: Vec<Element>,
    /// Actuator-force inputs.
    pub actuators: Vec<Actuator>,
    /// Named outputs beyond the DOF displacements.
    pub outputs: Vec<Output>,
    /// What elements, DOFs, outputs and actuators are for (`role KIND NAME`), in declaration order.
    pub roles: Vec<RoleDecl>,
}

/// `role KIND NAME [limit = VALUE UNIT] "description"`: what a named element, DOF, output or actuator is for.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoleDecl {
    /// The role: `tyre`, `travel`, `comfort` or `suspension`.
    pub kind: Ident,
    /// The name it is given to.
    pub target: Ident,
    /// A travel limit in metres, with where it was written.
    pub limit: Option<(f64, Span)>,
    /// What the role says.
    pub description: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// `param NAME = VALUE UNIT "description"`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Parameter {
    /// The parameter's symbol, e.g. `k1`.
    pub name: Ident,
    /// The default value in the declared unit's SI base.
    pub value: f64,
    /// Where the value was written.
    pub value_span: Span,
    /// The declared unit's dimension.
    pub unit: Dimension,
    /// The unit as written.
    pub unit_text: String,
    /// Where the unit was written.
    pub unit_span: Span,
    /// What the parameter is.
    pub description: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// `param NAME = EXPR UNIT "description"`: a parameter whose value is an expression of others.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DerivedParameter {
    /// The parameter's name, e.g. `kt2`.
    pub name: Ident,
    /// The expression it stands for.
    pub expr: Expr,
    /// The declared unit's dimension.
    pub unit: Dimension,
    /// The unit as written.
    pub unit_text: String,
    /// Where the unit was written.
    pub unit_span: Span,
    /// What the parameter is.
    pub description: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// A rotational DOF of a rigid body and its moment of inertia.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rotation {
    /// The DOF's name, e.g. `theta`.
    pub dof: Ident,
    /// The inertia parameter, in kg*m^2.
    pub inertia: Ident,
}

/// What kind of body.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum BodyKind {
    /// A point mass with one vertical DOF.
    PointMass,
    /// A rigid body with heave and optional pitch (about the lateral axis) and roll (about the longitudinal).
    Rigid {
        /// Pitch DOF, positive nose up: a point at x forward moves up by x * pitch.
        pitch: Option<Rotation>,
        /// Roll DOF, positive left side up: a point at y to the left moves up by y * roll.
        roll: Option<Rotation>,
    },
}

/// `mass NAME dof=Z mass=M` or `rigid NAME heave=Z mass=M [pitch=.. pitch_inertia=..] [roll=.. roll_inertia=..]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Body {
    /// The body's name, e.g. `chassis`.
    pub name: Ident,
    /// The vertical (heave) DOF's name, e.g. `zsp`.
    pub heave: Ident,
    /// The mass parameter.
    pub mass: Ident,
    /// Point mass or rigid body.
    pub kind: BodyKind,
    /// What the body is.
    pub description: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// `point NAME on BODY x=EXPR y=EXPR`: a point at lever arms from a rigid body's centre of mass.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    /// The point's name.
    pub name: Ident,
    /// The body it is fixed to.
    pub body: Ident,
    /// Forward offset from the centre of mass, in m.
    pub x: Option<Expr>,
    /// Leftward offset from the centre of mass, in m.
    pub y: Option<Expr>,
    /// What the point is.
    pub description: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// `node NAME`: a point with no mass where elements in series meet.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Node {
    /// The node's name.
    pub name: Ident,
    /// What the node is.
    pub description: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// `road NAME [delay=EXPR]`: a prescribed vertical displacement input.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Road {
    /// The channel's name, e.g. `zr`.
    pub name: Ident,
    /// A time delay of this channel against the road profile, in s (e.g. wheelbase/speed).
    pub delay: Option<Expr>,
    /// Which wheel track the channel follows: `left` or `right` (absent: the left, first, track).
    pub track: Option<Ident>,
    /// What the channel is.
    pub description: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// The three passive two-terminal elements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
pub enum ElementKind {
    /// Force = k * relative displacement.
    Spring,
    /// Force = c * relative velocity.
    Damper,
    /// Force = b * relative acceleration.
    Inerter,
}

impl ElementKind {
    /// The keyword that declares it.
    pub fn keyword(self) -> &'static str {
        match self {
            ElementKind::Spring => "spring",
            ElementKind::Damper => "damper",
            ElementKind::Inerter => "inerter",
        }
    }

    /// What its coefficient is used as, which fixes the values it may take.
    pub fn role(self) -> crate::model::Role {
        match self {
            ElementKind::Spring => crate::model::Role::Stiffness,
            ElementKind::Damper => crate::model::Role::Damping,
            ElementKind::Inerter => crate::model::Role::Inertance,
        }
    }

    /// The dimension its coefficient must have.
    pub fn dimension(self) -> Dimension {
        match self {
            ElementKind::Spring => Dimension::STIFFNESS,
            ElementKind::Damper => Dimension::DAMPING,
            ElementKind::Inerter => Dimension::MASS,
        }
    }
}

/// `spring [NAME =] COEFF A -- B`: an element between two places (bodies, DOFs, points, roads, `ground`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Element {
    /// Spring, damper or inerter.
    pub kind: ElementKind,
    /// The element's name (defaults to its coefficient's text).
    pub name: Ident,
    /// The coefficient: a parameter or an expression of parameters and numbers.
    pub coefficient: Expr,
    /// The first (upper) end.
    pub from: Ident,
    /// The second (lower) end.
    pub to: Ident,
    /// What the element is.
    pub description: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// `actuator NAME UPPER -- LOWER`: a force input, -f on the upper end and +f on the lower (paper's convention).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Actuator {
    /// The input's name, e.g. `fd`.
    pub name: Ident,
    /// The end that receives -f.
    pub upper: Ident,
    /// The end that receives +f.
    pub lower: Ident,
    /// What the actuator is.
    pub description: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// What a named output measures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum OutputKind {
    /// Vertical displacement of a place.
    Displacement(Ident),
    /// Vertical velocity of a place.
    Velocity(Ident),
    /// Vertical acceleration of a place.
    Acceleration(Ident),
    /// Displacement of the first place minus that of the second.
    Deflection(Ident, Ident),
    /// Force of an element on its first end, or of an actuator (its input).
    Force(Ident),
}

/// `output NAME = KIND(ARGS)`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Output {
    /// The output's name.
    pub name: Ident,
    /// What it measures.
    pub kind: OutputKind,
    /// What it is.
    pub description: Option<String>,
    /// The whole declaration.
    pub span: Span,
}

/// A small arithmetic expression over numbers and parameters (lever arms, delays).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Expr {
    /// The expression's shape.
    pub node: ExprNode,
    /// Where it was written.
    pub span: Span,
}

/// The shape of an [`Expr`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum ExprNode {
    /// A decimal literal, as written.
    Number(String),
    /// A parameter reference.
    Parameter(String),
    /// Unary minus.
    Negate(Box<Expr>),
    /// A binary operation: one of `+ - * /`.
    Binary(char, Box<Expr>, Box<Expr>),
    /// An integer power `base^n`.
    Power(Box<Expr>, i32),
}

impl Expr {
    /// Every parameter the expression names, with its span.
    pub fn parameters(&self) -> Vec<Ident> {
        let mut out = Vec::new();
        self.collect(&mut out);
        out
    }

    fn collect(&self, out: &mut Vec<Ident>) {
        match &self.node {
            ExprNode::Number(_) => {}
            ExprNode::Parameter(p) => out.push(Ident::new(p.clone(), self.span)),
            ExprNode::Negate(e) => e.collect(out),
            ExprNode::Binary(_, a, b) => {
                a.collect(out);
                b.collect(out);
            }
            ExprNode::Power(a, _) => a.collect(out),
        }
    }

    /// Evaluates with parameter values looked up by name.
    pub fn evaluate(&self, value: &dyn Fn(&str) -> f64) -> f64 {
        match &self.node {
            ExprNode::Number(s) => parse_number(s).unwrap_or(f64::NAN),
            ExprNode::Parameter(p) => value(p),
            ExprNode::Negate(e) => -e.evaluate(value),
            ExprNode::Binary(op, a, b) => {
                let (a, b) = (a.evaluate(value), b.evaluate(value));
                match op {
                    '+' => a + b,
                    '-' => a - b,
                    '*' => a * b,
                    _ => a / b,
                }
            }
            ExprNode::Power(a, n) => a.evaluate(value).powi(*n),
        }
    }

    /// The expression as text, fully parenthesised where needed.
    pub fn to_text(&self) -> String {
        match &self.node {
            ExprNode::Number(s) => s.clone(),
            ExprNode::Parameter(p) => p.clone(),
            ExprNode::Negate(e) => format!("-{}", e.to_text_atom()),
            ExprNode::Binary(op, a, b) => {
                let additive = |o: char| o == '+' || o == '-';
                let lhs = match &a.node {
                    ExprNode::Binary(inner, ..) if additive(*inner) && !additive(*op) => {
                        format!("({})", a.to_text())
                    }
                    _ => a.to_text(),
                };
                format!("{lhs} {op} {}", b.to_text_atom())
            }
            ExprNode::Power(a, n) => match &a.node {
                ExprNode::Number(_) | ExprNode::Parameter(_) => format!("{}^{n}", a.to_text()),
                _ => format!("({})^{n}", a.to_text()),
            },
        }
    }

    fn to_text_atom(&self) -> String {
        match &self.node {
            ExprNode::Binary(..) => format!("({})", self.to_text()),
            _ => self.to_text(),
        }
    }

    /// The expression as compact text without spaces (`2*kt`, `ks/mr^2`), as an element's default name.
    pub fn to_compact_text(&self) -> String {
        self.to_text().replace(' ', "")
    }

    /// The single parameter the expression is, if it is one.
    pub fn as_parameter(&self) -> Option<Ident> {
        match &self.node {
            ExprNode::Parameter(p) => Some(Ident::new(p.clone(), self.span)),
            _ => None,
        }
    }
}

/// Parses a decimal literal such as `186_700`, `1.5e-3` or `.25`.
pub fn parse_number(text: &str) -> Option<f64> {
    text.replace('_', "").parse::<f64>().ok()
}
