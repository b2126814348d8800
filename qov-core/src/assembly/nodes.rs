//! Massless nodes in the assembly: the state layout, the exact elimination of elastic nodes (springs
//! only: the Schur complement of their stiffness), the exact solution for viscous nodes' velocities
//! (dampers and springs: one first-order state each), and the block inverses both need.

use super::symbolic::{AssembleError, MAX_COUPLED_BLOCK, SecondOrder, SymMatrix};
use crate::model::{Model, NodeOrder, StateKind};
use crate::symbolic::{Poly, SymExpr};

/// Where each coordinate's displacement and velocity sit in the state vector.
pub(crate) struct Layout {
    /// The number of states.
    pub(crate) states: usize,
    /// Each coordinate's displacement state, if it has one.
    pub(crate) displacement: Vec<Option<usize>>,
    /// Each coordinate's velocity state, if it has one.
    pub(crate) velocity: Vec<Option<usize>>,
    /// The second-order coordinates (DOFs and inertial nodes), in coordinate order.
    pub(crate) second_order: Vec<usize>,
    /// The viscous nodes' coordinates.
    pub(crate) viscous: Vec<usize>,
    /// The elastic nodes' coordinates.
    pub(crate) elastic: Vec<usize>,
}

impl Layout {
    pub(crate) fn of(model: &Model) -> Self {
        let nc = model.coordinate_count();
        let nd = model.dof_count();
        let states = model.state_layout();
        let mut displacement = vec![None; nc];
        let mut velocity = vec![None; nc];
        for (s, kind) in states.iter().enumerate() {
            match *kind {
                StateKind::Displacement(c) => displacement[c] = Some(s),
                StateKind::Velocity(c) => velocity[c] = Some(s),
            }
        }
        let of = |f: &dyn Fn(NodeOrder) -> bool| -> Vec<usize> {
            (0..model.nodes.len())
                .filter(|&i| f(model.nodes[i].order))
                .map(|i| nd + i)
                .collect()
        };
        let mut second_order: Vec<usize> = (0..nd).collect();
        second_order.extend(of(&|o| matches!(o, NodeOrder::Inertial { .. })));
        Layout {
            states: states.len(),
            displacement,
            velocity,
            second_order,
            viscous: of(&|o| o == NodeOrder::Viscous),
            elastic: of(&|o| o == NodeOrder::Elastic),
        }
    }
}

/// An elastic node's displacement from its force balance: `q_node = displacement . q + road . w + actuator . u`.
pub(crate) struct ElasticNode {
    /// Its coordinate.
    pub(crate) coordinate: usize,
    /// Coefficients over the coordinates.
    pub(crate) displacement: Vec<SymExpr>,
    /// Coefficients over the roads.
    pub(crate) road: Vec<SymExpr>,
    /// Coefficients over the actuators.
    pub(crate) actuator: Vec<SymExpr>,
}

/// A viscous node's velocity from its force balance:
/// `q_node' = displacement . q + velocity . q' + road . w + road_rate . w' + actuator . u`.
pub(crate) struct ViscousNode {
    /// Its coordinate.
    pub(crate) coordinate: usize,
    /// Coefficients over the coordinates' displacements.
    pub(crate) displacement: Vec<SymExpr>,
    /// Coefficients over the second-order coordinates' velocities (zero elsewhere).
    pub(crate) velocity: Vec<SymExpr>,
    /// Coefficients over the roads.
    pub(crate) road: Vec<SymExpr>,
    /// Coefficients over the road rates.
    pub(crate) road_rate: Vec<SymExpr>,
    /// Coefficients over the actuators.
    pub(crate) actuator: Vec<SymExpr>,
}

/// The second-order coordinates' equations once the nodes without inertia are solved for:
/// `M q'' + C q' + K q = Kw w + Cw w' + G u` over the second-order rows, where K's columns cover every
/// coordinate with a displacement state and C's the second-order ones.
pub(crate) struct Reduced {
    pub(crate) damping: SymMatrix,
    pub(crate) stiffness: SymMatrix,
    pub(crate) road_stiffness: SymMatrix,
    pub(crate) road_damping: SymMatrix,
    pub(crate) actuator: SymMatrix,
    /// The elastic nodes, eliminated.
    pub(crate) elastic: Vec<ElasticNode>,
    /// The viscous nodes, one first-order state each.
    pub(crate) viscous: Vec<ViscousNode>,
}

/// `sum_k a[k] * b[k]`, skipping zeros.
fn dot<'a>(pairs: impl Iterator<Item = (&'a SymExpr, &'a SymExpr)>) -> SymExpr {
    let mut sum = SymExpr::zero();
    for (a, b) in pairs {
        if !a.is_zero() && !b.is_zero() {
            sum = sum.add(&a.mul(b));
        }
    }
    sum
}

