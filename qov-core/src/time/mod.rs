//! The time domain: integrators, road inputs, controllers, simulation, metrics and ISO 2631-1 comfort.

pub mod control;
pub mod controller_spec;
pub mod integrate;
pub mod iso2631;
pub mod metrics;
pub mod road;
pub mod road_spec;
pub mod run;
pub mod simulate;
