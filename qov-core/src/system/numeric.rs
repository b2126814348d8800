//! Numeric evaluation: a parameter set substituted into the symbolic system gives numeric matrices, and
//! the one check of their numbers ([`NumericSystem::check`]) that every numeric routine runs before it
//! iterates on them.
//!
//! The check refuses an entry that is not a finite number, and a nonzero entry whose magnitude is outside
//! [[`MIN_ENTRY`], [`MAX_ENTRY`]]: beyond the upper end the squares and products that eigenvalue
//! iterations, balancing, matrix exponentials and RK4's step check form overflow f64 (and an iteration on
//! them may not end); below the lower end an entry is lost in the rounding of any entry of a physical
//! model (a mass of 1e308 kg next to one of 40 kg). Physical models are far inside: their entries are
//! stiffness or damping over mass, lever arms and their ratios, 1e-10 to 1e15 in SI units.

use crate::assembly::{SymMatrix, SymbolicSystem};
use crate::model::ParameterSet;
use nalgebra::{Complex, DMatrix};

/// The largest magnitude of a matrix entry the numeric routines take (see the module's documentation).
pub const MAX_ENTRY: f64 = 1e100;

/// The smallest magnitude of a nonzero matrix entry the numeric routines take.
pub const MIN_ENTRY: f64 = 1e-100;

/// What is wrong with a matrix entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EntryFault {
    /// NaN or infinite.
    NonFinite,
    /// Magnitude above [`MAX_ENTRY`].
    TooLarge,
    /// Nonzero magnitude below [`MIN_ENTRY`].
    TooSmall,
}

impl EntryFault {
    fn describe(self) -> String {
        match self {
            EntryFault::NonFinite => "which is not a finite number".to_string(),
            EntryFault::TooLarge => format!(
                "whose magnitude is above {MAX_ENTRY:e}, the largest the numeric routines take (their products of entries would overflow f64)"
            ),
            EntryFault::TooSmall => format!(
                "whose magnitude is below {MIN_ENTRY:e}, the smallest nonzero one the numeric routines take (it is lost in the rounding of the other entries)"
            ),
        }
    }
}

/// Why the numbers of a state space cannot be computed with.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NumericError {
    /// A matrix entry is not finite or out of range.
    #[error(
        "the matrix {matrix} has the entry {matrix}[{row}, {column}] = {} (at ({}, {}), counted from 0), {}; {}",
        number(*value),
        at.0,
        at.1,
        fault.describe(),
        parameters_hint(parameters, *fault)
    )]
    Entry {
        /// The matrix: `A`, `Bu`, `Bw`, `Bw_rate`, `C`, `Du`, `Dw`, `Dw_rate`.
        matrix: &'static str,
        /// The row's name (a state or an output).
        row: String,
        /// The column's name (a state or an input).
        column: String,
        /// (row, column), counted from 0.
        at: (usize, usize),
        /// The entry.
        value: f64,
        /// What is wrong with it.
        fault: EntryFault,
        /// The parameters the entry depends on, with their values (empty when not known).
        parameters: Vec<(String, f64)>,
    },
    /// An iterative routine did not converge within its iteration bound.
    #[error(
        "{routine} did not converge within {iterations} iterations for a {size} x {size} matrix; check the parameter values"
    )]
    NoConvergence {
        /// What iterated.
        routine: &'static str,
        /// The matrix size.
        size: usize,
        /// The bound.
        iterations: usize,
    },
    /// The passive plant has a growing mode.
    #[error(
        "the passive plant is not stable at these parameter values: its mode with eigenvalue {} 1/s, on DOF `{dof}`, grows (Re > {tolerance:.3e} 1/s, the tolerance of A's rounding); masses, springs and dampers of positive value cannot give one, so the values span more orders of magnitude than f64 resolves: bring the parameters acting on `{dof}` closer to the others",
        complex(eigenvalue)
    )]
    Unstable {
        /// The eigenvalue, 1/s.
        eigenvalue: Complex<f64>,
        /// The DOF with the mode's largest displacement.
        dof: String,
        /// The tolerance on the real part, 1/s.
        tolerance: f64,
    },
    /// A mode of the passive plant is below the resolution of A's eigenvalues.
    #[error(
        "the mode on DOF `{dof}` is not resolved at these parameter values: its eigenvalue {} 1/s is within {resolution:.3e} 1/s of zero, the rounding of A's eigenvalues (A's entries span more orders of magnitude than f64 resolves); bring the parameters acting on `{dof}` closer to the others",
        complex(eigenvalue)
    )]
    Unresolved {
        /// The eigenvalue as computed, 1/s.
        eigenvalue: Complex<f64>,
        /// The DOF with the mode's largest displacement.
        dof: String,
        /// The resolution, 1/s.
        resolution: f64,
    },
}

