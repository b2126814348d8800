//! The validated model: names resolved to indices, kinematics of every place, ready for assembly.

use crate::model::ir::{ElementKind, Expr};
use crate::model::units::Dimension;
use crate::model::{Coefficient, DerivedInfo};
use crate::symbolic::Poly;
use serde::Serialize;

/// A model that passed validation.
#[derive(Debug, Clone)]
pub struct Model {
    /// The model's name.
    pub name: String,
    /// What the model is.
    pub description: Option<String>,
    /// Parameters in declaration order.
    pub parameters: Vec<ParameterInfo>,
    /// Derived parameters (`param NAME = EXPR UNIT`), in declaration order: not set, computed.
    pub derived: Vec<DerivedInfo>,
    /// Bodies in declaration order.
    pub bodies: Vec<BodyInfo>,
    /// Degrees of freedom in state order (each body's heave, then pitch, then roll).
    pub dofs: Vec<Dof>,
    /// Massless nodes, in declaration order; their states follow the DOFs' (see [`Model::state_names`]).
    pub nodes: Vec<NodeInfo>,
    /// Road (prescribed displacement) inputs.
    pub roads: Vec<RoadInfo>,
    /// Springs, dampers, inerters.
    pub elements: Vec<ElementInfo>,
    /// Actuator force inputs.
    pub actuators: Vec<ActuatorInfo>,
    /// Outputs: every DOF's displacement first (named by the DOF), then the declared ones.
    pub outputs: Vec<OutputInfo>,
    /// What elements, DOFs, outputs and actuators are for, as declared by `role` lines.
    pub roles: Roles,
}

/// The declared roles of a model (`role KIND NAME`): what the analyses read instead of guessing.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Roles {
    /// The tyres: springs from a moving place to a road (indices into [`Model::elements`]), in element order.
    pub tyres: Vec<usize>,
    /// The deflections with a travel limit, in declaration order.
    pub travel: Vec<Travel>,
    /// The comfort points: heave DOFs (indices into [`Model::dofs`]), in declaration order.
    pub comfort: Vec<usize>,
    /// The suspension's actuators (indices into [`Model::actuators`]), in actuator order.
    pub suspension: Vec<usize>,
}

/// A deflection with a travel limit (`role travel NAME limit = 25 mm`).
#[derive(Debug, Clone, PartialEq)]
pub struct Travel {
    /// The name the role was given to: an actuator or an output.
    pub name: String,
    /// What deflects.
    pub of: TravelOf,
    /// The largest acceptable absolute deflection, m.
    pub limit: f64,
}

/// What a travel limit applies to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TravelOf {
    /// An actuator's stroke: its upper end's displacement minus its lower end's.
    Actuator(usize),
    /// A deflection output (index into [`Model::outputs`]).
    Output(usize),
}

/// What a parameter is used as, which fixes the values it may take.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// A body's mass: positive.
    Mass,
    /// A moment of inertia: positive.
    Inertia,
    /// A spring stiffness: positive.
    Stiffness,
    /// A damping coefficient: non-negative.
    Damping,
    /// An inerter's inertance: positive.
    Inertance,
    /// A lever arm or length: any finite value.
    Length,
    /// Used in a delay: any finite value (the delay itself must be non-negative).
    Delay,
    /// A factor of a coefficient expression or a derived parameter: any finite value (the expression's
    /// value is checked against its use).
    Factor,
    /// Not used by the model's equations (e.g. a controller gain kept beside the model).
    Unused,
}

impl Role {
    /// Checks a value for this role; the error says what is wrong and how to fix it.
    pub fn check(self, name: &str, value: f64) -> Result<(), String> {
        if !value.is_finite() {
            return Err(format!(
                "parameter `{name}` must be a finite number, found {value}"
            ));
        }
        let (ok, what) = match self {
            Role::Mass => (value > 0.0, "a mass, must be positive"),
            Role::Inertia => (value > 0.0, "a moment of inertia, must be positive"),
            Role::Stiffness => (value > 0.0, "a stiffness, must be positive"),
            Role::Inertance => (value > 0.0, "an inertance, must be positive"),
            Role::Damping => (value >= 0.0, "a damping coefficient, must not be negative"),
            Role::Length | Role::Delay | Role::Factor | Role::Unused => (true, ""),
        };
        if ok {
            Ok(())
        } else {
            Err(format!("parameter `{name}`, {what}; found {value}"))
        }
    }
}

