//! The .qov parser: text to [`ModelIr`], one statement per line, collecting every error it finds.
//!
//! The grammar is written down in `docs/qov-language.md`. After an error the parser skips to the next
//! line, so one bad line costs one diagnostic and the rest of the file is still checked.

use crate::lang::diagnostic::{Diagnostic, did_you_mean};
use crate::lang::lexer::{MAX_ERRORS, Token, TokenKind, stopped, tokenize};
use crate::lang::span::Span;
use crate::model::ir::*;
use crate::model::units::{ACCEPTED_UNITS, parse_unit};

/// The statement keywords, for hints.
pub const KEYWORDS: &[&str] = &[
    "model", "param", "mass", "rigid", "point", "node", "road", "spring", "damper", "inerter",
    "actuator", "output", "role",
];

/// The roles a `role` statement may give.
pub const ROLE_KINDS: &[&str] = &["tyre", "travel", "comfort", "suspension"];

/// The units a travel limit may be written in, with their factor to metres.
const LENGTH_UNITS: &[(&str, f64)] = &[("m", 1.0), ("cm", 0.01), ("mm", 0.001)];

/// The output kinds, for hints.
pub const OUTPUT_KINDS: &[&str] = &[
    "displacement",
    "velocity",
    "acceleration",
    "deflection",
    "force",
];

/// The deepest nesting an expression may have: parentheses and unary minus signs, each one level.
pub const MAX_EXPRESSION_DEPTH: usize = 256;

/// The largest exponent (in absolute value) a power `x^n` may have.
pub const MAX_EXPONENT: i32 = 16;

/// The most numbers and parameter names one expression may hold.
pub const MAX_EXPRESSION_OPERANDS: usize = 1024;

/// Parses a model text into IR; returns the IR built from the good lines and every error found.
pub fn parse(text: &str) -> (ModelIr, Vec<Diagnostic>) {
    let (tokens, mut errors) = tokenize(text);
    let mut p = Parser {
        tokens,
        pos: 0,
        ir: ModelIr::default(),
        errors: Vec::new(),
        depth: 0,
        operands: 0,
    };
    if errors.len() < MAX_ERRORS {
        p.statements(errors.len());
    }
    errors.append(&mut p.errors);
    (p.ir, errors)
}

struct Parser {
    tokens: Vec<Token>,
    pos: usize,
    ir: ModelIr,
    errors: Vec<Diagnostic>,
    /// The nesting depth inside the expression being parsed.
    depth: usize,
    /// The operands read so far in the expression being parsed.
    operands: usize,
}

type PResult<T> = Result<T, Diagnostic>;

impl Parser {
    fn peek(&self) -> &Token {
        &self.tokens[self.pos.min(self.tokens.len() - 1)]
    }

    fn bump(&mut self) -> Token {
        let t = self.peek().clone();
        if self.pos < self.tokens.len() - 1 {
            self.pos += 1;
        }
        t
    }

    fn at_line_end(&self) -> bool {
        matches!(self.peek().kind, TokenKind::Newline | TokenKind::Eof)
    }

    fn unexpected(&self, expected: &str) -> Diagnostic {
        let t = self.peek();
        Diagnostic::new(
            t.span,
            format!("expected {expected}, found {}", t.kind.describe()),
        )
        .with_label(format!("expected {expected}"))
    }

    fn skip_line(&mut self) {
        while !self.at_line_end() {
            self.bump();
        }
    }

    /// Every statement, until the end or until `earlier` plus the parser's errors reach [`MAX_ERRORS`].
    fn statements(&mut self, earlier: usize) {
        loop {
            if earlier + self.errors.len() >= MAX_ERRORS {
                while self.peek().kind == TokenKind::Newline {
                    self.bump();
                }
                if self.peek().kind != TokenKind::Eof {
                    let at = self.peek().span.start;
                    self.errors.push(stopped(at));
                }
                break;
            }
            match self.peek().kind.clone() {
                TokenKind::Eof => break,
                TokenKind::Newline => {
                    self.bump();
                }
                TokenKind::Ident(word) => {
                    let start = self.bump().span;
                    if let Err(e) = self.statement(&word, start) {
                        self.errors.push(e);
                        self.skip_line();
                    } else if !self.at_line_end() {
                        let e = self.unexpected("the end of the line");
                        self.errors
                            .push(e.with_hint("write one statement per line"));
                        self.skip_line();
                    }
                }
                _ => {
                    let e = self.unexpected("a statement keyword");
                    self.errors.push(e.with_hint(format!(
                        "statements start with one of: {}",
                        KEYWORDS.join(", ")
                    )));
                    self.skip_line();
                }
            }
        }
    }

