//! Symbolic assembly: Newton's second law per DOF gives M, C, K and the input matrices as exact
//! polynomials, and from them the state-space A, Bu, Bw, C, D as exact quotients.
//!
//! This is the single source of truth for a model's equations: the run-time evaluator and the
//! compile-time code generator both start from the [`SymbolicSystem`] built here.

use crate::model::ir::ElementKind;
use crate::model::{Kinematics, Measure, Model, Place};
use crate::symbolic::{Poly, SymExpr};
use std::fmt;

/// A matrix of exact expressions, stored densely (the models are small), printed by its nonzeros.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SymMatrix {
    rows: usize,
    cols: usize,
    entries: Vec<SymExpr>,
}

impl SymMatrix {
    /// An all-zero matrix.
    pub fn zeros(rows: usize, cols: usize) -> Self {
        SymMatrix {
            rows,
            cols,
            entries: vec![SymExpr::zero(); rows * cols],
        }
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// The entry at (row, col).
    pub fn get(&self, row: usize, col: usize) -> &SymExpr {
        &self.entries[row * self.cols + col]
    }

    /// Sets the entry at (row, col).
    pub fn set(&mut self, row: usize, col: usize, value: SymExpr) {
        self.entries[row * self.cols + col] = value;
    }

    /// Adds to the entry at (row, col).
    pub fn add_to(&mut self, row: usize, col: usize, value: &SymExpr) {
        let i = row * self.cols + col;
        self.entries[i] = self.entries[i].add(value);
    }

    /// The nonzero entries as (row, col, expr), row by row.
    pub fn nonzeros(&self) -> impl Iterator<Item = (usize, usize, &SymExpr)> {
        self.entries
            .iter()
            .enumerate()
            .filter(|(_, e)| !e.is_zero())
            .map(|(i, e)| (i / self.cols, i % self.cols, e))
    }

    /// Number of nonzero entries.
    pub fn nonzero_count(&self) -> usize {
        self.entries.iter().filter(|e| !e.is_zero()).count()
    }

    /// Evaluates every entry with parameter values looked up by name.
    pub fn evaluate(&self, value: &dyn Fn(&str) -> f64) -> nalgebra::DMatrix<f64> {
        nalgebra::DMatrix::from_fn(self.rows, self.cols, |r, c| {
            let e = self.get(r, c);
            if e.is_zero() { 0.0 } else { e.evaluate(value) }
        })
    }

    /// Whether the matrix equals its transpose.
    pub fn is_symmetric(&self) -> bool {
        self.rows == self.cols
            && (0..self.rows).all(|r| (0..r).all(|c| self.get(r, c) == self.get(c, r)))
    }

    /// The nonzeros in the paper's notation, one line per row: `row  2: x1 = -k1/m1   x2 = -c1/m1`.
    /// Rows and columns are 1-based; `col_prefix` names the columns (`x` for states, `u`, `w`).
    pub fn to_table(&self, col_names: &[String]) -> String {
        let mut out = String::new();
        for r in 0..self.rows {
            let cells: Vec<String> = (0..self.cols)
                .filter(|&c| !self.get(r, c).is_zero())
                .map(|c| format!("{} = {}", col_names[c], self.get(r, c).to_text()))
                .collect();
            if !cells.is_empty() {
                out.push_str(&format!("row {:>2}: {}\n", r + 1, cells.join("   ")));
            }
        }
        out
    }
}

/// The symbolic equations of a model.
#[derive(Debug, Clone)]
pub struct SymbolicSystem {
    /// The model's name.
    pub name: String,
    /// State names (z1, z1_dot, ...).
    pub states: Vec<String>,
    /// Control (actuator force) input names.
    pub controls: Vec<String>,
    /// Road (displacement) input names.
    pub roads: Vec<String>,
    /// Output names.
    pub outputs: Vec<String>,
    /// Mass matrix M (n x n), including inerters.
    pub mass: SymMatrix,
    /// Damping matrix C (n x n).
    pub damping: SymMatrix,
    /// Stiffness matrix K (n x n).
    pub stiffness: SymMatrix,
    /// x' = A x + ...
    pub a: SymMatrix,
    /// Control input matrix Bu.
    pub bu: SymMatrix,
    /// Road displacement input matrix Bw.
    pub bw: SymMatrix,
    /// Road velocity input matrix (zero unless a damper ends on a road).
    pub bw_rate: SymMatrix,
    /// Output matrix C.
    pub c: SymMatrix,
    /// Feedthrough of controls to outputs.
    pub du: SymMatrix,
    /// Feedthrough of road displacement to outputs.
    pub dw: SymMatrix,
    /// Feedthrough of road velocity to outputs.
    pub dw_rate: SymMatrix,
    /// Newton's equation of each DOF, readable.
    pub equations: Vec<NewtonEquation>,
}

/// Newton's second law for one DOF, as text and LaTeX.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NewtonEquation {
    /// The DOF's name.
    pub dof: String,
    /// E.g. `m1*z1'' = -k1*(z1 - z4) - c1*(z1' - z4')`.
    pub text: String,
    /// The same in LaTeX.
    pub latex: String,
}