impl Reduced {
    pub(crate) fn of(
        model: &Model,
        second: &SecondOrder,
        layout: &Layout,
    ) -> Result<Self, AssembleError> {
        let nc = model.coordinate_count();
        let nr = model.roads.len();
        let na = model.actuators.len();
        let name = |c: usize| model.coordinate_name(c).to_string();
        let too_large = |elements: &'static str| {
            move |(count, nodes): (usize, String)| AssembleError::NodeBlockTooLarge {
                count,
                nodes,
                elements,
                max: MAX_COUPLED_BLOCK,
            }
        };
        let mut stiffness = second.stiffness.clone();
        let mut road_stiffness = second.road_stiffness.clone();
        let mut actuator = second.actuator.clone();
        let mut elastic = Vec::new();
        let el = &layout.elastic;
        if !el.is_empty() {
            // K_AA q_A + K_AR q_R = Kw_A w + G_A u gives q_A = -K_AA^-1 K_AR q_R + K_AA^-1 (Kw_A w + G_A u).
            let inverse = invert_blocks(&stiffness.block(el, el), &|k| name(el[k]))
                .map_err(too_large("springs"))?;
            for (i, &a) in el.iter().enumerate() {
                let row = |m: &SymMatrix, j: usize| {
                    dot((0..el.len()).map(|k| (inverse.get(i, k), m.get(el[k], j))))
                };
                elastic.push(ElasticNode {
                    coordinate: a,
                    displacement: (0..nc)
                        .map(|j| match el.contains(&j) {
                            true => SymExpr::zero(),
                            false => row(&stiffness, j).neg(),
                        })
                        .collect(),
                    road: (0..nr).map(|j| row(&road_stiffness, j)).collect(),
                    actuator: (0..na).map(|j| row(&actuator, j)).collect(),
                });
            }
            // The other rows: K_RR + K_RA P, Kw_R - K_RA Kw_A', G_R - K_RA G_A' (the Schur complement).
            let (k0, w0, g0) = (stiffness.clone(), road_stiffness.clone(), actuator.clone());
            for r in (0..nc).filter(|r| !el.contains(r)) {
                let coupling: Vec<(&SymExpr, &ElasticNode)> = el
                    .iter()
                    .zip(&elastic)
                    .map(|(&a, e)| (k0.get(r, a), e))
                    .filter(|(k, _)| !k.is_zero())
                    .collect();
                if coupling.is_empty() {
                    continue;
                }
                for j in (0..nc).filter(|j| !el.contains(j)) {
                    let t = dot(coupling.iter().map(|(k, e)| (*k, &e.displacement[j])));
                    stiffness.set(r, j, k0.get(r, j).add(&t));
                }
                for j in 0..nr {
                    let t = dot(coupling.iter().map(|(k, e)| (*k, &e.road[j])));
                    road_stiffness.set(r, j, w0.get(r, j).sub(&t));
                }
                for j in 0..na {
                    let t = dot(coupling.iter().map(|(k, e)| (*k, &e.actuator[j])));
                    actuator.set(r, j, g0.get(r, j).sub(&t));
                }
            }
            for &a in el {
                for j in 0..nc {
                    stiffness.set(a, j, SymExpr::zero());
                    stiffness.set(j, a, SymExpr::zero());
                }
            }
        }
        let mut damping = second.damping.clone();
        let mut road_damping = second.road_damping.clone();
        let mut viscous = Vec::new();
        let vi = &layout.viscous;
        if !vi.is_empty() {
            // C_FS v_S + C_FF v_F + K_F q = Kw_F w + Cw_F w' + G_F u, solved for v_F.
            let inverse = invert_blocks(&damping.block(vi, vi), &|k| name(vi[k]))
                .map_err(too_large("dampers"))?;
            for (i, &f) in vi.iter().enumerate() {
                let row = |m: &SymMatrix, j: usize| {
                    dot((0..vi.len()).map(|k| (inverse.get(i, k), m.get(vi[k], j))))
                };
                viscous.push(ViscousNode {
                    coordinate: f,
                    displacement: (0..nc).map(|j| row(&stiffness, j).neg()).collect(),
                    velocity: (0..nc)
                        .map(|j| match vi.contains(&j) {
                            true => SymExpr::zero(),
                            false => row(&damping, j).neg(),
                        })
                        .collect(),
                    road: (0..nr).map(|j| row(&road_stiffness, j)).collect(),
                    road_rate: (0..nr).map(|j| row(&road_damping, j)).collect(),
                    actuator: (0..na).map(|j| row(&actuator, j)).collect(),
                });
            }
            // The second-order rows with C_SF v_F substituted.
            let (c0, k0, w0, r0, g0) = (
                damping.clone(),
                stiffness.clone(),
                road_stiffness.clone(),
                road_damping.clone(),
                actuator.clone(),
            );
            for &s in &layout.second_order {
                let coupling: Vec<(&SymExpr, &ViscousNode)> = vi
                    .iter()
                    .zip(&viscous)
                    .map(|(&f, v)| (c0.get(s, f), v))
                    .filter(|(c, _)| !c.is_zero())
                    .collect();
                if coupling.is_empty() {
                    continue;
                }
                for j in 0..nc {
                    let t = dot(coupling.iter().map(|(c, v)| (*c, &v.displacement[j])));
                    stiffness.set(s, j, k0.get(s, j).add(&t));
                    let t = dot(coupling.iter().map(|(c, v)| (*c, &v.velocity[j])));
                    damping.set(s, j, c0.get(s, j).add(&t));
                }
                for j in 0..nr {
                    let t = dot(coupling.iter().map(|(c, v)| (*c, &v.road[j])));
                    road_stiffness.set(s, j, w0.get(s, j).sub(&t));
                    let t = dot(coupling.iter().map(|(c, v)| (*c, &v.road_rate[j])));
                    road_damping.set(s, j, r0.get(s, j).sub(&t));
                }
                for j in 0..na {
                    let t = dot(coupling.iter().map(|(c, v)| (*c, &v.actuator[j])));
                    actuator.set(s, j, g0.get(s, j).sub(&t));
                }
            }
            for &f in vi {
                for j in 0..nc {
                    damping.set(j, f, SymExpr::zero());
                }
            }
        }
        Ok(Reduced {
            damping,
            stiffness,
            road_stiffness,
            road_damping,
            actuator,
            elastic,
            viscous,
        })
    }
}