    fn statement(&mut self, word: &str, start: Span) -> PResult<()> {
        match word {
            "model" => self.model(start),
            "param" => self.param(start),
            "mass" => self.body(start, false),
            "rigid" => self.body(start, true),
            "point" => self.point(start),
            "node" => self.node(start),
            "road" => self.road(start),
            "spring" => self.element(start, ElementKind::Spring),
            "damper" => self.element(start, ElementKind::Damper),
            "inerter" => self.element(start, ElementKind::Inerter),
            "actuator" => self.actuator(start),
            "output" => self.output(start),
            "role" => self.role(start),
            other => Err(
                Diagnostic::new(start, format!("unknown statement `{other}`"))
                    .with_label("expected a statement keyword")
                    .with_hint(
                        did_you_mean(other, KEYWORDS.iter().copied()).unwrap_or_else(|| {
                            format!("statements start with one of: {}", KEYWORDS.join(", "))
                        }),
                    ),
            ),
        }
    }

    fn ident(&mut self, what: &str) -> PResult<Ident> {
        match self.peek().kind.clone() {
            TokenKind::Ident(name) => {
                let t = self.bump();
                Ok(Ident::new(name, t.span))
            }
            _ => Err(self.unexpected(what)),
        }
    }

    fn punct(&mut self, c: char) -> PResult<Span> {
        if self.peek().kind == TokenKind::Punct(c) {
            Ok(self.bump().span)
        } else {
            Err(self.unexpected(&format!("`{c}`")))
        }
    }

    fn link(&mut self) -> PResult<()> {
        if self.peek().kind == TokenKind::Link {
            self.bump();
            Ok(())
        } else {
            Err(self
                .unexpected("`--` between the two ends")
                .with_hint("write the ends as `upper -- lower`"))
        }
    }

    /// An optional trailing description string.
    fn description(&mut self) -> Option<String> {
        if let TokenKind::Str(s) = self.peek().kind.clone() {
            self.bump();
            Some(s)
        } else {
            None
        }
    }

    fn span_from(&self, start: Span) -> Span {
        let prev = self.tokens[self.pos.saturating_sub(1)].span;
        start.join(prev)
    }

    fn model(&mut self, _start: Span) -> PResult<()> {
        let name = self.ident("the model's name")?;
        let description = self.description();
        if let Some(prev) = &self.ir.name {
            return Err(
                Diagnostic::new(name.span, "a second `model` line").with_hint(format!(
                    "the model is already named `{}`; keep one `model` line",
                    prev.name
                )),
            );
        }
        self.ir.name = Some(name);
        self.ir.description = description;
        Ok(())
    }

    fn param(&mut self, start: Span) -> PResult<()> {
        let name = self.ident("the parameter's name")?;
        self.punct('=')
            .map_err(|e| e.with_hint("write `param NAME = VALUE UNIT \"description\"`"))?;
        if self.is_derived_value() {
            return self.derived(start, name);
        }
        let negative = if self.peek().kind == TokenKind::Punct('-') {
            Some(self.bump().span)
        } else {
            None
        };
        let (text, mut value_span) = match self.peek().kind.clone() {
            TokenKind::Number(s) => (s, self.bump().span),
            _ => {
                return Err(self.unexpected("a number").with_hint(
                    "values are finite decimal numbers such as 186700, 6.184 or 1.5e-3",
                ));
            }
        };
        let mut value = parse_number(&text).ok_or_else(|| {
            Diagnostic::new(value_span, format!("`{text}` is not a valid number"))
                .with_hint("write a decimal number such as 186700, 6.184 or 1.5e-3")
        })?;
        if let Some(neg) = negative {
            value = -value;
            value_span = neg.join(value_span);
        }
        if !value.is_finite() {
            return Err(Diagnostic::new(
                value_span,
                format!("`{text}` is too large to be a finite number"),
            ));
        }
        let (unit, unit_text, unit_span) = self.unit()?;
        let description = self.description();
        let span = self.span_from(start);
        self.ir.parameters.push(Parameter {
            name,
            value,
            value_span,
            unit,
            unit_text,
            unit_span,
            description,
            span,
        });
        Ok(())
    }

    /// Whether the value after `param NAME =` is an expression rather than a plain, signed number.
    fn is_derived_value(&self) -> bool {
        let mut i = self.pos;
        if self.tokens[i].kind == TokenKind::Punct('-') {
            i += 1;
        }
        match &self.tokens[i.min(self.tokens.len() - 1)].kind {
            TokenKind::Number(_) => matches!(
                self.tokens.get(i + 1).map(|t| &t.kind),
                Some(TokenKind::Punct('+' | '-' | '*' | '/' | '^'))
            ),
            TokenKind::Ident(_) | TokenKind::Punct('(') => true,
            _ => false,
        }
    }

    /// The rest of `param NAME = EXPR UNIT "description"`, after the `=`.
    fn derived(&mut self, start: Span, name: Ident) -> PResult<()> {
        let expr = self.expression()?;
        let (unit, unit_text, unit_span) = self.unit()?;
        let description = self.description();
        let span = self.span_from(start);
        self.ir.derived.push(DerivedParameter {
            name,
            expr,
            unit,
            unit_text,
            unit_span,
            description,
            span,
        });
        Ok(())
    }