impl SymbolicSystem {
    /// Whether any damper ends on a road, so that road velocity enters the equations.
    pub fn uses_road_rate(&self) -> bool {
        self.bw_rate.nonzero_count() > 0 || self.dw_rate.nonzero_count() > 0
    }
}

/// The largest block of inerter-coupled DOFs whose mass matrix is inverted symbolically.
pub const MAX_COUPLED_BLOCK: usize = 6;

/// Error from assembly.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum AssembleError {
    /// Too many DOFs are coupled through inerters to invert M exactly.
    #[error(
        "{count} DOFs ({dofs}) are coupled through inerters; qov inverts coupled blocks of at most {max} exactly"
    )]
    CoupledBlockTooLarge {
        /// The block size.
        count: usize,
        /// The DOFs in it.
        dofs: String,
        /// The limit.
        max: usize,
    },
    /// The exact matrices need more polynomial arithmetic than one assembly may do.
    #[error(
        "the model's exact equations need more than {limit} products of terms (entries coupled through inerters, or lever arms with many terms, multiply out); give the lever arms fewer terms, or couple fewer DOFs through inerters"
    )]
    TooLarge {
        /// The limit, [`crate::symbolic::MAX_TERM_PRODUCTS`].
        limit: u64,
    },
}

fn coefficients(k: &Kinematics, n: usize) -> Vec<Poly> {
    k.dense(n)
}

/// Builds the symbolic system of a validated model, within [`crate::symbolic::MAX_TERM_PRODUCTS`].
pub fn assemble(model: &Model) -> Result<SymbolicSystem, AssembleError> {
    crate::symbolic::with_term_products(crate::symbolic::MAX_TERM_PRODUCTS, || exact(model))
        .map_err(|e| AssembleError::TooLarge { limit: e.limit })?
}

fn exact(model: &Model) -> Result<SymbolicSystem, AssembleError> {
    let second = SecondOrder::of(model);
    // M^-1 by blocks of inerter-coupled DOFs: adjugate over determinant.
    let inverse = invert_mass(model, &second.mass)?;
    let first = FirstOrder::of(model, &second, &inverse);
    let outputs = OutputMatrices::of(model, &first);
    let SecondOrder {
        mass,
        damping,
        stiffness,
        ..
    } = second;
    let FirstOrder { a, bu, bw, bw_rate } = first;
    let OutputMatrices { c, du, dw, dw_rate } = outputs;
    Ok(SymbolicSystem {
        name: model.name.clone(),
        states: model.state_names(),
        controls: model.actuators.iter().map(|a| a.name.clone()).collect(),
        roads: model.roads.iter().map(|r| r.name.clone()).collect(),
        outputs: model.outputs.iter().map(|o| o.name.clone()).collect(),
        equations: crate::assembly::equations::newton_equations(model),
        mass,
        damping,
        stiffness,
        a,
        bu,
        bw,
        bw_rate,
        c,
        du,
        dw,
        dw_rate,
    })
}

/// Newton's second law of every DOF: `M q'' + C q' + K q = Kw w + Cw w' + G u`.
struct SecondOrder {
    mass: SymMatrix,
    damping: SymMatrix,
    stiffness: SymMatrix,
    /// Kw, DOFs x roads.
    road_stiffness: SymMatrix,
    /// Cw, DOFs x roads.
    road_damping: SymMatrix,
    /// G, DOFs x actuators.
    actuator: SymMatrix,
}