/// Inverts a symmetric matrix block by block of coupled entries: a single entry gives its reciprocal,
/// a coupled block adj/det. An error gives the size and the names of a block larger than
/// [`MAX_COUPLED_BLOCK`].
pub(crate) fn invert_blocks(
    m: &SymMatrix,
    name: &dyn Fn(usize) -> String,
) -> Result<SymMatrix, (usize, String)> {
    let n = m.rows();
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
                if *b == usize::MAX && !m.get(i, j).is_zero() {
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
            let names: Vec<String> = members.iter().map(|&j| name(j)).collect();
            return Err((members.len(), names.join(", ")));
        }
        let polynomial = members
            .iter()
            .all(|&i| members.iter().all(|&j| m.get(i, j).denominator().is_one()));
        let entries: Vec<Vec<SymExpr>> = members
            .iter()
            .map(|&i| members.iter().map(|&j| m.get(i, j).clone()).collect())
            .collect();
        let size = members.len();
        let minor = |bi: usize, bj: usize| -> Vec<Vec<SymExpr>> {
            (0..size)
                .filter(|&r| r != bj)
                .map(|r| {
                    (0..size)
                        .filter(|&c| c != bi)
                        .map(|c| entries[r][c].clone())
                        .collect()
                })
                .collect()
        };
        if polynomial {
            // Exact polynomials throughout, one quotient per entry.
            let to_poly = |rows: &[Vec<SymExpr>]| -> Vec<Vec<Poly>> {
                rows.iter()
                    .map(|r| r.iter().map(|e| e.numerator().clone()).collect())
                    .collect()
            };
            let det = determinant(&to_poly(&entries));
            for (bi, &i) in members.iter().enumerate() {
                for (bj, &j) in members.iter().enumerate() {
                    // inverse[i][j] = cofactor[j][i] / det
                    let mut cof = determinant(&to_poly(&minor(bi, bj)));
                    if (bi + bj) % 2 == 1 {
                        cof = cof.neg();
                    }
                    inverse.set(i, j, SymExpr::ratio(cof, det.clone()));
                }
            }
        } else {
            // Entries that are quotients themselves (coefficient expressions with a denominator).
            let det = determinant(&entries);
            for (bi, &i) in members.iter().enumerate() {
                for (bj, &j) in members.iter().enumerate() {
                    let mut cof = determinant(&minor(bi, bj));
                    if (bi + bj) % 2 == 1 {
                        cof = cof.neg();
                    }
                    let quotient = SymExpr::ratio(
                        cof.numerator().mul(det.denominator()),
                        cof.denominator().mul(det.numerator()),
                    );
                    inverse.set(i, j, quotient);
                }
            }
        }
    }
    Ok(inverse)
}

/// What a block's determinant is taken over: polynomials, or quotients of them.
trait Entry: Clone {
    fn zero() -> Self;
    fn one() -> Self;
    fn is_zero(&self) -> bool;
    fn add(&self, other: &Self) -> Self;
    fn sub(&self, other: &Self) -> Self;
    fn mul(&self, other: &Self) -> Self;
}

macro_rules! entry {
    ($t:ty) => {
        impl Entry for $t {
            fn zero() -> Self {
                <$t>::zero()
            }
            fn one() -> Self {
                <$t>::one()
            }
            fn is_zero(&self) -> bool {
                <$t>::is_zero(self)
            }
            fn add(&self, other: &Self) -> Self {
                <$t>::add(self, other)
            }
            fn sub(&self, other: &Self) -> Self {
                <$t>::sub(self, other)
            }
            fn mul(&self, other: &Self) -> Self {
                <$t>::mul(self, other)
            }
        }
    };
}
entry!(Poly);
entry!(SymExpr);

/// Determinant by Laplace expansion along the first row (blocks are small).
fn determinant<T: Entry>(m: &[Vec<T>]) -> T {
    match m.len() {
        0 => T::one(),
        1 => m[0][0].clone(),
        n => {
            let mut det = T::zero();
            for c in 0..n {
                if m[0][c].is_zero() {
                    continue;
                }
                let minor: Vec<Vec<T>> = m[1..]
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