    /// A unit: the raw text up to the description, comment or end of the line.
    fn unit(&mut self) -> PResult<(crate::model::units::Dimension, String, Span)> {
        let unit_start = self.pos;
        while !self.at_line_end() && !matches!(self.peek().kind, TokenKind::Str(_)) {
            self.bump();
        }
        if self.pos == unit_start {
            return Err(self.unexpected("a unit").with_hint(format!(
                "give the unit after the value; one of {ACCEPTED_UNITS}"
            )));
        }
        let unit_span = self.tokens[unit_start]
            .span
            .join(self.tokens[self.pos - 1].span);
        let unit_text = self.unit_text(unit_start, self.pos);
        let unit = parse_unit(&unit_text).map_err(|why| {
            Diagnostic::new(unit_span, format!("unknown unit `{unit_text}`: {why}"))
                .with_label("expected a unit")
                .with_hint(format!("units are {ACCEPTED_UNITS}"))
        })?;
        Ok((unit, unit_text, unit_span))
    }

    /// Rebuilds a unit's text from its tokens, keeping spaces only where the source had them.
    fn unit_text(&self, from: usize, to: usize) -> String {
        let mut s = String::new();
        for i in from..to {
            if i > from && self.tokens[i].span.start > self.tokens[i - 1].span.end {
                s.push(' ');
            }
            match &self.tokens[i].kind {
                TokenKind::Ident(t) | TokenKind::Number(t) => s.push_str(t),
                TokenKind::Punct(c) => s.push(*c),
                TokenKind::Link => s.push_str("--"),
                other => s.push_str(&other.describe()),
            }
        }
        s
    }

    /// `key = value` pairs until a description string or the end of the line.
    fn attributes(
        &mut self,
        allowed: &[&str],
        expressions: &[&str],
    ) -> PResult<Vec<(Ident, Attr)>> {
        let mut out: Vec<(Ident, Attr)> = Vec::new();
        while !self.at_line_end() && !matches!(self.peek().kind, TokenKind::Str(_)) {
            let key = self.ident(&format!("an attribute ({})", allowed.join(", ")))?;
            if !allowed.contains(&key.name.as_str()) {
                return Err(
                    Diagnostic::new(key.span, format!("unknown attribute `{}`", key.name))
                        .with_label("not an attribute of this statement")
                        .with_hint(
                            did_you_mean(&key.name, allowed.iter().copied()).unwrap_or_else(|| {
                                format!("the attributes here are: {}", allowed.join(", "))
                            }),
                        ),
                );
            }
            if let Some((first, _)) = out.iter().find(|(k, _)| k.name == key.name) {
                return Err(Diagnostic::new(
                    key.span,
                    format!("attribute `{}` given twice", key.name),
                )
                .with_note(first.span, "first given")
                .with_hint("keep one of the two"));
            }
            self.punct('=')
                .map_err(|e| e.with_hint(format!("write `{} = ...`", key.name)))?;
            let value = if expressions.contains(&key.name.as_str()) {
                Attr::Expr(self.expression()?)
            } else {
                Attr::Name(self.ident("a name")?)
            };
            out.push((key, value));
        }
        Ok(out)
    }

    fn body(&mut self, start: Span, rigid: bool) -> PResult<()> {
        let name = self.ident("the body's name")?;
        let allowed: &[&str] = if rigid {
            &[
                "heave",
                "mass",
                "pitch",
                "pitch_inertia",
                "roll",
                "roll_inertia",
            ]
        } else {
            &["dof", "mass"]
        };
        let attrs = self.attributes(allowed, &[])?;
        let description = self.description();
        let span = self.span_from(start);
        let get = |k: &str| {
            attrs
                .iter()
                .find(|(key, _)| key.name == k)
                .map(|(_, v)| match v {
                    Attr::Name(i) => i.clone(),
                    Attr::Expr(e) => Ident::new(e.to_text(), e.span),
                })
        };
        let missing = |k: &str, example: &str| {
            Diagnostic::new(name.span, format!("body `{}` has no `{k}`", name.name))
                .with_label(format!("missing `{k} = ...`"))
                .with_hint(format!("add `{k} = {example}`"))
        };
        let heave_key = if rigid { "heave" } else { "dof" };
        let heave = get(heave_key).ok_or_else(|| missing(heave_key, "z1"))?;
        let mass = get("mass").ok_or_else(|| missing("mass", "m1"))?;
        let kind = if rigid {
            let rotation = |dof: &str, inertia: &str| -> PResult<Option<Rotation>> {
                match (get(dof), get(inertia)) {
                    (None, None) => Ok(None),
                    (Some(dof), Some(inertia)) => Ok(Some(Rotation { dof, inertia })),
                    (Some(d), None) => Err(Diagnostic::new(
                        d.span,
                        format!("`{dof}` without `{inertia}`"),
                    )
                    .with_hint(format!("add `{inertia} = NAME`, a parameter in kg*m^2"))),
                    (None, Some(i)) => Err(Diagnostic::new(
                        i.span,
                        format!("`{inertia}` without `{dof}`"),
                    )
                    .with_hint(format!("add `{dof} = NAME` to name the rotational DOF"))),
                }
            };
            BodyKind::Rigid {
                pitch: rotation("pitch", "pitch_inertia")?,
                roll: rotation("roll", "roll_inertia")?,
            }
        } else {
            BodyKind::PointMass
        };
        self.ir.bodies.push(Body {
            name,
            heave,
            mass,
            kind,
            description,
            span,
        });
        Ok(())
    }