/// A value as a person writes it: plainly in the usual range, in exponent form outside it.
fn number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-3..1e7).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn complex(z: &Complex<f64>) -> String {
    let sign = if z.im >= 0.0 { '+' } else { '-' };
    format!("{:.6e} {sign} {:.6e}i", z.re, z.im.abs())
}

fn parameters_hint(parameters: &[(String, f64)], fault: EntryFault) -> String {
    if parameters.is_empty() {
        return "check the parameter values".to_string();
    }
    let list = parameters
        .iter()
        .map(|(n, v)| format!("{n} = {}", number(*v)))
        .collect::<Vec<_>>()
        .join(", ");
    let fix = match (fault, parameters.len()) {
        (_, 1) => "change its value",
        _ => "change their values so that they span fewer orders of magnitude",
    };
    format!("it depends on {list}: {fix}")
}

/// Checks every entry of `m` (see [`NumericSystem::check`]); `rows` and `columns` name its rows and
/// columns (indices are shown where a name is missing).
pub fn check_matrix(
    matrix: &'static str,
    m: &DMatrix<f64>,
    rows: &[String],
    columns: &[String],
) -> Result<(), NumericError> {
    check_entries(matrix, m, rows, columns, true)
}

/// Checks that every entry of `m` is a finite number (the least any iteration on it needs; the range
/// of [`check_matrix`] is the pipeline's).
pub fn check_finite(
    matrix: &'static str,
    m: &DMatrix<f64>,
    rows: &[String],
    columns: &[String],
) -> Result<(), NumericError> {
    check_entries(matrix, m, rows, columns, false)
}

fn check_entries(
    matrix: &'static str,
    m: &DMatrix<f64>,
    rows: &[String],
    columns: &[String],
    range: bool,
) -> Result<(), NumericError> {
    for c in 0..m.ncols() {
        for r in 0..m.nrows() {
            let value = m[(r, c)];
            let fault = if !value.is_finite() {
                EntryFault::NonFinite
            } else if range && value.abs() > MAX_ENTRY {
                EntryFault::TooLarge
            } else if range && value != 0.0 && value.abs() < MIN_ENTRY {
                EntryFault::TooSmall
            } else {
                continue;
            };
            let name =
                |names: &[String], i: usize| names.get(i).cloned().unwrap_or_else(|| i.to_string());
            return Err(NumericError::Entry {
                matrix,
                row: name(rows, r),
                column: name(columns, c),
                at: (r, c),
                value,
                fault,
                parameters: Vec::new(),
            });
        }
    }
    Ok(())
}

/// The numeric state space x' = A x + Bu u + Bw w + Bw_rate w', y = C x + Du u + Dw w + Dw_rate w'.
#[derive(Debug, Clone)]
pub struct NumericSystem {
    /// State names.
    pub states: Vec<String>,
    /// Control input names.
    pub controls: Vec<String>,
    /// Road input names.
    pub roads: Vec<String>,
    /// Output names.
    pub outputs: Vec<String>,
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Control input matrix.
    pub bu: DMatrix<f64>,
    /// Road displacement input matrix.
    pub bw: DMatrix<f64>,
    /// Road velocity input matrix.
    pub bw_rate: DMatrix<f64>,
    /// Output matrix.
    pub c: DMatrix<f64>,
    /// Control feedthrough.
    pub du: DMatrix<f64>,
    /// Road displacement feedthrough.
    pub dw: DMatrix<f64>,
    /// Road velocity feedthrough.
    pub dw_rate: DMatrix<f64>,
}

