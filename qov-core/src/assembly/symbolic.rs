//! Symbolic assembly: Newton's second law per DOF gives M, C, K and the input matrices as exact
//! polynomials, and from them the state-space A, Bu, Bw, C, D as exact quotients.
//!
//! This is the single source of truth for a model's equations: the run-time evaluator and the
//! compile-time code generator both start from the [`SymbolicSystem`] built here.

use super::nodes::{Layout, Reduced, invert_blocks};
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

    /// The submatrix of the rows `rows` and columns `cols`, in their order.
    pub fn block(&self, rows: &[usize], cols: &[usize]) -> SymMatrix {
        let mut out = SymMatrix::zeros(rows.len(), cols.len());
        for (i, &r) in rows.iter().enumerate() {
            for (j, &c) in cols.iter().enumerate() {
                out.set(i, j, self.get(r, c).clone());
            }
        }
        out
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
    /// The number of DOFs: their displacements and velocities are the first `2 * dofs` states, the
    /// massless nodes' states follow.
    pub dofs: usize,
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
    /// Too many nodes are joined to each other by springs or by dampers to solve for them exactly.
    #[error(
        "{count} nodes ({nodes}) are joined to each other by {elements}; qov solves for groups of at most {max} exactly"
    )]
    NodeBlockTooLarge {
        /// The group's size.
        count: usize,
        /// The nodes in it.
        nodes: String,
        /// `springs` or `dampers`.
        elements: &'static str,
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

/// A place's coefficients over the model's coordinates: its DOFs', then its node's.
pub(super) fn coefficients(k: &Kinematics, model: &Model) -> Vec<Poly> {
    let nd = model.dof_count();
    (0..model.coordinate_count())
        .map(|c| k.coordinate(c, nd))
        .collect()
}

/// Builds the symbolic system of a validated model, within [`crate::symbolic::MAX_TERM_PRODUCTS`].
pub fn assemble(model: &Model) -> Result<SymbolicSystem, AssembleError> {
    crate::symbolic::with_term_products(crate::symbolic::MAX_TERM_PRODUCTS, || exact(model))
        .map_err(|e| AssembleError::TooLarge { limit: e.limit })?
}

fn exact(model: &Model) -> Result<SymbolicSystem, AssembleError> {
    let second = SecondOrder::of(model);
    let layout = Layout::of(model);
    // Elastic nodes eliminated from K, viscous nodes' velocities solved for and substituted.
    let reduced = Reduced::of(model, &second, &layout)?;
    // M^-1 over the second-order coordinates, by blocks of inerter-coupled ones: adjugate over determinant.
    let members = &layout.second_order;
    let mass_block = second.mass.block(members, members);
    let inverse = invert_blocks(&mass_block, &|k| {
        model.coordinate_name(members[k]).to_string()
    })
    .map_err(|(count, dofs)| AssembleError::CoupledBlockTooLarge {
        count,
        dofs,
        max: MAX_COUPLED_BLOCK,
    })?;
    let first = FirstOrder::of(model, &reduced, &layout, &inverse);
    let outputs = OutputMatrices::of(model, &first, &reduced, &layout);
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
        dofs: model.dof_count(),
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

/// Newton's second law of every coordinate (DOFs, then nodes, whose mass is 0):
/// `M q'' + C q' + K q = Kw w + Cw w' + G u`.
pub(super) struct SecondOrder {
    pub(super) mass: SymMatrix,
    pub(super) damping: SymMatrix,
    pub(super) stiffness: SymMatrix,
    /// Kw, coordinates x roads.
    pub(super) road_stiffness: SymMatrix,
    /// Cw, coordinates x roads.
    pub(super) road_damping: SymMatrix,
    /// G, coordinates x actuators.
    pub(super) actuator: SymMatrix,
}

impl SecondOrder {
    fn of(model: &Model) -> Self {
        let n = model.coordinate_count();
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
            let ga = coefficients(&e.from.kinematics, model);
            let gb = coefficients(&e.to.kinematics, model);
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
            let gu = coefficients(&act.upper.kinematics, model);
            let gl = coefficients(&act.lower.kinematics, model);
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

/// The first-order form over the states of [`Model::state_layout`]: A, Bu, Bw, Bw_rate.
pub(super) struct FirstOrder {
    pub(super) a: SymMatrix,
    pub(super) bu: SymMatrix,
    pub(super) bw: SymMatrix,
    pub(super) bw_rate: SymMatrix,
}

impl FirstOrder {
    fn of(model: &Model, r: &Reduced, layout: &Layout, inverse: &SymMatrix) -> Self {
        let nc = model.coordinate_count();
        let nr = model.roads.len();
        let na = model.actuators.len();
        let ns = layout.states;
        let second = &layout.second_order;
        let mut a = SymMatrix::zeros(ns, ns);
        let mut bu = SymMatrix::zeros(ns, na);
        let mut bw = SymMatrix::zeros(ns, nr);
        let mut bw_rate = SymMatrix::zeros(ns, nr);
        // Row i of M^-1 (over the second-order coordinates) times column j of `source`.
        let product = |source: &SymMatrix, i: usize, j: usize| {
            let mut sum = SymExpr::zero();
            for (k, &ck) in second.iter().enumerate() {
                let (minv, s) = (inverse.get(i, k), source.get(ck, j));
                if !minv.is_zero() && !s.is_zero() {
                    sum = sum.add(&minv.mul(s));
                }
            }
            sum
        };
        for (i, &c) in second.iter().enumerate() {
            let row = layout.velocity[c].expect("a second-order coordinate has a velocity state");
            if let Some(d) = layout.displacement[c] {
                a.set(d, row, SymExpr::one());
            }
            for j in 0..nc {
                if let Some(col) = layout.displacement[j] {
                    a.set(row, col, product(&r.stiffness, i, j).neg());
                }
                if let Some(col) = layout.velocity[j] {
                    a.set(row, col, product(&r.damping, i, j).neg());
                }
            }
            for j in 0..na {
                bu.set(row, j, product(&r.actuator, i, j));
            }
            for j in 0..nr {
                bw.set(row, j, product(&r.road_stiffness, i, j));
                bw_rate.set(row, j, product(&r.road_damping, i, j));
            }
        }
        for v in &r.viscous {
            let row =
                layout.displacement[v.coordinate].expect("a viscous node has a displacement state");
            for j in 0..nc {
                if let Some(col) = layout.displacement[j] {
                    a.set(row, col, v.displacement[j].clone());
                }
                if let Some(col) = layout.velocity[j] {
                    a.set(row, col, v.velocity[j].clone());
                }
            }
            for j in 0..na {
                bu.set(row, j, v.actuator[j].clone());
            }
            for j in 0..nr {
                bw.set(row, j, v.road[j].clone());
                bw_rate.set(row, j, v.road_rate[j].clone());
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
    fn of(model: &Model, first: &FirstOrder, reduced: &Reduced, layout: &Layout) -> Self {
        let nr = model.roads.len();
        let na = model.actuators.len();
        let ns = layout.states;
        let no = model.outputs.len();
        let mut c = SymMatrix::zeros(no, ns);
        let mut du = SymMatrix::zeros(no, na);
        let mut dw = SymMatrix::zeros(no, nr);
        let mut dw_rate = SymMatrix::zeros(no, nr);
        let rows = Rows {
            model,
            layout,
            reduced,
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
    model: &'a Model,
    layout: &'a Layout,
    reduced: &'a Reduced,
    a: &'a SymMatrix,
    bu: &'a SymMatrix,
    bw: &'a SymMatrix,
    bw_rate: &'a SymMatrix,
}

impl Rows<'_> {
    fn empty(&self) -> OutRow {
        OutRow::zero(self.layout.states, self.bu.cols(), self.bw.cols())
    }

    /// Adds state row `row` of the first-order form (A, Bu, Bw, Bw_rate) to `r`.
    fn add_state_row(&self, r: &mut OutRow, row: usize) {
        for (target, source) in [
            (&mut r.c, self.a),
            (&mut r.du, self.bu),
            (&mut r.dw, self.bw),
            (&mut r.dw_rate, self.bw_rate),
        ] {
            for (col, t) in target.iter_mut().enumerate() {
                let s = source.get(row, col);
                if !s.is_zero() {
                    *t = t.add(s);
                }
            }
        }
    }

    /// The coordinate of a place's node, if it is one.
    fn node(&self, p: &Place) -> Option<usize> {
        p.kinematics.node.map(|i| self.model.dof_count() + i)
    }

    fn displacement(&self, p: &Place) -> OutRow {
        let mut r = self.empty();
        for (j, g) in &p.kinematics.dofs {
            let s = self.layout.displacement[*j].expect("a DOF has a displacement state");
            r.c[s] = r.c[s].add(&SymExpr::from_poly(g.clone()));
        }
        if let Some(w) = p.kinematics.road {
            r.dw[w] = SymExpr::one();
        }
        if let Some(c) = self.node(p) {
            if let Some(s) = self.layout.displacement[c] {
                r.c[s] = r.c[s].add(&SymExpr::one());
            } else if let Some(e) = self.reduced.elastic.iter().find(|e| e.coordinate == c) {
                // An elastic node's displacement, from its force balance.
                for (j, g) in e.displacement.iter().enumerate() {
                    if let (Some(s), false) = (self.layout.displacement[j], g.is_zero()) {
                        r.c[s] = r.c[s].add(g);
                    }
                }
                for (j, g) in e.road.iter().enumerate() {
                    r.dw[j] = r.dw[j].add(g);
                }
                for (j, g) in e.actuator.iter().enumerate() {
                    r.du[j] = r.du[j].add(g);
                }
            }
        }
        r
    }

    fn velocity(&self, p: &Place) -> OutRow {
        let mut r = self.empty();
        for (j, g) in &p.kinematics.dofs {
            let s = self.layout.velocity[*j].expect("a DOF has a velocity state");
            r.c[s] = r.c[s].add(&SymExpr::from_poly(g.clone()));
        }
        if let Some(w) = p.kinematics.road {
            r.dw_rate[w] = SymExpr::one();
        }
        if let Some(c) = self.node(p) {
            if let Some(s) = self.layout.velocity[c] {
                r.c[s] = r.c[s].add(&SymExpr::one());
            } else if let Some(s) = self.layout.displacement[c] {
                // A viscous node's velocity is the right-hand side of its state's equation. (An elastic
                // node has no damper, so no element asks for its velocity.)
                self.add_state_row(&mut r, s);
            }
        }
        r
    }

    /// Acceleration of a place: the coefficient-weighted rows of the velocity states' equations.
    fn acceleration(&self, p: &Place) -> OutRow {
        let mut r = self.empty();
        for (j, g) in &p.kinematics.dofs {
            let g = SymExpr::from_poly(g.clone());
            let row = self.layout.velocity[*j].expect("a DOF has a velocity state");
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
        // Only an inertial node has an inerter, so only its acceleration is asked for.
        if let Some(row) = self.node(p).and_then(|c| self.layout.velocity[c]) {
            self.add_state_row(&mut r, row);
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