    fn point(&mut self, start: Span) -> PResult<()> {
        let name = self.ident("the point's name")?;
        match self.peek().kind.clone() {
            TokenKind::Ident(w) if w == "on" => {
                self.bump();
            }
            _ => {
                return Err(self
                    .unexpected("`on`")
                    .with_hint("write `point NAME on BODY x = ... y = ...`"));
            }
        }
        let body = self.ident("the body the point is on")?;
        let attrs = self.attributes(&["x", "y"], &["x", "y"])?;
        let description = self.description();
        let span = self.span_from(start);
        let get = |k: &str| {
            attrs
                .iter()
                .find(|(key, _)| key.name == k)
                .and_then(|(_, v)| match v {
                    Attr::Expr(e) => Some(e.clone()),
                    Attr::Name(_) => None,
                })
        };
        self.ir.points.push(Point {
            name,
            body,
            x: get("x"),
            y: get("y"),
            description,
            span,
        });
        Ok(())
    }

    fn node(&mut self, start: Span) -> PResult<()> {
        let name = self.ident("the node's name")?;
        if let TokenKind::Ident(word) = self.peek().kind.clone() {
            let at = self.peek().span;
            let mut e = Diagnostic::new(at, format!("a node takes no `{word}`"));
            e = if word == "mass" || word == "dof" {
                e.with_label("a node has no mass and no DOF of its own")
                    .with_hint(format!(
                        "write `node {}` alone; for a point with mass declare a body: `mass {} dof = z mass = m`",
                        name.name, name.name
                    ))
            } else {
                e.with_label("expected a description or the end of the line")
                    .with_hint(format!("write `node {} \"description\"`", name.name))
            };
            return Err(e);
        }
        let description = self.description();
        let span = self.span_from(start);
        self.ir.nodes.push(Node {
            name,
            description,
            span,
        });
        Ok(())
    }

    fn road(&mut self, start: Span) -> PResult<()> {
        let name = self.ident("the road channel's name")?;
        let attrs = self.attributes(&["delay", "track"], &["delay"])?;
        let description = self.description();
        let span = self.span_from(start);
        let mut delay = None;
        let mut track = None;
        for (_, value) in attrs {
            match value {
                Attr::Expr(e) => delay = Some(e),
                Attr::Name(n) => track = Some(n),
            }
        }
        self.ir.roads.push(Road {
            name,
            delay,
            track,
            description,
            span,
        });
        Ok(())
    }

    fn element(&mut self, start: Span, kind: ElementKind) -> PResult<()> {
        let named = matches!(self.peek().kind, TokenKind::Ident(_))
            && self.tokens.get(self.pos + 1).map(|t| &t.kind) == Some(&TokenKind::Punct('='));
        let explicit = if named {
            let name = self.ident("the element's name")?;
            self.bump();
            Some(name)
        } else {
            None
        };
        if !matches!(
            self.peek().kind,
            TokenKind::Ident(_) | TokenKind::Number(_) | TokenKind::Punct('(' | '-')
        ) {
            return Err(self.unexpected(&format!(
                "the {}'s coefficient (a parameter or an expression)",
                kind.keyword()
            )));
        }
        let coefficient = self.expression()?;
        let name =
            explicit.unwrap_or_else(|| Ident::new(coefficient.to_compact_text(), coefficient.span));
        let from = self.ident("the first end (a body, point, road or `ground`)")?;
        self.link()?;
        let to = self.ident("the second end (a body, point, road or `ground`)")?;
        let description = self.description();
        let span = self.span_from(start);
        self.ir.elements.push(Element {
            kind,
            name,
            coefficient,
            from,
            to,
            description,
            span,
        });
        Ok(())
    }

    fn actuator(&mut self, start: Span) -> PResult<()> {
        let name = self.ident("the actuator's name")?;
        let upper = self.ident("the upper end (receives -f)")?;
        self.link()?;
        let lower = self.ident("the lower end (receives +f)")?;
        let description = self.description();
        let span = self.span_from(start);
        self.ir.actuators.push(Actuator {
            name,
            upper,
            lower,
            description,
            span,
        });
        Ok(())
    }