/// A parameter with its default value.
#[derive(Debug, Clone, Serialize)]
pub struct ParameterInfo {
    /// Its symbol.
    pub name: String,
    /// Default value (SI).
    pub value: f64,
    /// Its dimension.
    pub unit: Dimension,
    /// The unit as written.
    pub unit_text: String,
    /// What it is.
    pub description: Option<String>,
    /// What the model uses it as.
    pub role: Role,
}

/// A body and its DOFs.
#[derive(Debug, Clone, Serialize)]
pub struct BodyInfo {
    /// Its name.
    pub name: String,
    /// What it is.
    pub description: Option<String>,
    /// Index of its mass parameter.
    pub mass: usize,
    /// Indices of its DOFs into [`Model::dofs`] (heave first).
    pub dofs: Vec<usize>,
    /// Whether it was declared `rigid`.
    pub rigid: bool,
}

/// What kind of motion a DOF is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DofKind {
    /// Vertical translation, m.
    Heave,
    /// Rotation about the lateral axis, rad, nose up positive.
    Pitch,
    /// Rotation about the longitudinal axis, rad, left side up positive.
    Roll,
}

/// One degree of freedom.
#[derive(Debug, Clone, Serialize)]
pub struct Dof {
    /// Its name, e.g. `z1`.
    pub name: String,
    /// Index of its body.
    pub body: usize,
    /// Heave, pitch or roll.
    pub kind: DofKind,
    /// Index of its inertia parameter (the mass for heave).
    pub inertia: usize,
}

/// How the equations treat a massless node, fixed by the kinds of element that meet at it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NodeOrder {
    /// An inerter meets at it: a second-order coordinate, its inertia from the inerters. Its states are
    /// its displacement and velocity, or its velocity alone when no spring meets at it (its displacement
    /// then enters no force).
    Inertial {
        /// Whether a spring meets at it, so that its displacement is a state.
        sprung: bool,
    },
    /// Dampers and springs meet at it, no inerter: one first-order state, its displacement.
    Viscous,
    /// Only springs meet at it: no state, eliminated exactly from the stiffness.
    Elastic,
}

/// A massless node.
#[derive(Debug, Clone, Serialize)]
pub struct NodeInfo {
    /// Its name.
    pub name: String,
    /// What it is.
    pub description: Option<String>,
    /// How the equations treat it.
    pub order: NodeOrder,
}

impl NodeInfo {
    /// Whether its displacement is a state.
    pub fn has_displacement_state(&self) -> bool {
        matches!(
            self.order,
            NodeOrder::Inertial { sprung: true } | NodeOrder::Viscous
        )
    }

    /// Whether its velocity is a state.
    pub fn has_velocity_state(&self) -> bool {
        matches!(self.order, NodeOrder::Inertial { .. })
    }
}

/// What one state of the state vector is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StateKind {
    /// The displacement of coordinate `usize` (a DOF's index, or the DOF count plus a node's index).
    Displacement(usize),
    /// The velocity of coordinate `usize`.
    Velocity(usize),
}

/// A road input channel.
#[derive(Debug, Clone, Serialize)]
pub struct RoadInfo {
    /// Its name.
    pub name: String,
    /// What it is.
    pub description: Option<String>,
    /// Its delay against the road profile (s), if any.
    #[serde(skip)]
    pub delay: Option<Expr>,
    /// The wheel track it follows.
    pub track: Track,
}

/// The two wheel tracks of a road; a car's left and right wheels may see different profiles.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Track {
    /// The left track (and the only one of a quarter or half car).
    #[default]
    Left,
    /// The right track.
    Right,
}

/// The vertical displacement of a place as a linear combination of DOFs and at most one road channel,
/// or a node's own displacement.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Kinematics {
    /// (DOF index, coefficient) pairs; coefficients are polynomials in lever-arm parameters.
    pub dofs: Vec<(usize, Poly)>,
    /// The road channel the place follows, if it is a road.
    pub road: Option<usize>,
    /// The node the place is (index into [`Model::nodes`]), if it is one.
    pub node: Option<usize>,
}

impl Kinematics {
    /// The coefficient of DOF `j` (zero when absent).
    pub fn coefficient(&self, j: usize) -> Poly {
        self.dofs
            .iter()
            .find(|(d, _)| *d == j)
            .map(|(_, c)| c.clone())
            .unwrap_or_default()
    }

    /// The coefficients over all `n` DOFs.
    pub fn dense(&self, n: usize) -> Vec<Poly> {
        (0..n).map(|j| self.coefficient(j)).collect()
    }

    /// Whether the place moves with no DOF and is no node (ground or a road).
    pub fn is_fixed(&self) -> bool {
        self.dofs.is_empty() && self.node.is_none()
    }