impl SecondOrder {
    fn of(model: &Model) -> Self {
        let n = model.dof_count();
        let nr = model.roads.len();
        let na = model.actuators.len();
        let sym = |i: usize| Poly::symbol(&model.parameters[i].name);
        let mut mass = SymMatrix::zeros(n, n);
        let mut damping = SymMatrix::zeros(n, n);
        let mut stiffness = SymMatrix::zeros(n, n);
        let mut road_stiffness = SymMatrix::zeros(n, nr);
        let mut road_damping = SymMatrix::zeros(n, nr);
        let mut actuator = SymMatrix::zeros(n, na);
        for (d, dof) in model.dofs.iter().enumerate() {
            mass.add_to(d, d, &SymExpr::from_poly(sym(dof.inertia)));
        }
        for e in &model.elements {
            let k = &e.coefficient.expr;
            let ga = coefficients(&e.from.kinematics, n);
            let gb = coefficients(&e.to.kinematics, n);
            let d: Vec<Poly> = ga.iter().zip(&gb).map(|(a, b)| a.sub(b)).collect();
            let (matrix, mut road_matrix) = match e.kind {
                ElementKind::Spring => (&mut stiffness, Some(&mut road_stiffness)),
                ElementKind::Damper => (&mut damping, Some(&mut road_damping)),
                ElementKind::Inerter => (&mut mass, None),
            };
            for i in 0..n {
                if d[i].is_zero() {
                    continue;
                }
                for j in 0..n {
                    if !d[j].is_zero() {
                        matrix.add_to(i, j, &k.mul_poly(&d[i].mul(&d[j])));
                    }
                }
                if let Some(rm) = road_matrix.as_deref_mut() {
                    // Generalised force -k d (z_from - z_to): a road at `from` gives -k d w, at `to` +k d w.
                    if let Some(r) = e.from.kinematics.road {
                        rm.add_to(i, r, &k.mul_poly(&d[i]).neg());
                    }
                    if let Some(r) = e.to.kinematics.road {
                        rm.add_to(i, r, &k.mul_poly(&d[i]));
                    }
                }
            }
        }
        for (a, act) in model.actuators.iter().enumerate() {
            let gu = coefficients(&act.upper.kinematics, n);
            let gl = coefficients(&act.lower.kinematics, n);
            for i in 0..n {
                actuator.add_to(i, a, &SymExpr::from_poly(gl[i].sub(&gu[i])));
            }
        }
        SecondOrder {
            mass,
            damping,
            stiffness,
            road_stiffness,
            road_damping,
            actuator,
        }
    }
}

/// The first-order form with states (q1, q1', q2, q2', ...): A, Bu, Bw, Bw_rate.
struct FirstOrder {
    a: SymMatrix,
    bu: SymMatrix,
    bw: SymMatrix,
    bw_rate: SymMatrix,
}

impl FirstOrder {
    fn of(model: &Model, second: &SecondOrder, inverse: &SymMatrix) -> Self {
        let n = model.dof_count();
        let nr = model.roads.len();
        let na = model.actuators.len();
        let ns = 2 * n;
        let mut a = SymMatrix::zeros(ns, ns);
        let mut bu = SymMatrix::zeros(ns, na);
        let mut bw = SymMatrix::zeros(ns, nr);
        let mut bw_rate = SymMatrix::zeros(ns, nr);
        let product = |source: &SymMatrix, i: usize, j: usize| {
            let mut sum = SymExpr::zero();
            for k in 0..n {
                let (minv, s) = (inverse.get(i, k), source.get(k, j));
                if !minv.is_zero() && !s.is_zero() {
                    sum = sum.add(&minv.mul(s));
                }
            }
            sum
        };
        for i in 0..n {
            let row = 2 * i + 1;
            a.set(2 * i, 2 * i + 1, SymExpr::one());
            for j in 0..n {
                a.set(row, 2 * j, product(&second.stiffness, i, j).neg());
                a.set(row, 2 * j + 1, product(&second.damping, i, j).neg());
            }
            for j in 0..na {
                bu.set(row, j, product(&second.actuator, i, j));
            }
            for j in 0..nr {
                bw.set(row, j, product(&second.road_stiffness, i, j));
                bw_rate.set(row, j, product(&second.road_damping, i, j));
            }
        }
        FirstOrder { a, bu, bw, bw_rate }
    }
}

/// The output matrices C, Du, Dw, Dw_rate.
struct OutputMatrices {
    c: SymMatrix,
    du: SymMatrix,
    dw: SymMatrix,
    dw_rate: SymMatrix,
}