    fn role(&mut self, start: Span) -> PResult<()> {
        let kind = self.ident(&format!("a role ({})", ROLE_KINDS.join(", ")))?;
        if !ROLE_KINDS.contains(&kind.name.as_str()) {
            return Err(
                Diagnostic::new(kind.span, format!("unknown role `{}`", kind.name))
                    .with_label("not a role")
                    .with_hint(
                        did_you_mean(&kind.name, ROLE_KINDS.iter().copied())
                            .unwrap_or_else(|| format!("the roles are: {}", ROLE_KINDS.join(", "))),
                    ),
            );
        }
        let target = self.ident(match kind.name.as_str() {
            "tyre" => "the tyre's spring",
            "travel" => "the actuator or deflection output whose travel is limited",
            "comfort" => "the body or DOF where comfort is evaluated",
            _ => "the suspension's actuator",
        })?;
        let mut limit = None;
        if let TokenKind::Ident(word) = self.peek().kind.clone() {
            if word != "limit" {
                return Err(self
                    .unexpected("`limit = VALUE UNIT`, a description or the end of the line")
                    .with_hint("a role takes one name, and a travel role its limit: `role travel fd limit = 25 mm`"));
            }
            let key = self.bump().span;
            self.punct('=')
                .map_err(|e| e.with_hint("write `limit = 25 mm`"))?;
            let (text, value_span) = match self.peek().kind.clone() {
                TokenKind::Number(s) => (s, self.bump().span),
                _ => {
                    return Err(self
                        .unexpected("a length such as 25 mm")
                        .with_hint("a limit is a positive number and a unit: m, cm or mm"));
                }
            };
            let unit = self.ident("the limit's unit (m, cm or mm)")?;
            let Some(&(_, factor)) = LENGTH_UNITS.iter().find(|(u, _)| *u == unit.name) else {
                return Err(Diagnostic::new(
                    unit.span,
                    format!("`{}` is not a unit of length", unit.name),
                )
                .with_label("expected m, cm or mm")
                .with_hint("write the limit in m, cm or mm: `limit = 25 mm`"));
            };
            let value = parse_number(&text).unwrap_or(f64::NAN) * factor;
            if !(value.is_finite() && value > 0.0) {
                return Err(Diagnostic::new(
                    value_span,
                    format!("a travel limit must be a positive, finite length; found `{text}`"),
                ));
            }
            limit = Some((value, key.join(unit.span)));
        }
        let description = self.description();
        let span = self.span_from(start);
        self.ir.roles.push(RoleDecl {
            kind,
            target,
            limit,
            description,
            span,
        });
        Ok(())
    }

    fn output(&mut self, start: Span) -> PResult<()> {
        let name = self.ident("the output's name")?;
        self.punct('=')
            .map_err(|e| e.with_hint("write `output NAME = KIND(...)`"))?;
        let kind_name = self.ident(&format!("an output kind ({})", OUTPUT_KINDS.join(", ")))?;
        self.punct('(')?;
        let a = self.ident("a name")?;
        let b = if self.peek().kind == TokenKind::Punct(',') {
            self.bump();
            Some(self.ident("a name")?)
        } else {
            None
        };
        let close = self.punct(')')?;
        let args_span = a.span.join(close);
        let one = |b: Option<Ident>, k: &str| -> PResult<Ident> {
            match b {
                None => Ok(a.clone()),
                Some(b) => Err(Diagnostic::new(b.span, format!("`{k}` takes one argument"))
                    .with_hint(format!("write `{k}({})`", a.name))),
            }
        };
        let kind = match kind_name.name.as_str() {
            "displacement" => OutputKind::Displacement(one(b, "displacement")?),
            "velocity" => OutputKind::Velocity(one(b, "velocity")?),
            "acceleration" => OutputKind::Acceleration(one(b, "acceleration")?),
            "force" => OutputKind::Force(one(b, "force")?),
            "deflection" => match b {
                Some(b) => OutputKind::Deflection(a, b),
                None => {
                    return Err(Diagnostic::new(args_span, "`deflection` takes two places")
                        .with_hint(format!(
                            "write `deflection({}, OTHER)`: the first minus the second",
                            a.name
                        )));
                }
            },
            other => {
                return Err(Diagnostic::new(
                    kind_name.span,
                    format!("unknown output kind `{other}`"),
                )
                .with_label("expected an output kind")
                .with_hint(
                    did_you_mean(other, OUTPUT_KINDS.iter().copied())
                        .unwrap_or_else(|| format!("the kinds are: {}", OUTPUT_KINDS.join(", "))),
                ));
            }
        };
        let description = self.description();
        let span = self.span_from(start);
        self.ir.outputs.push(Output {
            name,
            kind,
            description,
            span,
        });
        Ok(())
    }

    /// One whole expression (a lever arm, a delay, a coefficient or a derived parameter's value), within the depth and size limits.
    fn expression(&mut self) -> PResult<Expr> {
        self.depth = 0;
        self.operands = 0;
        self.expr()
    }