impl NumericSystem {
    /// Substitutes a parameter set into a symbolic system.
    pub fn new(system: &SymbolicSystem, params: &ParameterSet) -> Self {
        let value = params.lookup();
        let ev = |m: &SymMatrix| m.evaluate(&value);
        NumericSystem {
            states: system.states.clone(),
            controls: system.controls.clone(),
            roads: system.roads.clone(),
            outputs: system.outputs.clone(),
            a: ev(&system.a),
            bu: ev(&system.bu),
            bw: ev(&system.bw),
            bw_rate: ev(&system.bw_rate),
            c: ev(&system.c),
            du: ev(&system.du),
            dw: ev(&system.dw),
            dw_rate: ev(&system.dw_rate),
        }
    }

    /// Substitutes a parameter set into a symbolic system and checks the numbers
    /// ([`NumericSystem::check`]); an error names the entry and the parameters it depends on.
    pub fn checked(system: &SymbolicSystem, params: &ParameterSet) -> Result<Self, NumericError> {
        let numeric = Self::new(system, params);
        numeric
            .check()
            .map_err(|e| e.with_parameters(system, params))?;
        Ok(numeric)
    }

    /// The one check of the numbers every numeric routine runs first: each entry of every matrix is a
    /// finite number, and zero or of a magnitude within [[`MIN_ENTRY`], [`MAX_ENTRY`]].
    pub fn check(&self) -> Result<(), NumericError> {
        let inputs = self.inputs();
        let (controls, roads) = inputs.split_at(self.controls.len());
        let (s, o) = (&self.states, &self.outputs);
        check_matrix("A", &self.a, s, s)?;
        check_matrix("Bu", &self.bu, s, controls)?;
        check_matrix("Bw", &self.bw, s, roads)?;
        check_matrix("Bw_rate", &self.bw_rate, s, roads)?;
        check_matrix("C", &self.c, o, s)?;
        check_matrix("Du", &self.du, o, controls)?;
        check_matrix("Dw", &self.dw, o, roads)?;
        check_matrix("Dw_rate", &self.dw_rate, o, roads)
    }

    /// B = [Bu | Bw]: all inputs, controls first, then roads.
    pub fn b(&self) -> DMatrix<f64> {
        hcat(&self.bu, &self.bw)
    }

    /// D = [Du | Dw]: all inputs, controls first, then roads.
    pub fn d(&self) -> DMatrix<f64> {
        hcat(&self.du, &self.dw)
    }

    /// Input names in the column order of [`NumericSystem::b`] and [`NumericSystem::d`].
    pub fn inputs(&self) -> Vec<String> {
        self.controls.iter().chain(&self.roads).cloned().collect()
    }
}

impl NumericError {
    /// The error with the parameters its entry depends on (from the symbolic system it was evaluated from).
    pub fn with_parameters(self, system: &SymbolicSystem, params: &ParameterSet) -> Self {
        match self {
            NumericError::Entry {
                matrix,
                row,
                column,
                at,
                value,
                fault,
                ..
            } => {
                let sym = match matrix {
                    "A" => &system.a,
                    "Bu" => &system.bu,
                    "Bw" => &system.bw,
                    "Bw_rate" => &system.bw_rate,
                    "C" => &system.c,
                    "Du" => &system.du,
                    "Dw" => &system.dw,
                    _ => &system.dw_rate,
                };
                let index = |names: &[String], name: &str| names.iter().position(|n| n == name);
                let rows = match matrix {
                    "A" | "Bu" | "Bw" | "Bw_rate" => &system.states,
                    _ => &system.outputs,
                };
                let columns = match matrix {
                    "A" | "C" => &system.states,
                    "Bu" | "Du" => &system.controls,
                    _ => &system.roads,
                };
                let parameters = match (index(rows, &row), index(columns, &column)) {
                    (Some(r), Some(c)) => sym
                        .get(r, c)
                        .symbols()
                        .into_iter()
                        .filter_map(|n| params.get(&n).map(|v| (n, v)))
                        .collect(),
                    _ => Vec::new(),
                };
                NumericError::Entry {
                    matrix,
                    row,
                    column,
                    at,
                    value,
                    fault,
                    parameters,
                }
            }
            other => other,
        }
    }
}