    /// The coefficient of coordinate `c`: a DOF's below `dofs`, a node's (`dofs` plus its index) above.
    pub fn coordinate(&self, c: usize, dofs: usize) -> Poly {
        if c < dofs {
            self.coefficient(c)
        } else if self.node == Some(c - dofs) {
            Poly::one()
        } else {
            Poly::zero()
        }
    }
}

/// A resolved place: a body's reference point, a point on a body, a road or the ground.
#[derive(Debug, Clone, PartialEq)]
pub struct Place {
    /// The name it was referred to by.
    pub name: String,
    /// Its vertical displacement.
    pub kinematics: Kinematics,
}

/// A resolved element.
#[derive(Debug, Clone)]
pub struct ElementInfo {
    /// Spring, damper or inerter.
    pub kind: ElementKind,
    /// Its name.
    pub name: String,
    /// Its coefficient, an expression of the parameters.
    pub coefficient: Coefficient,
    /// First end.
    pub from: Place,
    /// Second end.
    pub to: Place,
    /// What it is.
    pub description: Option<String>,
}

/// A resolved actuator.
#[derive(Debug, Clone)]
pub struct ActuatorInfo {
    /// Its name (the control input's name).
    pub name: String,
    /// The end receiving -f.
    pub upper: Place,
    /// The end receiving +f.
    pub lower: Place,
    /// What it is.
    pub description: Option<String>,
}

/// What an output measures, resolved.
#[derive(Debug, Clone)]
pub enum Measure {
    /// Vertical displacement of a place.
    Displacement(Place),
    /// Vertical velocity of a place.
    Velocity(Place),
    /// Vertical acceleration of a place.
    Acceleration(Place),
    /// First place's displacement minus the second's.
    Deflection(Place, Place),
    /// Force of an element on its first end (index into [`Model::elements`]).
    ElementForce(usize),
    /// An actuator's force (index into [`Model::actuators`]).
    ActuatorForce(usize),
}

/// A named output.
#[derive(Debug, Clone)]
pub struct OutputInfo {
    /// Its name.
    pub name: String,
    /// What it is.
    pub description: Option<String>,
    /// What it measures.
    pub measure: Measure,
}

/// A tyre: a spring from a body to a road, and the dampers alongside it (from the same place on the body
/// to the same road channel).
#[derive(Debug, Clone)]
pub struct Tyre<'m> {
    /// Index of the spring into [`Model::elements`].
    pub spring: usize,
    /// The spring's end on the body.
    pub body: &'m Place,
    /// The road channel of the spring's other end.
    pub road: usize,
    /// Indices into [`Model::elements`] of the dampers alongside the spring, in element order.
    pub dampers: Vec<usize>,
}

impl Tyre<'_> {
    /// The tyre's damping at parameter values `values` (declaration order): its dampers' coefficients
    /// summed in element order (0 without a damper).
    pub fn damping(&self, model: &Model, values: &[f64]) -> f64 {
        self.dampers
            .iter()
            .map(|&d| model.elements[d].coefficient.value(values))
            .sum()
    }
}

impl Model {
    /// Number of DOFs.
    pub fn dof_count(&self) -> usize {
        self.dofs.len()
    }

    /// Number of coordinates: the DOFs, then the nodes.
    pub fn coordinate_count(&self) -> usize {
        self.dofs.len() + self.nodes.len()
    }

    /// What each state is, in state order: every DOF's displacement and velocity; then the nodes with
    /// both (inertial nodes a spring meets), in declaration order; then the nodes with one (a viscous
    /// node's displacement, the velocity of an inertial node no spring meets), in declaration order. An
    /// elastic node has none.
    pub fn state_layout(&self) -> Vec<StateKind> {
        let n = self.dofs.len();
        let mut out: Vec<StateKind> = (0..n)
            .flat_map(|j| [StateKind::Displacement(j), StateKind::Velocity(j)])
            .collect();
        // The nodes with both states first, so that every pair (q, q_dot) precedes the single states.
        for (i, node) in self.nodes.iter().enumerate() {
            if node.has_displacement_state() && node.has_velocity_state() {
                out.extend([StateKind::Displacement(n + i), StateKind::Velocity(n + i)]);
            }
        }
        for (i, node) in self.nodes.iter().enumerate() {
            if node.has_displacement_state() != node.has_velocity_state() {
                out.push(match node.has_displacement_state() {
                    true => StateKind::Displacement(n + i),
                    false => StateKind::Velocity(n + i),
                });
            }
        }
        out
    }