    // expr := term (('+'|'-') term)* ; term := unary (('*'|'/') unary)* ; unary := '-' unary | power ;
    // power := atom ('^' ['-'] INTEGER)* ; atom := NUMBER | NAME | '(' expr ')'. Read by operator precedence with explicit stacks, so the
    // parser itself never recurses; parentheses and unary minus count towards MAX_EXPRESSION_DEPTH and the
    // numbers and names towards MAX_EXPRESSION_OPERANDS, which bound the depth of every later pass.
    fn expr(&mut self) -> PResult<Expr> {
        let mut operands: Vec<Expr> = Vec::new();
        let mut ops: Vec<Pending> = Vec::new();
        loop {
            // An operand: minus signs and open parentheses first, then a number or a name.
            loop {
                match self.peek().kind.clone() {
                    TokenKind::Punct('-') => {
                        let at = self.bump().span;
                        self.enter(at)?;
                        ops.push(Pending::Negate(at));
                    }
                    TokenKind::Punct('(') => {
                        let at = self.bump().span;
                        self.enter(at)?;
                        ops.push(Pending::Open(at));
                    }
                    _ => break,
                }
            }
            operands.push(self.atom()?);
            // An operator, a closing parenthesis, or the end of the expression.
            loop {
                match self.peek().kind {
                    TokenKind::Punct(op @ ('+' | '-' | '*' | '/')) => {
                        self.bump();
                        let level = precedence(op);
                        while let Some(top) = ops.last() {
                            match top {
                                Pending::Negate(_) => {}
                                Pending::Binary(o) if precedence(*o) >= level => {}
                                _ => break,
                            }
                            reduce(&mut operands, ops.pop());
                        }
                        ops.push(Pending::Binary(op));
                        break;
                    }
                    TokenKind::Punct('^') => {
                        let at = self.bump().span;
                        let n = self.exponent(at)?;
                        if let Some(base) = operands.pop() {
                            let span = base.span.join(n.1);
                            operands.push(Expr {
                                node: ExprNode::Power(Box::new(base), n.0),
                                span,
                            });
                        }
                    }
                    TokenKind::Punct(')') if ops.iter().any(|o| matches!(o, Pending::Open(_))) => {
                        let close = self.bump().span;
                        let open = loop {
                            match ops.pop() {
                                Some(Pending::Open(at)) => break at,
                                None => break close,
                                other => reduce(&mut operands, other),
                            }
                        };
                        self.depth -= 1;
                        if let Some(inner) = operands.last_mut() {
                            inner.span = open.join(close);
                        }
                    }
                    _ => {
                        if ops.iter().any(|o| matches!(o, Pending::Open(_))) {
                            return Err(self.unexpected("`)`"));
                        }
                        while !ops.is_empty() {
                            reduce(&mut operands, ops.pop());
                        }
                        return operands
                            .pop()
                            .ok_or_else(|| self.unexpected("a number, a parameter or `(`"));
                    }
                }
            }
        }
    }

    /// The integer exponent after a `^` at `at`, with its span: an optional `-` and a whole number.
    fn exponent(&mut self, at: Span) -> PResult<(i32, Span)> {
        let minus = if self.peek().kind == TokenKind::Punct('-') {
            Some(self.bump().span)
        } else {
            None
        };
        let hint = format!(
            "write a whole number from -{MAX_EXPONENT} to {MAX_EXPONENT} after `^`, e.g. `mr^2` or `mr^-2`; powers are kept exact, so they are integers"
        );
        let TokenKind::Number(text) = self.peek().kind.clone() else {
            return Err(self.unexpected("an integer exponent").with_hint(hint));
        };
        let span = self.bump().span;
        // An exponent counts as an operand, which bounds how long a chain of powers can grow.
        self.operand(span)?;
        let whole = minus.map_or(span, |m| m.join(span));
        let value =
            parse_number(&text).filter(|v| v.fract() == 0.0 && v.abs() <= MAX_EXPONENT as f64);
        match value {
            Some(v) => Ok((
                if minus.is_some() {
                    -(v as i32)
                } else {
                    v as i32
                },
                whole,
            )),
            None => Err(Diagnostic::new(
                at.join(whole),
                format!("`{text}` is not an allowed exponent"),
            )
            .with_label("expected a whole number")
            .with_hint(hint)),
        }
    }

    /// Enters one level of nesting at `at`, or refuses past [`MAX_EXPRESSION_DEPTH`].
    fn enter(&mut self, at: Span) -> PResult<()> {
        self.depth += 1;
        if self.depth > MAX_EXPRESSION_DEPTH {
            return Err(Diagnostic::new(
                at,
                format!(
                    "expression nested too deeply: more than {MAX_EXPRESSION_DEPTH} levels of parentheses and minus signs"
                ),
            )
            .with_label("the limit is reached here")
            .with_hint("simplify the expression: remove redundant parentheses and double minus signs"));
        }
        Ok(())
    }

    /// Counts one number or parameter at `at`, or refuses past [`MAX_EXPRESSION_OPERANDS`].
    fn operand(&mut self, at: Span) -> PResult<()> {
        self.operands += 1;
        if self.operands > MAX_EXPRESSION_OPERANDS {
            return Err(Diagnostic::new(
                at,
                format!(
                    "expression too long: more than {MAX_EXPRESSION_OPERANDS} numbers and parameters"
                ),
            )
            .with_label("the limit is reached here")
            .with_hint("shorten the expression: combine its numbers into one, or declare a parameter for part of it"));
        }
        Ok(())
    }

    fn atom(&mut self) -> PResult<Expr> {
        match self.peek().kind.clone() {
            TokenKind::Number(s) => {
                let span = self.bump().span;
                self.operand(span)?;
                if parse_number(&s).is_none_or(|v| !v.is_finite()) {
                    return Err(Diagnostic::new(
                        span,
                        format!("`{s}` is not a valid number"),
                    ));
                }
                Ok(Expr {
                    node: ExprNode::Number(s),
                    span,
                })
            }
            TokenKind::Ident(s) => {
                let span = self.bump().span;
                self.operand(span)?;
                Ok(Expr {
                    node: ExprNode::Parameter(s),
                    span,
                })
            }
            _ => Err(self.unexpected("a number, a parameter or `(`")),
        }
    }
}