impl OutputMatrices {
    fn of(model: &Model, first: &FirstOrder) -> Self {
        let n = model.dof_count();
        let nr = model.roads.len();
        let na = model.actuators.len();
        let ns = 2 * n;
        let no = model.outputs.len();
        let mut c = SymMatrix::zeros(no, ns);
        let mut du = SymMatrix::zeros(no, na);
        let mut dw = SymMatrix::zeros(no, nr);
        let mut dw_rate = SymMatrix::zeros(no, nr);
        let rows = Rows {
            n,
            a: &first.a,
            bu: &first.bu,
            bw: &first.bw,
            bw_rate: &first.bw_rate,
        };
        for (o, out) in model.outputs.iter().enumerate() {
            let row = match &out.measure {
                Measure::Displacement(p) => rows.displacement(p),
                Measure::Velocity(p) => rows.velocity(p),
                Measure::Acceleration(p) => rows.acceleration(p),
                Measure::Deflection(p, q) => rows.displacement(p).sub(rows.displacement(q)),
                Measure::ElementForce(e) => {
                    let e = &model.elements[*e];
                    let k = e.coefficient.expr.clone();
                    let rel = match e.kind {
                        ElementKind::Spring => {
                            rows.displacement(&e.to).sub(rows.displacement(&e.from))
                        }
                        ElementKind::Damper => rows.velocity(&e.to).sub(rows.velocity(&e.from)),
                        ElementKind::Inerter => {
                            rows.acceleration(&e.to).sub(rows.acceleration(&e.from))
                        }
                    };
                    rel.scale(&k)
                }
                Measure::ActuatorForce(i) => {
                    let mut r = OutRow::zero(ns, na, nr);
                    r.du[*i] = SymExpr::one();
                    r
                }
            };
            for (j, e) in row.c.into_iter().enumerate() {
                c.set(o, j, e);
            }
            for (j, e) in row.du.into_iter().enumerate() {
                du.set(o, j, e);
            }
            for (j, e) in row.dw.into_iter().enumerate() {
                dw.set(o, j, e);
            }
            for (j, e) in row.dw_rate.into_iter().enumerate() {
                dw_rate.set(o, j, e);
            }
        }
        OutputMatrices { c, du, dw, dw_rate }
    }
}

/// Inverts M block by block; single DOFs give 1/m, inerter-coupled blocks adj(M)/det(M).
fn invert_mass(model: &Model, mass: &SymMatrix) -> Result<SymMatrix, AssembleError> {
    let n = mass.rows();
    let mut block = vec![usize::MAX; n];
    let mut blocks: Vec<Vec<usize>> = Vec::new();
    for start in 0..n {
        if block[start] != usize::MAX {
            continue;
        }
        let id = blocks.len();
        let mut members = vec![start];
        block[start] = id;
        let mut k = 0;
        while k < members.len() {
            let i = members[k];
            for (j, b) in block.iter_mut().enumerate() {
                if *b == usize::MAX && !mass.get(i, j).is_zero() {
                    *b = id;
                    members.push(j);
                }
            }
            k += 1;
        }
        members.sort_unstable();
        blocks.push(members);
    }
    let mut inverse = SymMatrix::zeros(n, n);
    for members in blocks {
        if members.len() > MAX_COUPLED_BLOCK {
            return Err(AssembleError::CoupledBlockTooLarge {
                count: members.len(),
                dofs: members
                    .iter()
                    .map(|&j| model.dofs[j].name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
                max: MAX_COUPLED_BLOCK,
            });
        }
        let sub: Vec<Vec<Poly>> = members
            .iter()
            .map(|&i| {
                members
                    .iter()
                    .map(|&j| mass.get(i, j).numerator().clone())
                    .collect()
            })
            .collect();
        let det = determinant(&sub);
        let m = members.len();
        for (bi, &i) in members.iter().enumerate() {
            for (bj, &j) in members.iter().enumerate() {
                // inverse[i][j] = cofactor[j][i] / det
                let minor: Vec<Vec<Poly>> = (0..m)
                    .filter(|&r| r != bj)
                    .map(|r| {
                        (0..m)
                            .filter(|&c| c != bi)
                            .map(|c| sub[r][c].clone())
                            .collect()
                    })
                    .collect();
                let mut cof = determinant(&minor);
                if (bi + bj) % 2 == 1 {
                    cof = cof.neg();
                }
                inverse.set(i, j, SymExpr::ratio(cof, det.clone()));
            }
        }
    }
    Ok(inverse)
}

/// Determinant by Laplace expansion along the first row (blocks are small).
fn determinant(m: &[Vec<Poly>]) -> Poly {
    match m.len() {
        0 => Poly::one(),
        1 => m[0][0].clone(),
        n => {
            let mut det = Poly::zero();
            for c in 0..n {
                if m[0][c].is_zero() {
                    continue;
                }
                let minor: Vec<Vec<Poly>> = m[1..]
                    .iter()
                    .map(|row| {
                        row.iter()
                            .enumerate()
                            .filter(|(j, _)| *j != c)
                            .map(|(_, p)| p.clone())
                            .collect()
                    })
                    .collect();
                let t = m[0][c].mul(&determinant(&minor));
                det = if c % 2 == 0 { det.add(&t) } else { det.sub(&t) };
            }
            det
        }
    }
}

/// One output row: y = c x + du u + dw w + dw_rate w'.
struct OutRow {
    c: Vec<SymExpr>,
    du: Vec<SymExpr>,
    dw: Vec<SymExpr>,
    dw_rate: Vec<SymExpr>,
}

impl OutRow {
    fn zero(ns: usize, na: usize, nr: usize) -> Self {
        OutRow {
            c: vec![SymExpr::zero(); ns],
            du: vec![SymExpr::zero(); na],
            dw: vec![SymExpr::zero(); nr],
            dw_rate: vec![SymExpr::zero(); nr],
        }
    }

    fn zip(self, other: OutRow, f: impl Fn(&SymExpr, &SymExpr) -> SymExpr) -> OutRow {
        let z = |a: Vec<SymExpr>, b: Vec<SymExpr>| a.iter().zip(&b).map(|(x, y)| f(x, y)).collect();
        OutRow {
            c: z(self.c, other.c),
            du: z(self.du, other.du),
            dw: z(self.dw, other.dw),
            dw_rate: z(self.dw_rate, other.dw_rate),
        }
    }

    fn sub(self, other: OutRow) -> OutRow {
        self.zip(other, SymExpr::sub)
    }

    fn scale(self, k: &SymExpr) -> OutRow {
        let s = |v: Vec<SymExpr>| v.iter().map(|e| e.mul(k)).collect();
        OutRow {
            c: s(self.c),
            du: s(self.du),
            dw: s(self.dw),
            dw_rate: s(self.dw_rate),
        }
    }
}

struct Rows<'a> {
    n: usize,
    a: &'a SymMatrix,
    bu: &'a SymMatrix,
    bw: &'a SymMatrix,
    bw_rate: &'a SymMatrix,
}