    /// Number of states: two per DOF, then one or two per inertial or viscous node.
    pub fn state_count(&self) -> usize {
        self.state_layout().len()
    }

    /// The name of coordinate `c`: a DOF's or a node's.
    pub fn coordinate_name(&self, c: usize) -> &str {
        match self.dofs.get(c) {
            Some(d) => &d.name,
            None => &self.nodes[c - self.dofs.len()].name,
        }
    }

    /// State names in order: `z1`, `z1_dot`, `z2`, ..., then the nodes' (`top`, `top_dot`).
    pub fn state_names(&self) -> Vec<String> {
        self.state_layout()
            .into_iter()
            .map(|s| match s {
                StateKind::Displacement(c) => self.coordinate_name(c).to_string(),
                StateKind::Velocity(c) => format!("{}_dot", self.coordinate_name(c)),
            })
            .collect()
    }

    /// What each state is, in words, in state order: `displacement of DOF zs`, `displacement of node
    /// top (first-order)`.
    pub fn state_descriptions(&self) -> Vec<String> {
        let n = self.dofs.len();
        self.state_layout()
            .into_iter()
            .map(|s| match s {
                StateKind::Displacement(c) if c < n => {
                    format!("displacement of DOF {}", self.dofs[c].name)
                }
                StateKind::Velocity(c) if c < n => format!("velocity of DOF {}", self.dofs[c].name),
                StateKind::Displacement(c) => {
                    let node = &self.nodes[c - n];
                    match node.order {
                        NodeOrder::Viscous => {
                            format!("displacement of node {} (first-order)", node.name)
                        }
                        _ => format!("displacement of node {}", node.name),
                    }
                }
                StateKind::Velocity(c) => {
                    let node = &self.nodes[c - n];
                    match node.order {
                        NodeOrder::Inertial { sprung: false } => {
                            format!("velocity of node {} (first-order)", node.name)
                        }
                        _ => format!("velocity of node {}", node.name),
                    }
                }
            })
            .collect()
    }

    /// Index of a node by name.
    pub fn node_index(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|d| d.name == name)
    }

    /// Index of a parameter by name.
    pub fn parameter_index(&self, name: &str) -> Option<usize> {
        self.parameters.iter().position(|p| p.name == name)
    }

    /// Index of a DOF by name.
    pub fn dof_index(&self, name: &str) -> Option<usize> {
        self.dofs.iter().position(|d| d.name == name)
    }

    /// Index of an output by name.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|o| o.name == name)
    }

    /// The comfort points' DOF names, in declaration order (`role comfort`).
    pub fn comfort_points(&self) -> Vec<&str> {
        self.roles
            .comfort
            .iter()
            .map(|&j| self.dofs[j].name.as_str())
            .collect()
    }

    /// The tightest declared travel limit, m (`role travel ... limit = ...`), if any.
    pub fn travel_limit(&self) -> Option<f64> {
        self.roles.travel.iter().map(|t| t.limit).reduce(f64::min)
    }

    /// Default parameter values, in declaration order.
    pub fn default_values(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.value).collect()
    }

    /// Total mass of all bodies at the given parameter values.
    pub fn total_mass(&self, values: &[f64]) -> f64 {
        self.bodies.iter().map(|b| values[b.mass]).sum()
    }

    /// The tyres, in element order: the springs declared `role tyre` (each from a place that moves with
    /// some DOF to a road), with the dampers between the same two places. None without a tyre role.
    pub fn tyres(&self) -> Vec<Tyre<'_>> {
        let mut out = Vec::new();
        for (spring, e) in self.elements.iter().enumerate() {
            if e.kind != ElementKind::Spring || !self.roles.tyres.contains(&spring) {
                continue;
            }
            let (body, road) = match (e.from.kinematics.road, e.to.kinematics.road) {
                (None, Some(r)) => (&e.from, r),
                (Some(r), None) => (&e.to, r),
                _ => continue,
            };
            if body.kinematics.is_fixed() || body.kinematics.node.is_some() {
                continue;
            }
            let dampers = self
                .elements
                .iter()
                .enumerate()
                .filter(|(_, d)| {
                    d.kind == ElementKind::Damper
                        && ((d.from.kinematics == body.kinematics
                            && d.to.kinematics.road == Some(road))
                            || (d.to.kinematics == body.kinematics
                                && d.from.kinematics.road == Some(road)))
                })
                .map(|(i, _)| i)
                .collect();
            out.push(Tyre {
                spring,
                body,
                road,
                dampers,
            });
        }
        out
    }
}