/// An operator waiting for its operands while an expression is read.
enum Pending {
    /// A unary minus at its place.
    Negate(Span),
    /// A binary operator.
    Binary(char),
    /// An open parenthesis at its place.
    Open(Span),
}

/// The binding strength of a binary operator.
fn precedence(op: char) -> u8 {
    if matches!(op, '*' | '/') { 2 } else { 1 }
}

/// Applies one pending operator to the operands on top of the stack.
fn reduce(operands: &mut Vec<Expr>, op: Option<Pending>) {
    match op {
        Some(Pending::Negate(at)) => {
            if let Some(inner) = operands.pop() {
                let span = at.join(inner.span);
                operands.push(Expr {
                    node: ExprNode::Negate(Box::new(inner)),
                    span,
                });
            }
        }
        Some(Pending::Binary(op)) => {
            if operands.len() >= 2
                && let (Some(rhs), Some(lhs)) = (operands.pop(), operands.pop())
            {
                let span = lhs.span.join(rhs.span);
                operands.push(Expr {
                    node: ExprNode::Binary(op, Box::new(lhs), Box::new(rhs)),
                    span,
                });
            }
        }
        Some(Pending::Open(_)) | None => {}
    }
}

enum Attr {
    Name(Ident),
    Expr(Expr),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_statement() {
        let text = r#"
model demo "a demo"
param m = 10 kg "mass"   # comment
param k = 1e4 N/m
param c = 100 N*s/m
param a = -1.2 m
param I = 20 kg*m^2
param tw = 3 m
mass wheel dof = zu mass = m "wheel"
rigid body heave = zb mass = m pitch = th pitch_inertia = I "the body"
point front on body x = a/2 + 0.1
road zr delay = tw / 2 "road"
spring k wheel -- zr
damper susp = c body -- wheel
inerter k front -- ground
actuator fd body -- wheel
output d = deflection(body, wheel)
output f = force(k)
"#;
        let (ir, errors) = parse(text);
        assert!(errors.is_empty(), "{errors:?}");
        assert_eq!(ir.name.as_ref().map(|n| n.name.as_str()), Some("demo"));
        assert_eq!(ir.parameters.len(), 6);
        assert_eq!(ir.parameters[3].value, -1.2);
        assert_eq!(ir.parameters[2].unit_text, "N*s/m");
        assert_eq!(ir.parameters[0].description.as_deref(), Some("mass"));
        assert_eq!(ir.bodies.len(), 2);
        assert!(matches!(
            ir.bodies[1].kind,
            BodyKind::Rigid {
                pitch: Some(_),
                roll: None
            }
        ));
        assert_eq!(
            ir.points[0].x.as_ref().map(Expr::to_text).as_deref(),
            Some("a / 2 + 0.1")
        );
        assert_eq!(ir.elements[1].name.name, "susp");
        assert_eq!(ir.elements[1].coefficient.to_text(), "c");
        assert_eq!(ir.outputs.len(), 2);
        assert_eq!(ir.roads[0].delay.as_ref().unwrap().evaluate(&|_| 3.0), 1.5);
    }

    #[test]
    fn reports_every_bad_line() {
        let (_, errors) =
            parse("param = 1 kg\nsprung k a -- b\nparam m = 1 furlong\nmass x dof = z\n");
        assert_eq!(errors.len(), 4, "{errors:#?}");
        assert!(errors[1].hint.as_deref().unwrap().contains("spring"));
    }

    fn point_x(x: &str) -> Result<Expr, Vec<Diagnostic>> {
        let (ir, errors) = parse(&format!("point p on b x = {x}\n"));
        if errors.is_empty() {
            Ok(ir.points[0].x.clone().expect("an x"))
        } else {
            Err(errors)
        }
    }

    #[test]
    fn precedence_and_spans_of_expressions() {
        let cases = [
            ("-a*b", "-a * b", -6.0),
            ("a - -b", "a - -b", 5.0),
            ("-(a+b)*c", "-(a + b) * c", -20.0),
            ("a*(b+c)/2-a", "a * (b + c) / 2 - a", 6.0),
            ("a-b-c", "a - b - c", -3.0),
            ("a/b/c", "a / b / c", 0.375),
            ("((a))", "a", 3.0),
            ("a+b*c-a/b", "a + (b * c) - (a / b)", 9.5),
            ("-a^2", "-a^2", -9.0),
            ("b*a^-2", "b * a^-2", 2.0 / 9.0),
            ("(a+b)^2/c", "(a + b)^2 / c", 6.25),
            ("c/b^2^2", "c / (b^2)^2", 0.25),
            ("(a+b)*c", "(a + b) * c", 20.0),
            ("(a-b)/c", "(a - b) / c", 0.25),
        ];
        let value = |n: &str| match n {
            "a" => 3.0,
            "b" => 2.0,
            _ => 4.0,
        };
        for (text, printed, v) in cases {
            let e = point_x(text).unwrap_or_else(|e| panic!("{text}: {e:?}"));
            assert_eq!(e.to_text(), printed, "{text}");
            assert_eq!(e.evaluate(&value), v, "{text}");
            // The span covers the whole expression, after `x = ` (byte 17) to the end of the line.
            assert_eq!(e.span, Span::new(17, 17 + text.len()), "{text}");
        }
    }

