//! The errors a subcommand can end with, each rendered as a clear message for stderr.

use qov::{Diagnostics, ParameterError};
use std::io;

/// Why a subcommand failed. Every variant maps to exit code 1.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The library refused the work (an unknown model, a model that does not assemble, ...); its message
    /// names the fix.
    #[error(transparent)]
    Library(qov::Error),
    /// A model or parameter file could not be read.
    #[error("cannot read `{path}`: {source}")]
    Read {
        /// The path as given.
        path: String,
        /// The I/O error.
        source: io::Error,
    },
    /// The model text has errors; the rendering carries its own `error:` lines.
    #[error("{}", render_diagnostics(.0))]
    Diagnostics(Box<Diagnostics>),
    /// A `--set` assignment was refused.
    #[error("in `--set {text}`: {source}")]
    Set {
        /// The assignment as given.
        text: String,
        /// Why it was refused.
        source: ParameterError,
    },
    /// A parameter file has errors: each is `file:line:column: message`.
    #[error("{}", errors.join("\nerror: "))]
    ParameterFile {
        /// One line per error.
        errors: Vec<String>,
    },
    /// Rust code could not be generated for the model.
    #[error("cannot generate code for model `{model}`: {reason}")]
    Codegen {
        /// The model's name.
        model: String,
        /// Why.
        reason: String,
    },
    /// Bad input found by a subcommand (an option value, a road or controller setting): the message says
    /// what and how to fix it.
    #[error("{0}")]
    Invalid(String),
    /// An output file or folder could not be written.
    #[error("cannot write `{path}`: {source}")]
    Write {
        /// The path.
        path: String,
        /// The I/O error.
        source: io::Error,
    },
    /// Serialising the output failed (should not happen).
    #[error("cannot serialise the output: {0}")]
    Json(#[from] serde_json::Error),
}

impl CliError {
    /// The text for stderr, each error line starting with `error:`.
    pub fn render(&self) -> String {
        match self {
            CliError::Diagnostics(d) => render_diagnostics(d),
            other => format!("error: {other}"),
        }
    }
}

/// The environment variable that sets how many model-file errors are printed (default
/// [`qov::core::lang::diagnostic::MAX_RENDERED`]).
pub const MAX_ERRORS_VAR: &str = "QOV_MAX_ERRORS";

/// The model-file errors, the first `QOV_MAX_ERRORS` of them (50 unless set), then a count of the rest.
fn render_diagnostics(d: &Diagnostics) -> String {
    let default = qov::core::lang::diagnostic::MAX_RENDERED;
    let (max, note) = match std::env::var(MAX_ERRORS_VAR) {
        Err(_) => (default, String::new()),
        Ok(v) => match v.trim().parse::<usize>() {
            Ok(n) => (n, String::new()),
            Err(_) => (
                default,
                format!(
                    "\nerror: {MAX_ERRORS_VAR}=`{v}` is not a count of errors; printed the first {default}"
                ),
            ),
        },
    };
    let mut out = d.render_first(max);
    if d.errors.len() > max {
        out.push_str(&format!(" (set {MAX_ERRORS_VAR} to print more)"));
    }
    out.push_str(&note);
    out
}

impl From<Diagnostics> for CliError {
    fn from(d: Diagnostics) -> Self {
        CliError::Diagnostics(Box::new(d))
    }
}

impl From<qov::Error> for CliError {
    /// The library's errors as the command line has always worded them.
    fn from(e: qov::Error) -> Self {
        match e {
            qov::Error::Read { path, source } => CliError::Read { path, source },
            qov::Error::Model(d) => CliError::Diagnostics(d),
            qov::Error::ParameterFile(e) => e.into(),
            qov::Error::Road(e) => e.into(),
            qov::Error::Simulate(e) => super::sim::simulate_error(e),
            other => CliError::Library(other),
        }
    }
}

impl From<qov::core::model::parameter_file::ParameterFileError> for CliError {
    fn from(e: qov::core::model::parameter_file::ParameterFileError) -> Self {
        use qov::core::model::parameter_file::ParameterFileError;
        match e {
            ParameterFileError::Read { path, source } => CliError::Read { path, source },
            ParameterFileError::Invalid { errors } => CliError::ParameterFile { errors },
        }
    }
}

impl From<qov::core::time::road_spec::RoadSpecError> for CliError {
    fn from(e: qov::core::time::road_spec::RoadSpecError) -> Self {
        use qov::core::time::road_spec::RoadSpecError;
        match e {
            RoadSpecError::Read { path, source } => CliError::Read { path, source },
            RoadSpecError::Invalid { message } => CliError::Invalid(message),
        }
    }
}

impl From<qov::core::time::controller_spec::ControllerSpecError> for CliError {
    fn from(e: qov::core::time::controller_spec::ControllerSpecError) -> Self {
        CliError::Invalid(e.to_string())
    }
}
