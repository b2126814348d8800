//! Code generation: a validated model and its symbolic system become Rust items with fixed sizes and
//! straight-line derivative code. `qov::model!`, `#[derive(Model)]` and `qov codegen` all call
//! [`generate`]; nothing else writes model code.

use proc_macro2::{Ident, Literal, Span, TokenStream};
use qov_core::assembly::{SymMatrix, SymbolicSystem};
use qov_core::model::{Model, Role};
use qov_core::symbolic::SymExpr;
use quote::{format_ident, quote};

/// What to generate and where the runtime crate lives.
#[derive(Debug, Clone)]
pub struct Options {
    /// The parameter struct's name; by default the model's name in UpperCamelCase.
    pub type_name: Option<String>,
    /// The path to `qov_core` as seen from the generated code (e.g. `::qov::core` or `::qov_core`).
    pub core_path: TokenStream,
    /// The model file's absolute path, emitted as `include_str!` so Cargo rebuilds when it changes.
    pub source_path: Option<String>,
    /// Whether to emit the parameter struct itself (false for `#[derive(Model)]`, whose struct exists).
    pub emit_struct: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            type_name: None,
            core_path: quote!(::qov::core),
            source_path: None,
            emit_struct: true,
        }
    }
}

/// Why code could not be generated.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CodegenError {
    /// A name cannot be a Rust identifier, even raw.
    #[error("`{name}` cannot be used as a Rust field name; rename the parameter")]
    BadIdentifier {
        /// The name.
        name: String,
    },
    /// The type name is not a Rust identifier.
    #[error("`{name}` is not a valid Rust type name")]
    BadTypeName {
        /// The name.
        name: String,
    },
}

/// `quarter_7dof` -> `Quarter7Dof`: capitalise each `_`/`-` separated part and each letter after a digit.
pub fn type_name(model_name: &str) -> String {
    let mut out = String::new();
    for part in model_name.split(['_', '-']).filter(|p| !p.is_empty()) {
        let mut upper = true;
        for c in part.chars() {
            if upper && c.is_alphabetic() {
                out.extend(c.to_uppercase());
                upper = false;
            } else {
                out.push(c);
                if c.is_ascii_digit() {
                    upper = true;
                } else if c.is_alphabetic() {
                    upper = false;
                }
            }
        }
    }
    if out.chars().next().is_none_or(|c| c.is_ascii_digit()) {
        out.insert_str(0, "Model");
    }
    out
}

/// A field identifier for a parameter, raw (`r#type`) when the name is a Rust keyword.
fn field(name: &str) -> Result<Ident, CodegenError> {
    if syn::parse_str::<Ident>(name).is_ok() {
        return Ok(Ident::new(name, Span::call_site()));
    }
    if matches!(name, "self" | "Self" | "super" | "crate" | "_")
        || !name.chars().all(|c| c.is_alphanumeric() || c == '_')
    {
        return Err(CodegenError::BadIdentifier {
            name: name.to_string(),
        });
    }
    Ok(Ident::new_raw(name, Span::call_site()))
}