impl Rows<'_> {
    fn empty(&self) -> OutRow {
        OutRow::zero(2 * self.n, self.bu.cols(), self.bw.cols())
    }

    fn displacement(&self, p: &Place) -> OutRow {
        let mut r = self.empty();
        for (j, g) in &p.kinematics.dofs {
            r.c[2 * j] = r.c[2 * j].add(&SymExpr::from_poly(g.clone()));
        }
        if let Some(w) = p.kinematics.road {
            r.dw[w] = SymExpr::one();
        }
        r
    }

    fn velocity(&self, p: &Place) -> OutRow {
        let mut r = self.empty();
        for (j, g) in &p.kinematics.dofs {
            r.c[2 * j + 1] = r.c[2 * j + 1].add(&SymExpr::from_poly(g.clone()));
        }
        if let Some(w) = p.kinematics.road {
            r.dw_rate[w] = SymExpr::one();
        }
        r
    }

    /// Acceleration of a place: the coefficient-weighted rows of the velocity states' equations.
    fn acceleration(&self, p: &Place) -> OutRow {
        let mut r = self.empty();
        for (j, g) in &p.kinematics.dofs {
            let g = SymExpr::from_poly(g.clone());
            let row = 2 * j + 1;
            for (target, source) in [
                (&mut r.c, self.a),
                (&mut r.du, self.bu),
                (&mut r.dw, self.bw),
                (&mut r.dw_rate, self.bw_rate),
            ] {
                for (col, t) in target.iter_mut().enumerate() {
                    let s = source.get(row, col);
                    if !s.is_zero() {
                        *t = t.add(&s.mul(&g));
                    }
                }
            }
        }
        r
    }
}

impl fmt::Display for SymbolicSystem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x: Vec<String> = (1..=self.states.len()).map(|i| format!("x{i}")).collect();
        writeln!(f, "A:\n{}", self.a.to_table(&x))?;
        writeln!(
            f,
            "Bu ({}):\n{}",
            self.controls.join(", "),
            self.bu.to_table(&self.controls)
        )?;
        write!(
            f,
            "Bw ({}):\n{}",
            self.roads.join(", "),
            self.bw.to_table(&self.roads)
        )
    }
}