    #[test]
    fn derived_parameters_and_coefficient_expressions() {
        let text = "param a = -1.2 m\nparam r = 2 1/s\nparam k2 = 2*kt N/m \"twin\"\n\
                    param ks = -(ku/mr^2) N/m\nparam c = (c0) N*s/m\nparam n = 3 * 2 1\n\
                    spring 2*kt wheel -- zr\nspring ks = ku/mr^2 body -- wheel\ndamper c0 + c1 body -- wheel\n";
        let (ir, errors) = parse(text);
        assert!(errors.is_empty(), "{errors:?}");
        let plain: Vec<(&str, f64)> = ir
            .parameters
            .iter()
            .map(|p| (p.name.name.as_str(), p.value))
            .collect();
        assert_eq!(plain, [("a", -1.2), ("r", 2.0)]);
        let derived: Vec<(&str, String, &str)> = ir
            .derived
            .iter()
            .map(|d| (d.name.name.as_str(), d.expr.to_text(), d.unit_text.as_str()))
            .collect();
        assert_eq!(
            derived,
            [
                ("k2", "2 * kt".to_string(), "N/m"),
                ("ks", "-(ku / mr^2)".to_string(), "N/m"),
                ("c", "c0".to_string(), "N*s/m"),
                ("n", "3 * 2".to_string(), "1"),
            ]
        );
        assert_eq!(ir.derived[0].description.as_deref(), Some("twin"));
        let elements: Vec<(&str, String)> = ir
            .elements
            .iter()
            .map(|e| (e.name.name.as_str(), e.coefficient.to_text()))
            .collect();
        assert_eq!(
            elements,
            [
                ("2*kt", "2 * kt".to_string()),
                ("ks", "ku / mr^2".to_string()),
                ("c0+c1", "c0 + c1".to_string()),
            ]
        );
    }

    #[test]
    fn exponents_are_whole_numbers_within_the_limit() {
        for (x, bad) in [("a^0.5", "`0.5`"), ("a^17", "`17`"), ("a^b", "found `b`")] {
            let e = point_x(x).unwrap_err();
            assert!(e[0].message.contains(bad), "{x}: {e:?}");
        }
        assert!(point_x("a^16").is_ok());
        assert!(point_x("a^-16").is_ok());
    }

    #[test]
    fn unbalanced_parentheses_are_errors() {
        let e = point_x("(a+b").unwrap_err();
        assert_eq!(e[0].message, "expected `)`, found end of line");
        let e = point_x("a+)").unwrap_err();
        assert!(
            e[0].message
                .starts_with("expected a number, a parameter or `(`")
        );
        let e = point_x("(a))").unwrap_err();
        assert!(e[0].message.contains("found `)`"), "{e:?}");
    }

    #[test]
    fn reading_stops_after_the_most_errors() {
        // One parse error a line: the parser stops after MAX_ERRORS, at the next line.
        let text = "param = 1 kg\n".repeat(MAX_ERRORS + 10);
        let (_, errors) = parse(&text);
        assert_eq!(errors.len(), MAX_ERRORS + 1);
        let last = &errors[MAX_ERRORS];
        assert!(
            last.message
                .starts_with("too many errors: reading stopped here")
        );
        assert_eq!(last.span.start, MAX_ERRORS * "param = 1 kg\n".len());
        // Exactly MAX_ERRORS errors and nothing after them: no stop is reported.
        let text = "param = 1 kg\n".repeat(MAX_ERRORS);
        assert_eq!(parse(&text).1.len(), MAX_ERRORS);
        // Lexical errors count too: the lexer stops, and the parser adds nothing.
        let text = "$\n".repeat(MAX_ERRORS + 10);
        let (_, errors) = parse(&text);
        assert_eq!(errors.len(), MAX_ERRORS + 1);
        assert_eq!(errors[MAX_ERRORS].span.start, 2 * MAX_ERRORS);
    }

    #[test]
    fn nesting_and_length_limits() {
        let deep = format!(
            "{}a{}",
            "(".repeat(MAX_EXPRESSION_DEPTH),
            ")".repeat(MAX_EXPRESSION_DEPTH)
        );
        assert!(point_x(&deep).is_ok());
        let deeper = format!("-{deep}");
        let e = point_x(&deeper).unwrap_err();
        assert_eq!(e.len(), 1);
        assert!(e[0].message.contains("nested too deeply"));
        // The error points at the first parenthesis past the limit.
        assert_eq!(
            e[0].span,
            Span::new(17 + MAX_EXPRESSION_DEPTH, 18 + MAX_EXPRESSION_DEPTH)
        );
        let long = vec!["1"; MAX_EXPRESSION_OPERANDS].join("*");
        assert!(point_x(&long).is_ok());
        let e = point_x(&format!("{long}+a")).unwrap_err();
        assert!(e[0].message.contains("expression too long"));
        assert_eq!(e[0].span, Span::new(18 + long.len(), 19 + long.len()));
    }
}