fn f64_lit(v: f64) -> TokenStream {
    let lit = Literal::f64_unsuffixed(v.abs());
    if v.is_sign_negative() {
        quote!(-#lit)
    } else {
        quote!(#lit)
    }
}

/// The Rust expression of a symbolic entry with parameters read from `base` (e.g. `self`).
fn rust_expr(e: &SymExpr, base: &TokenStream) -> TokenStream {
    let base = base.to_string();
    let text = e.to_rust(&|s| {
        let f = field(s)
            .map(|i| i.to_string())
            .unwrap_or_else(|_| s.to_string());
        format!("{base}.{f}")
    });
    // The printer emits only numbers, `+ - * /`, parentheses and field paths, all valid Rust.
    text.parse().unwrap_or_else(|_| quote!(::core::f64::NAN))
}

fn role_tokens(role: Role, core: &TokenStream) -> TokenStream {
    let v = match role {
        Role::Mass => quote!(Mass),
        Role::Inertia => quote!(Inertia),
        Role::Stiffness => quote!(Stiffness),
        Role::Damping => quote!(Damping),
        Role::Inertance => quote!(Inertance),
        Role::Length => quote!(Length),
        Role::Delay => quote!(Delay),
        Role::Unused => quote!(Unused),
    };
    quote!(#core::model::Role::#v)
}

/// A coefficient of the straight-line code: a literal for constant entries, a field for the others.
enum Coefficient {
    One,
    MinusOne,
    Constant(f64),
    Field(Ident, TokenStream),
}

fn coefficient(prefix: &str, r: usize, c: usize, e: &SymExpr) -> Coefficient {
    if e.symbols().is_empty() {
        let v = e.evaluate(&|_| f64::NAN);
        if v == 1.0 {
            return Coefficient::One;
        }
        if v == -1.0 {
            return Coefficient::MinusOne;
        }
        return Coefficient::Constant(v);
    }
    Coefficient::Field(
        format_ident!("{}_{}_{}", prefix, r, c),
        rust_expr(e, &quote!(p)),
    )
}

/// Straight-line rows `out[r] = k * v[c] + ...` over several (matrix, vector) pairs.
struct Rows {
    fields: Vec<(Ident, TokenStream)>,
    statements: Vec<TokenStream>,
}

fn straight_line(rows: usize, out: &Ident, parts: &[(&str, &SymMatrix, TokenStream)]) -> Rows {
    let mut fields = Vec::new();
    let mut statements = Vec::new();
    for r in 0..rows {
        // (negative, magnitude) so that a sum reads `a - b`, not `a + -b`.
        let mut terms: Vec<(bool, TokenStream)> = Vec::new();
        for (prefix, m, vector) in parts {
            for c in 0..m.cols() {
                let e = m.get(r, c);
                if e.is_zero() {
                    continue;
                }
                let i = Literal::usize_unsuffixed(c);
                let term = match coefficient(prefix, r, c, e) {
                    Coefficient::One => (false, quote!(#vector[#i])),
                    Coefficient::MinusOne => (true, quote!(#vector[#i])),
                    Coefficient::Constant(v) => {
                        let k = f64_lit(v.abs());
                        (v < 0.0, quote!(#k * #vector[#i]))
                    }
                    Coefficient::Field(name, expr) => {
                        fields.push((name.clone(), expr));
                        (false, quote!(self.#name * #vector[#i]))
                    }
                };
                terms.push(term);
            }
        }
        let r = Literal::usize_unsuffixed(r);
        let rhs = balanced_sum(&terms);
        statements.push(quote!(#out[#r] = #rhs;));
    }
    Rows { fields, statements }
}

/// A sum written as a balanced tree, `(a + b) + (c - d)`, so its dependency chain is log2(n) additions
/// deep instead of n - 1 (floating-point addition is not reassociated by the compiler).
fn balanced_sum(terms: &[(bool, TokenStream)]) -> TokenStream {
    match terms {
        [] => quote!(0.0),
        [(false, t)] => quote!(#t),
        [(true, t)] => quote!(-#t),
        _ => {
            let (left, right) = terms.split_at(terms.len().div_ceil(2));
            let group = |part: &[(bool, TokenStream)]| {
                let s = balanced_sum(part);
                if part.len() > 1 { quote!((#s)) } else { s }
            };
            let l = group(left);
            // A single negative right-hand term reads `l - t`; larger halves keep their own signs.
            match right {
                [(true, t)] => quote!(#l - #t),
                _ => {
                    let r = group(right);
                    quote!(#l + #r)
                }
            }
        }
    }
}

/// A value an RK4 stage row reads.
#[derive(Debug, Clone)]
enum Value {
    /// `s[j]`, the stage's state: it arrives late, from the previous stage.
    State(usize),
    /// `base[r]`, what the stage adds to.
    Base(usize),
    /// `u[c]` or `w[c]`, known at the step's start.
    Input(TokenStream),
}

impl Value {
    fn tokens(&self) -> TokenStream {
        match self {
            Value::State(j) => {
                let j = Literal::usize_unsuffixed(*j);
                quote!(s[#j])
            }
            Value::Base(r) => {
                let r = Literal::usize_unsuffixed(*r);
                quote!(base[#r])
            }
            Value::Input(t) => t.clone(),
        }
    }
}

/// The expression of one RK4 stage row, kept as a tree so that the benches can count its operations and
/// its dependency chain from the code exactly as generated.
#[derive(Debug, Clone)]
enum Expr {
    Value(Value),
    Mul(TokenStream, Value),
    Fma(TokenStream, Value, Box<Expr>),
    Add(Box<Expr>, Box<Expr>),
}

impl Expr {
    fn tokens(&self) -> TokenStream {
        match self {
            Expr::Value(v) => v.tokens(),
            Expr::Mul(k, v) => {
                let v = v.tokens();
                quote!(#k * #v)
            }
            Expr::Fma(k, v, e) => {
                let (v, e) = (v.tokens(), e.tokens());
                quote!(fmadd(#k, #v, #e))
            }
            Expr::Add(a, b) => {
                let operand = |e: &Expr| match e {
                    Expr::Add(..) => {
                        let t = e.tokens();
                        quote!((#t))
                    }
                    _ => e.tokens(),
                };
                let (a, b) = (operand(a), operand(b));
                quote!(#a + #b)
            }
        }
    }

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

/// A node while a row's sum is built: a product not yet written, or an expression.
enum Node {
    Product(TokenStream, Value),
    Expr(Expr),
}

impl Node {
    fn expr(self) -> Expr {
        match self {
            Node::Product(k, v) => Expr::Mul(k, v),
            Node::Expr(e) => e,
        }
    }
}

/// Joins two nodes: a product meeting anything becomes a fused multiply-add onto it, two expressions an
/// addition.
fn join(a: Node, b: Node) -> Node {
    Node::Expr(match (a, b) {
        (Node::Product(k, v), Node::Product(k2, v2)) => {
            Expr::Fma(k, v, Box::new(Expr::Mul(k2, v2)))
        }
        (Node::Expr(e), Node::Product(k, v)) | (Node::Product(k, v), Node::Expr(e)) => {
            Expr::Fma(k, v, Box::new(e))
        }
        (Node::Expr(a), Node::Expr(b)) => Expr::Add(Box::new(a), Box::new(b)),
    })
}

/// A balanced tree over the nodes: about log2(n) operations deep, products fused into the first level.
fn tree(mut nodes: Vec<Node>) -> Node {
    match nodes.len() {
        0 => Node::Expr(Expr::Value(Value::Input(quote!(0.0)))),
        1 => nodes.pop().expect("one node"),
        n => {
            let right = nodes.split_off(n.div_ceil(2));
            join(tree(nodes), tree(right))
        }
    }
}

/// The rows of one RK4 stage, `out[r] = base[r] + h (A s + Bu u + Bw w)[r]`, to be computed by a system
/// whose coefficients are already multiplied by `h` (constant entries are multiplied by `h` in the row).
fn stage_rows(sys: &SymbolicSystem) -> Vec<Expr> {
    let coefficient_tokens =
        |prefix: &str, r: usize, c: usize, e: &SymExpr| match coefficient(prefix, r, c, e) {
            Coefficient::Field(name, _) => quote!(self.#name),
            Coefficient::One => quote!(h),
            Coefficient::MinusOne => quote!(-h),
            Coefficient::Constant(v) => {
                let k = f64_lit(v);
                quote!((#k * h))
            }
        };
    let mut rows = Vec::new();
    for r in 0..sys.states.len() {
        // The inputs do not depend on the stage: they go first, onto the base.
        let mut base = Expr::Value(Value::Base(r));
        for (prefix, m, vector) in [("bu", &sys.bu, quote!(u)), ("bw", &sys.bw, quote!(w))] {
            for c in 0..m.cols() {
                let e = m.get(r, c);
                if !e.is_zero() {
                    let i = Literal::usize_unsuffixed(c);
                    let v = Value::Input(quote!(#vector[#i]));
                    base = Expr::Fma(coefficient_tokens(prefix, r, c, e), v, Box::new(base));
                }
            }
        }
        let products = (0..sys.a.cols())
            .filter(|&c| !sys.a.get(r, c).is_zero())
            .map(|c| {
                Node::Product(
                    coefficient_tokens("a", r, c, sys.a.get(r, c)),
                    Value::State(c),
                )
            });
        // One balanced tree: the shortest dependency chain.
        let row = tree(std::iter::once(Node::Expr(base)).chain(products).collect());
        rows.push(row.expr());
    }
    rows
}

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

/// Whether `tokens` contain the identifier `name`, at any depth.
fn mentions(tokens: &TokenStream, name: &str) -> bool {
    tokens.clone().into_iter().any(|tt| match tt {
        proc_macro2::TokenTree::Group(g) => mentions(&g.stream(), name),
        proc_macro2::TokenTree::Ident(i) => i == name,
        _ => false,
    })
}

fn symbolic_const(name: &Ident, m: &SymMatrix, doc: &str) -> TokenStream {
    let entries = m.nonzeros().map(|(r, c, e)| {
        let (r, c, t) = (
            Literal::usize_unsuffixed(r),
            Literal::usize_unsuffixed(c),
            e.to_text(),
        );
        quote!((#r, #c, #t))
    });
    quote! {
        #[doc = #doc]
        pub const #name: &'static [(usize, usize, &'static str)] = &[#(#entries),*];
    }
}

fn matrix_fn(name: &Ident, m: &SymMatrix, core: &TokenStream, doc: &str) -> TokenStream {
    let (rows, cols) = (
        Literal::usize_unsuffixed(m.rows()),
        Literal::usize_unsuffixed(m.cols()),
    );
    let sets = m.nonzeros().map(|(r, c, e)| {
        let (r, c) = (Literal::usize_unsuffixed(r), Literal::usize_unsuffixed(c));
        let v = rust_expr(e, &quote!(self));
        quote!(m[(#r, #c)] = #v;)
    });
    let mutability = if m.nonzero_count() > 0 {
        quote!(mut)
    } else {
        quote!()
    };
    quote! {
        #[doc = #doc]
        pub fn #name(&self) -> #core::nalgebra::SMatrix<f64, #rows, #cols> {
            let #mutability m = #core::nalgebra::SMatrix::<f64, #rows, #cols>::zeros();
            #(#sets)*
            m
        }
    }
}

fn names(list: &[String]) -> TokenStream {
    quote!([#(#list),*])
}

/// Generates the model's items: the parameter struct (unless it exists), its constants, matrices and
/// `system()`, and the `...System` type with the straight-line derivative that implements `StateSpace`.
pub fn generate(
    model: &Model,
    sys: &SymbolicSystem,
    options: &Options,
) -> Result<TokenStream, CodegenError> {
    let core = &options.core_path;
    let type_text = options
        .type_name
        .clone()
        .unwrap_or_else(|| type_name(&model.name));
    if syn::parse_str::<Ident>(&type_text).is_err() {
        return Err(CodegenError::BadTypeName { name: type_text });
    }
    let ty = format_ident!("{}", type_text);
    let system_ty = format_ident!("{}System", type_text);
    let fields: Vec<Ident> = model
        .parameters
        .iter()
        .map(|p| field(&p.name))
        .collect::<Result<_, _>>()?;
    let n_params = Literal::usize_unsuffixed(fields.len());
    let (ns, nc, nr, no) = (
        sys.states.len(),
        sys.controls.len(),
        sys.roads.len(),
        sys.outputs.len(),
    );
    let (ns_l, nc_l, nr_l, no_l) = (
        Literal::usize_unsuffixed(ns),
        Literal::usize_unsuffixed(nc),
        Literal::usize_unsuffixed(nr),
        Literal::usize_unsuffixed(no),
    );
    let dofs = Literal::usize_unsuffixed(model.dof_count());
    let model_name = &model.name;
    let description = model
        .description
        .clone()
        .unwrap_or_else(|| model.name.clone());

    // The parameter struct.
    let struct_item = if options.emit_struct {
        let docs = model.parameters.iter().map(|p| {
            let d = format!(
                " {} [{}]",
                p.description.clone().unwrap_or_else(|| p.name.clone()),
                p.unit_text
            );
            quote!(#[doc = #d])
        });
        let serde_crate = format!("{}::serde", core.to_string().replace(' ', ""));
        let doc = format!(" {description}");
        let doc2 = format!(
            " Parameters of the `{model_name}` model, generated by qov from its equations."
        );
        quote! {
            #[doc = #doc]
            #[doc = ""]
            #[doc = #doc2]
            #[derive(::core::fmt::Debug, ::core::clone::Clone, ::core::marker::Copy, ::core::cmp::PartialEq,
                     #core::serde::Serialize, #core::serde::Deserialize)]
            #[serde(crate = #serde_crate, default)]
            #[allow(non_snake_case)]
            pub struct #ty {
                #(#docs pub #fields: f64,)*
            }
        }
    } else {
        quote!()
    };
    let defaults = model.parameters.iter().map(|p| f64_lit(p.value));
    let param_names: Vec<String> = model.parameters.iter().map(|p| p.name.clone()).collect();
    let roles: Vec<TokenStream> = model
        .parameters
        .iter()
        .map(|p| role_tokens(p.role, core))
        .collect();
    let indices: Vec<Literal> = (0..fields.len()).map(Literal::usize_unsuffixed).collect();
    let source = options.source_path.as_ref().map(|path| {
        quote! {
            /// The model file this type was generated from (kept so Cargo rebuilds when it changes).
            pub const SOURCE: &'static str = ::core::include_str!(#path);
        }
    });

    let sym_consts = [
        (
            "A_SYMBOLIC",
            &sys.a,
            "Symbolic nonzeros of A as (row, column, expression), 0-based.",
        ),
        (
            "BU_SYMBOLIC",
            &sys.bu,
            "Symbolic nonzeros of Bu (control inputs).",
        ),
        (
            "BW_SYMBOLIC",
            &sys.bw,
            "Symbolic nonzeros of Bw (road displacement inputs).",
        ),
        (
            "BW_RATE_SYMBOLIC",
            &sys.bw_rate,
            "Symbolic nonzeros of Bw_rate (road velocity inputs).",
        ),
        (
            "C_SYMBOLIC",
            &sys.c,
            "Symbolic nonzeros of C (outputs from states).",
        ),
        (
            "DU_SYMBOLIC",
            &sys.du,
            "Symbolic nonzeros of Du (outputs from controls).",
        ),
        (
            "DW_SYMBOLIC",
            &sys.dw,
            "Symbolic nonzeros of Dw (outputs from road displacements).",
        ),
        (
            "DW_RATE_SYMBOLIC",
            &sys.dw_rate,
            "Symbolic nonzeros of Dw_rate (outputs from road velocities).",
        ),
    ]
    .map(|(n, m, d)| symbolic_const(&format_ident!("{}", n), m, &format!(" {d}")));
    let matrix_fns = [
        ("a", &sys.a, "The state matrix A at these parameters."),
        (
            "bu",
            &sys.bu,
            "The control input matrix Bu at these parameters.",
        ),
        (
            "bw",
            &sys.bw,
            "The road input matrix Bw at these parameters.",
        ),
        (
            "bw_rate",
            &sys.bw_rate,
            "The road velocity input matrix Bw_rate at these parameters.",
        ),
        ("c", &sys.c, "The output matrix C at these parameters."),
        (
            "du",
            &sys.du,
            "The control feedthrough Du at these parameters.",
        ),
        (
            "dw",
            &sys.dw,
            "The road feedthrough Dw at these parameters.",
        ),
        (
            "dw_rate",
            &sys.dw_rate,
            "The road velocity feedthrough Dw_rate at these parameters.",
        ),
    ]
    .map(|(n, m, d)| matrix_fn(&format_ident!("{}", n), m, core, &format!(" {d}")));

    let (dx, y) = (format_ident!("dx"), format_ident!("y"));
    let derivative = straight_line(
        ns,
        &dx,
        &[
            ("a", &sys.a, quote!(x)),
            ("bu", &sys.bu, quote!(u)),
            ("bw", &sys.bw, quote!(w)),
            ("bw_rate", &sys.bw_rate, quote!(w_rate)),
        ],
    );
    let output = straight_line(
        no,
        &y,
        &[
            ("c", &sys.c, quote!(x)),
            ("du", &sys.du, quote!(u)),
            ("dw", &sys.dw, quote!(w)),
            ("dw_rate", &sys.dw_rate, quote!(w_rate)),
        ],
    );
    let coefficient_names: Vec<&Ident> = derivative
        .fields
        .iter()
        .chain(&output.fields)
        .map(|(n, _)| n)
        .collect();
    let coefficient_exprs: Vec<&TokenStream> = derivative
        .fields
        .iter()
        .chain(&output.fields)
        .map(|(_, e)| e)
        .collect();
    let derivative_statements = &derivative.statements;
    let uses = |m: &[&SymMatrix]| m.iter().any(|m| m.nonzero_count() > 0);
    let scaled_names: Vec<&Ident> = derivative.fields.iter().map(|(n, _)| n).collect();
    let statements = |rows: Vec<Expr>| -> (Vec<TokenStream>, bool) {
        let tokens: Vec<TokenStream> = rows.iter().map(Expr::tokens).collect();
        let uses_h = tokens.iter().any(|t| mentions(t, "h"));
        let statements = tokens
            .iter()
            .enumerate()
            .map(|(r, t)| {
                let r = Literal::usize_unsuffixed(r);
                quote!(out[#r] = #t;)
            })
            .collect();
        (statements, uses_h)
    };
    let (stage_statements, stage_uses_h) = statements(stage_rows(sys));
    let allow_h = if stage_uses_h {
        quote!()
    } else {
        quote!(#[allow(unused_variables)])
    };
    let allow_s = if sys.a.nonzero_count() > 0 {
        quote!()
    } else {
        quote!(#[allow(unused_variables)])
    };
    let allow_stage_u = if uses(&[&sys.bu]) {
        quote!()
    } else {
        quote!(#[allow(unused_variables)])
    };
    let allow_stage_w = if uses(&[&sys.bw]) {
        quote!()
    } else {
        quote!(#[allow(unused_variables)])
    };
    let rk4_ty = format_ident!("{}Rk4", type_text);
    let rk4_doc = format!(
        " Classical Runge-Kutta steps of one length for the `{model_name}` model: the derivative's coefficients multiplied by each stage's step fraction once, so that a step is four straight-line stages."
    );
    let output_statements = &output.statements;
    let allow_u = if uses(&[&sys.bu, &sys.du]) {
        quote!()
    } else {
        quote!(#[allow(unused_variables)])
    };
    let allow_w = if uses(&[&sys.bw, &sys.dw]) {
        quote!()
    } else {
        quote!(#[allow(unused_variables)])
    };
    let allow_wr = if uses(&[&sys.bw_rate, &sys.dw_rate]) {
        quote!()
    } else {
        quote!(#[allow(unused_variables)])
    };
    let allow_p = if coefficient_names.is_empty() {
        quote!(#[allow(unused_variables)])
    } else {
        quote!()
    };

    // The simulation takes the fixed-size steps for models up to FIXED_STEP_STATES states (beyond, the
    // run-time maps were measured faster); the affine RK4 step only where no road velocity enters.
    let small = ns <= qov_core::system::fixed_step::FIXED_STEP_STATES;
    let fixed_hold_fn = if small {
        quote! {
            fn fixed_hold(&self, dt: f64) -> ::core::option::Option<::std::boxed::Box<dyn #core::system::fixed_step::FixedStep<[f64; #ns_l]>>> {
                ::core::option::Option::Some(::std::boxed::Box::new(self.hold(dt)))
            }
        }
    } else {
        quote!()
    };
    let fixed_rk4_fn = if small && !uses(&[&sys.bw_rate]) {
        quote! {
            fn fixed_rk4(&self, dt: f64) -> ::core::option::Option<::std::boxed::Box<dyn #core::system::fixed_step::FixedStep<[f64; #ns_l]>>> {
                ::core::option::Option::Some(::std::boxed::Box::new(self.rk4_affine(dt)))
            }
        }
    } else {
        quote!()
    };
    // The affine RK4 step takes no road velocities: generated only for models where none enter.
    let rk4_affine_fn = if uses(&[&sys.bw_rate]) {
        quote!()
    } else {
        quote! {
            /// The RK4 step for steps of `dt` as one dense affine map in fixed-size arrays (the same step as
            /// [`Self::rk4`], rounded differently); generated only for models whose road velocities do not enter.
            pub fn rk4_affine(&self, dt: f64) -> #core::system::fixed_step::FixedRk4<#ns_l, #nc_l, #nr_l> {
                match #core::system::fixed_step::FixedRk4::new(self, dt) {
                    ::core::result::Result::Ok(rk4) => rk4,
                    // The sizes are this model's own constants.
                    ::core::result::Result::Err(e) => ::core::unreachable!("{}", e),
                }
            }
        }
    };
    let state_names = names(&sys.states);
    let control_names = names(&sys.controls);
    let road_names = names(&sys.roads);
    let output_names = names(&sys.outputs);
    let system_doc = format!(
        " The `{model_name}` model's state space at fixed parameters: precomputed coefficients and straight-line, allocation-free derivative code."
    );

    Ok(quote! {
        #struct_item

        impl ::core::default::Default for #ty {
            fn default() -> Self {
                #ty { #(#fields: #defaults,)* }
            }
        }

        #[allow(non_snake_case, clippy::all)]
        impl #ty {
            /// The model's name.
            pub const NAME: &'static str = #model_name;
            /// Number of degrees of freedom.
            pub const DOFS: usize = #dofs;
            /// Number of states (two per DOF).
            pub const STATES: usize = #ns_l;
            /// Number of control (actuator force) inputs.
            pub const CONTROLS: usize = #nc_l;
            /// Number of road (displacement) inputs.
            pub const ROADS: usize = #nr_l;
            /// Number of outputs.
            pub const OUTPUTS: usize = #no_l;
            /// Number of parameters.
            pub const PARAMETERS: usize = #n_params;
            /// State names in order.
            pub const STATE_NAMES: [&'static str; #ns_l] = #state_names;
            /// Control input names in order.
            pub const CONTROL_NAMES: [&'static str; #nc_l] = #control_names;
            /// Road input names in order.
            pub const ROAD_NAMES: [&'static str; #nr_l] = #road_names;
            /// Output names in order.
            pub const OUTPUT_NAMES: [&'static str; #no_l] = #output_names;
            /// Parameter names in declaration order.
            pub const PARAMETER_NAMES: [&'static str; #n_params] = [#(#param_names),*];
            #source
            #(#sym_consts)*

            /// The parameter values in declaration order.
            pub fn parameter_values(&self) -> [f64; #n_params] {
                [#(self.#fields),*]
            }

            /// Sets one parameter by name, checking that the value suits its role in the model.
            pub fn set(&mut self, name: &str, value: f64) -> ::core::result::Result<(), #core::model::ParameterError> {
                match name {
                    #(#param_names => {
                        #roles.check(name, value).map_err(|reason| #core::model::ParameterError::Invalid {
                            name: ::std::string::ToString::to_string(name),
                            reason,
                        })?;
                        self.#fields = value;
                        ::core::result::Result::Ok(())
                    })*
                    _ => ::core::result::Result::Err(#core::model::ParameterError::Unknown {
                        name: ::std::string::ToString::to_string(name),
                        model: ::std::string::ToString::to_string(#model_name),
                        hint: ::core::option::Option::None,
                    }),
                }
            }

            /// Checks every parameter against its role (positive masses and stiffnesses, finite values, ...).
            pub fn validate(&self) -> ::core::result::Result<(), #core::model::ParameterError> {
                let values = self.parameter_values();
                let roles = [#(#roles),*];
                for i in 0..#n_params {
                    roles[i].check(Self::PARAMETER_NAMES[i], values[i]).map_err(|reason| {
                        #core::model::ParameterError::Invalid {
                            name: ::std::string::ToString::to_string(Self::PARAMETER_NAMES[i]),
                            reason,
                        }
                    })?;
                }
                ::core::result::Result::Ok(())
            }

            /// Builds the parameter struct from values in declaration order.
            pub fn from_parameter_values(values: &[f64; #n_params]) -> Self {
                #ty { #(#fields: values[#indices],)* }
            }

            #(#matrix_fns)*

            /// The state space at these parameters, with every coefficient computed once.
            pub fn system(&self) -> #system_ty {
                #allow_p
                let p = self;
                #system_ty {
                    parameters: *self,
                    #(#coefficient_names: #coefficient_exprs,)*
                }
            }
        }

        #[doc = #system_doc]
        #[derive(::core::fmt::Debug, ::core::clone::Clone, ::core::marker::Copy, ::core::cmp::PartialEq)]
        #[allow(non_snake_case)]
        pub struct #system_ty {
            /// The parameters the coefficients were computed from.
            pub parameters: #ty,
            #(#coefficient_names: f64,)*
        }

        #[allow(non_snake_case, clippy::all)]
        impl #system_ty {
            /// x' = A x + Bu u + Bw w + Bw_rate w', nonzero terms only.
            #[inline]
            pub fn derivative_into(
                &self,
                x: &[f64; #ns_l],
                #allow_u u: &[f64; #nc_l],
                #allow_w w: &[f64; #nr_l],
                #allow_wr w_rate: &[f64; #nr_l],
                dx: &mut [f64; #ns_l],
            ) {
                #(#derivative_statements)*
            }

            /// x' for the given state and inputs (road velocities zero).
            #[inline]
            pub fn derivative(&self, x: &[f64; #ns_l], u: &[f64; #nc_l], w: &[f64; #nr_l]) -> [f64; #ns_l] {
                let mut dx = [0.0; #ns_l];
                self.derivative_into(x, u, w, &[0.0; #nr_l], &mut dx);
                dx
            }

            /// One classical Runge-Kutta step of length `dt`: the control held over the step, the road given at
            /// the step's start, middle and end. Straight-line and allocation-free.
            #[inline]
            pub fn rk4_step(&self, x: &mut [f64; #ns_l], u: &[f64; #nc_l], w: &[[f64; #nr_l]; 3], dt: f64) {
                let zero = [0.0; #nr_l];
                let half = 0.5 * dt;
                let mut k1 = [0.0; #ns_l];
                let mut k2 = [0.0; #ns_l];
                let mut k3 = [0.0; #ns_l];
                let mut k4 = [0.0; #ns_l];
                let mut stage = [0.0; #ns_l];
                self.derivative_into(x, u, &w[0], &zero, &mut k1);
                for i in 0..#ns_l {
                    stage[i] = x[i] + half * k1[i];
                }
                self.derivative_into(&stage, u, &w[1], &zero, &mut k2);
                for i in 0..#ns_l {
                    stage[i] = x[i] + half * k2[i];
                }
                self.derivative_into(&stage, u, &w[1], &zero, &mut k3);
                for i in 0..#ns_l {
                    stage[i] = x[i] + dt * k3[i];
                }
                self.derivative_into(&stage, u, &w[2], &zero, &mut k4);
                let sixth = dt / 6.0;
                for i in 0..#ns_l {
                    x[i] += sixth * ((k1[i] + k4[i]) + 2.0 * (k2[i] + k3[i]));
                }
            }

            /// An RK4 integrator for steps of `dt`, faster than [`Self::rk4_step`] for many steps of one length.
            pub fn rk4(&self, dt: f64) -> #rk4_ty {
                #rk4_ty {
                    dt,
                    half_dt: 0.5 * dt,
                    sixth_dt: dt / 6.0,
                    half: self.scaled(0.5 * dt),
                    full: self.scaled(dt),
                    sixth: self.scaled(dt / 6.0),
                }
            }

            /// The exact hold integrator (control held, road interpolated linearly) for steps of `dt`, in
            /// fixed-size arrays.
            pub fn hold(&self, dt: f64) -> #core::system::fixed_step::FixedHold<#ns_l, #nc_l, #nr_l> {
                match #core::system::fixed_step::FixedHold::new(self, dt) {
                    ::core::result::Result::Ok(hold) => hold,
                    // The sizes are this model's own constants.
                    ::core::result::Result::Err(e) => ::core::unreachable!("{}", e),
                }
            }

            #rk4_affine_fn

            /// This system with the derivative's coefficients multiplied by `h`.
            fn scaled(&self, h: f64) -> Self {
                #system_ty {
                    #(#scaled_names: h * self.#scaled_names,)*
                    ..*self
                }
            }

            /// `base + h (A s + Bu u + Bw w)`, with `self` scaled by `h` (see `scaled`): an RK4 stage.
            #[inline(always)]
            fn rk4_stage(
                &self,
                #allow_h h: f64,
                base: &[f64; #ns_l],
                #allow_s s: &[f64; #ns_l],
                #allow_stage_u u: &[f64; #nc_l],
                #allow_stage_w w: &[f64; #nr_l],
            ) -> [f64; #ns_l] {
                use #core::system::runtime::fmadd;
                let mut out = [0.0; #ns_l];
                #(#stage_statements)*
                out
            }

            /// y = C x + Du u + Dw w + Dw_rate w', nonzero terms only.
            #[inline]
            pub fn outputs_into(
                &self,
                x: &[f64; #ns_l],
                #allow_u u: &[f64; #nc_l],
                #allow_w w: &[f64; #nr_l],
                #allow_wr w_rate: &[f64; #nr_l],
                y: &mut [f64; #no_l],
            ) {
                #(#output_statements)*
            }
        }

        #[doc = #rk4_doc]
        #[derive(::core::fmt::Debug, ::core::clone::Clone, ::core::marker::Copy, ::core::cmp::PartialEq)]
        pub struct #rk4_ty {
            dt: f64,
            half_dt: f64,
            sixth_dt: f64,
            half: #system_ty,
            full: #system_ty,
            sixth: #system_ty,
        }

        impl #rk4_ty {
            /// The step length.
            pub fn dt(&self) -> f64 {
                self.dt
            }

            /// One classical Runge-Kutta step: the control held over the step, the road given at the step's
            /// start, middle and end (road velocities zero), as the system's `rk4_step` computes it.
            #[inline]
            pub fn step(&self, x: &mut [f64; #ns_l], u: &[f64; #nc_l], w: &[[f64; #nr_l]; 3]) {
                let x0: &[f64; #ns_l] = x;
                // The stages s = x + h k: k1 at x, k2 at s1, k3 at s2, k4 at s3.
                let s1 = self.half.rk4_stage(self.half_dt, x0, x0, u, &w[0]);
                let s2 = self.half.rk4_stage(self.half_dt, x0, &s1, u, &w[1]);
                let s3 = self.full.rk4_stage(self.dt, x0, &s2, u, &w[1]);
                // x + dt/6 (k1 + 2 k2 + 2 k3) = (s1 - x + s3) / 3 + 2 s2 / 3; the last stage adds dt/6 k4.
                let mut base = [0.0; #ns_l];
                for i in 0..#ns_l {
                    base[i] = #core::system::runtime::fmadd(1.0 / 3.0, s1[i] - x0[i] + s3[i], (2.0 / 3.0) * s2[i]);
                }
                *x = self.sixth.rk4_stage(self.sixth_dt, &base, &s3, u, &w[2]);
            }
        }

        impl #core::system::state_space::StateSpace for #system_ty {
            type State = [f64; #ns_l];
            type Output = [f64; #no_l];

            fn zero_state(&self) -> [f64; #ns_l] {
                [0.0; #ns_l]
            }

            fn zero_output(&self) -> [f64; #no_l] {
                [0.0; #no_l]
            }

            #[inline]
            fn derivative(&self, x: &[f64; #ns_l], input: &#core::system::state_space::Input<'_>, dx: &mut [f64; #ns_l]) {
                let (u, w, w_rate) = input.fixed::<#nc_l, #nr_l>();
                self.derivative_into(x, &u, &w, &w_rate, dx);
            }

            fn outputs(&self, x: &[f64; #ns_l], input: &#core::system::state_space::Input<'_>, y: &mut [f64; #no_l]) {
                let (u, w, w_rate) = input.fixed::<#nc_l, #nr_l>();
                self.outputs_into(x, &u, &w, &w_rate, y);
            }

            fn state_names(&self) -> ::std::vec::Vec<::std::string::String> {
                #ty::STATE_NAMES.iter().map(|s| ::std::string::ToString::to_string(s)).collect()
            }

            fn control_names(&self) -> ::std::vec::Vec<::std::string::String> {
                #ty::CONTROL_NAMES.iter().map(|s| ::std::string::ToString::to_string(s)).collect()
            }

            fn road_names(&self) -> ::std::vec::Vec<::std::string::String> {
                #ty::ROAD_NAMES.iter().map(|s| ::std::string::ToString::to_string(s)).collect()
            }

            fn output_names(&self) -> ::std::vec::Vec<::std::string::String> {
                #ty::OUTPUT_NAMES.iter().map(|s| ::std::string::ToString::to_string(s)).collect()
            }

            fn numeric(&self) -> #core::system::NumericSystem {
                fn dense<const R: usize, const C: usize>(m: #core::nalgebra::SMatrix<f64, R, C>) -> #core::nalgebra::DMatrix<f64> {
                    #core::nalgebra::DMatrix::from_column_slice(R, C, m.as_slice())
                }
                let p = &self.parameters;
                #core::system::NumericSystem {
                    states: self.state_names(),
                    controls: self.control_names(),
                    roads: self.road_names(),
                    outputs: self.output_names(),
                    a: dense(p.a()),
                    bu: dense(p.bu()),
                    bw: dense(p.bw()),
                    bw_rate: dense(p.bw_rate()),
                    c: dense(p.c()),
                    du: dense(p.du()),
                    dw: dense(p.dw()),
                    dw_rate: dense(p.dw_rate()),
                }
            }

            #fixed_rk4_fn

            #fixed_hold_fn
        }
    })
}

/// Formats generated tokens as readable Rust (prettyplease).
pub fn pretty(tokens: &TokenStream) -> Result<String, syn::Error> {
    let file: syn::File = syn::parse2(tokens.clone())?;
    Ok(prettyplease::unparse(&file))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_names() {
        assert_eq!(type_name("quarter_7dof"), "Quarter7Dof");
        assert_eq!(type_name("half-car"), "HalfCar");
        assert_eq!(type_name("full_car_passenger"), "FullCarPassenger");
        assert_eq!(type_name("7dof"), "Model7Dof");
    }

    #[test]
    fn keyword_parameters_become_raw_fields() {
        assert_eq!(field("type").unwrap().to_string(), "r#type");
        assert!(field("self").is_err());
        assert_eq!(field("k1").unwrap().to_string(), "k1");
    }
}