fn hcat(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(a.nrows(), a.ncols() + b.ncols());
    out.columns_mut(0, a.ncols()).copy_from(a);
    out.columns_mut(a.ncols(), b.ncols()).copy_from(b);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const QUARTER: &str = "model quarter\nparam ms = 400 kg\nparam mu = 40 kg\nparam ks = 20000 N/m\n\
        param cs = 1500 N*s/m\nparam kt = 180000 N/m\nmass body dof = zs mass = ms\n\
        mass wheel dof = zu mass = mu\nroad zr\nspring ks body -- wheel\ndamper cs body -- wheel\n\
        spring kt wheel -- zr\noutput tyre = force(kt)\n";

    fn checked(set: &[(&str, f64)]) -> Result<NumericSystem, NumericError> {
        let model =
            crate::load("quarter.qov", QUARTER).unwrap_or_else(|d| panic!("{}", d.render()));
        let system = crate::assembly::assemble(&model).expect("assembles");
        let mut params = ParameterSet::defaults(&model);
        for (name, value) in set {
            params.set(&model, name, *value).expect("an allowed value");
        }
        NumericSystem::checked(&system, &params)
    }

    fn entry(e: NumericError) -> (&'static str, String, String, f64, EntryFault, Vec<String>) {
        match e {
            NumericError::Entry {
                matrix,
                row,
                column,
                value,
                fault,
                parameters,
                ..
            } => (
                matrix,
                row,
                column,
                value,
                fault,
                parameters.into_iter().map(|(n, _)| n).collect(),
            ),
            other => panic!("{other}"),
        }
    }

    #[test]
    fn the_defaults_pass_the_check() {
        assert!(checked(&[]).is_ok());
    }

    #[test]
    fn an_overflowing_entry_is_named_by_its_states_and_parameters() {
        // ks / ms with ms = 1e-320 (a subnormal number) is infinite.
        let (matrix, row, column, value, fault, parameters) =
            entry(checked(&[("ms", 1e-320)]).unwrap_err());
        assert_eq!(
            (matrix, row.as_str(), column.as_str()),
            ("A", "zs_dot", "zs")
        );
        assert_eq!((value, fault), (f64::NEG_INFINITY, EntryFault::NonFinite));
        assert_eq!(parameters, ["ks", "ms"]);
        // (ks + kt) / mu = 2.5e298: finite, beyond MAX_ENTRY.
        let (matrix, row, column, value, fault, parameters) =
            entry(checked(&[("kt", 1e300)]).unwrap_err());
        assert_eq!(
            (matrix, row.as_str(), column.as_str()),
            ("A", "zu_dot", "zu")
        );
        assert!(
            (value + 1e300 / 40.0).abs() <= 1e-12 * 1e300 / 40.0,
            "{value}"
        );
        assert_eq!(fault, EntryFault::TooLarge);
        assert_eq!(parameters, ["ks", "kt", "mu"]);
        let text = checked(&[("kt", 1e300)]).unwrap_err().to_string();
        assert!(
            text.contains("A[zu_dot, zu]") && text.contains("kt = 1e300"),
            "{text}"
        );
    }

    #[test]
    fn an_entry_lost_in_rounding_is_named_too() {
        // ks / ms = 2e-304 beside kt / mu = 4500.
        let (matrix, row, column, value, fault, parameters) =
            entry(checked(&[("ms", 1e308)]).unwrap_err());
        assert_eq!(
            (matrix, row.as_str(), column.as_str()),
            ("A", "zs_dot", "zs")
        );
        assert!(
            (value + 2e4 / 1e308).abs() <= 1e-12 * 2e4 / 1e308,
            "{value}"
        );
        assert_eq!(fault, EntryFault::TooSmall);
        assert_eq!(parameters, ["ks", "ms"]);
    }

    #[test]
    fn an_output_matrix_entry_is_named_by_output_and_state() {
        let mut n = checked(&[]).unwrap();
        let tyre = n.outputs.iter().position(|o| o == "tyre").unwrap();
        n.c[(tyre, 2)] = f64::NAN;
        let (matrix, row, column, ..) = entry(n.check().unwrap_err());
        assert_eq!((matrix, row.as_str(), column.as_str()), ("C", "tyre", "zu"));
    }
}
