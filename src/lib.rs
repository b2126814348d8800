//! qov: lumped mass-spring-damper vehicle and seated-human vibration models.
//!
//! A [`Plant`] is a model with a value for every parameter; every workflow is one call on it. From a
//! built-in model's name to a metric in three statements:
//!
//! ```
//! use qov::{Controller, Options, Plant, Road};
//!
//! let plant = qov::Plant::builtin("quarter-7dof")?.set("ksp", 25_000.0)?;
//! let run = plant.simulate(Road::bump(), Controller::skyhook(5_000.0), Options::default())?;
//! let peak = run.metrics().output("zsp")?.peak;
//! # assert!(peak > 0.0 && peak < 0.1, "{peak}");
//! # Ok::<(), qov::Error>(())
//! ```
//!
//! Built-in models run on the fixed-size types generated for them at compile time, any other model on
//! the run-time evaluator of its symbolic equations; both give the same numbers. Roads and controllers
//! are specs with the command line's grammar (`"iso8608:class=C,speed=20".parse::<Road>()`,
//! `"skyhook:csky=5000,semi_active".parse::<Controller>()`), and every wrong name or value is an
//! [`Error`] that names the fix, never a panic. The same plant gives its modes, frequency responses and
//! random-road RMS:
//!
//! ```
//! use qov::Plant;
//! use qov::core::freq::spectral::RoadSpectrum;
//! use qov::core::time::road::RoadClass;
//!
//! let plant = Plant::builtin("quarter-2dof")?;
//! let modes = plant.modes()?;
//! assert_eq!(modes.modes.len(), 2); // body bounce and wheel hop
//! let response = plant.frequency_response("zr", &[0.5, 1.0, 10.0])?;
//! assert!(response.output("zsp")?[0].norm() > 1.0); // below the body mode, past it the road
//! let rms = plant.random_road_rms(&RoadSpectrum::new(RoadClass::C, 20.0))?;
//! assert!(rms.get("zsp_ddot_wk").unwrap() > 0.5); // ISO 2631-1 a_w on a class C road at 20 m/s
//! assert!(Plant::builtin("quarter-2dof")?.set("nope", 1.0).is_err());
//! # Ok::<(), qov::Error>(())
//! ```
//!
//! Beneath the handle are the workspace's libraries, re-exported:
//!
//! - [`core`] is `qov-core`: the `.qov` language, model validation, symbolic assembly, numeric systems,
//!   the time and frequency domains, studies and exports;
//! - [`models`] is `qov-models`: the built-in models and their generated types.
//!
//! The lower-level items used most are re-exported at the root:
//!
//! ```
//! let builtin = qov::builtin("quarter-2dof").expect("a built-in model");
//! let model = qov::load(builtin.file, builtin.text).expect("the built-in models validate");
//! let system = qov::assemble(&model).expect("no large inerter blocks");
//! assert_eq!(system.states, ["zsp", "zsp_dot", "zu", "zu_dot"]);
//!
//! let mut params = qov::ParameterSet::defaults(&model);
//! params.assign(&model, "ksp=25000").expect("ksp is a stiffness");
//! let numeric = qov::NumericSystem::new(&system, &params);
//! let expected = -(25000.0 + params.get("kt").unwrap()) / params.get("mu").unwrap();
//! assert!((numeric.a[(3, 2)] - expected).abs() < 1e-9);
//! ```
//!
//! # Models as Rust types
//!
//! `qov::model!` reads a `.qov` file (relative to the crate's `Cargo.toml`) at compile time and generates
//! a parameter struct and a `...System` type whose derivative is straight-line code over fixed-size
//! arrays. `#[derive(qov::Model)]` does the same from attributes: each struct-level `#[qov(...)]` is one
//! statement of the model language, each field a parameter `#[qov(VALUE UNIT)]` described by its doc
//! comment, so the attributes read as the network:
//!
//! ```
//! /// A quarter car: body on a suspension, wheel on a tyre.
//! #[derive(Debug, Clone, Copy, PartialEq, qov::Model)]
//! #[qov(mass body  dof = zs mass = ms)]
//! #[qov(mass wheel dof = zu mass = mu)]
//! #[qov(road zr)]
//! #[qov(spring k  body  -- wheel)]
//! #[qov(damper c  body  -- wheel)]
//! #[qov(spring kt wheel -- zr)]
//! #[qov(actuator fd body -- wheel)]
//! #[qov(output deflection = deflection(body, wheel))]
//! struct QuarterCar {
//!     /// body mass
//!     #[qov(400 kg)]
//!     ms: f64,
//!     /// wheel mass
//!     #[qov(40 kg)]
//!     mu: f64,
//!     /// suspension stiffness
//!     #[qov(20000 N/m)]
//!     k: f64,
//!     /// suspension damping
//!     #[qov(1500 N*s/m)]
//!     c: f64,
//!     /// tyre stiffness
//!     #[qov(180000 N/m)]
//!     kt: f64,
//! }
//!
//! assert_eq!(QuarterCar::STATE_NAMES, ["zs", "zs_dot", "zu", "zu_dot"]);
//! assert_eq!(QuarterCar::A_SYMBOLIC[8], (3, 2, "-(k + kt)/mu"));
//! let car = QuarterCar::default();
//! let system = car.system();
//! // The wheel pushed up 1 cm: the tyre and the suspension both pull it back.
//! let dx = system.derivative(&[0.0, 0.0, 0.01, 0.0], &[0.0], &[0.0]);
//! assert!((dx[3] - -(20000.0 + 180000.0) * 0.01 / 40.0).abs() < 1e-9);
//! ```
//!
//! Where a damper ends on a road, the road velocities enter the derivative: the generated `derivative`,
//! `rk4_step` and `...Rk4::step` of such a model take them as an argument, as the simulation does
//! (`ROAD_RATES` says which), and `rk4_affine` is not generated.
#![forbid(unsafe_code)]

// Lets code generated by `qov::model!` name this crate `::qov` from inside it as well.
extern crate self as qov;

/// A model with its parameter values, and every workflow on it as one call; built-in models run on
/// their generated types.
pub type Plant = qov_core::Plant<qov_models::Builtins>;
pub use qov_core::time::control::SkyhookVariant;
/// A controller spec: passive, skyhook, groundhook or hybrid, with gains and limits.
pub use qov_core::time::controller_spec::ControllerSpec as Controller;
pub use qov_core::time::metrics::Metrics;
/// A road spec: `bump`, `step`, `sine`, `chirp`, `iso8608`, `csv:FILE` or `flat`, with settings.
pub use qov_core::time::road_spec::RoadSpec as Road;
pub use qov_core::time::simulate::{Integrator, Options};
pub use qov_core::{Engine, Error, ExportFormat, Result, Run, Source};

pub use qov_core as core;
/// Compile-time model generation: `qov::model!("file.qov")` and `#[derive(qov::Model)]`.
pub use qov_derive::{Model, model};
pub use qov_models as models;

pub use qov_core::assembly::{AssembleError, NewtonEquation, SymMatrix, SymbolicSystem, assemble};
pub use qov_core::lang::diagnostic::did_you_mean;
pub use qov_core::model::{ParameterError, ParameterSet};
pub use qov_core::symbolic::SymExpr;
pub use qov_core::system::NumericSystem;
pub use qov_core::{Diagnostic, Diagnostics, Model, SourceFile, load};
pub use qov_models::{BUILTIN, BuiltinModel, builtin};
