//! The comparison of model sizes on one bump (the paper's section 5.3): the chassis and seat of each
//! model, and what only the largest model shows (the passenger's body).

use super::{BUMP_DURATION, DT, Figure, Series, Study, decimate, ys};
use crate::model::Model;
use crate::plant::error::Result;
use crate::plant::{Plant, Run};
use crate::study::compare::{self, CompareOptions};
use crate::system::engine::Registry;
use crate::time::controller_spec::ControllerSpec;
use crate::time::metrics;
use crate::time::road_spec::RoadSpec;
use crate::time::simulate::{Integrator, Options, Trajectory};

/// The DOF the first actuator's upper end moves, by name.
fn chassis(m: &Model) -> Option<String> {
    m.actuators
        .first()
        .and_then(|a| a.upper.kinematics.dofs.first())
        .map(|(j, _)| m.dofs[*j].name.clone())
}

/// The DOF where comfort is judged, by name.
fn seat(m: &Model) -> Option<String> {
    metrics::comfort_dof(m).map(|j| m.dofs[j].name.clone())
}

/// The built-in models `names` (smallest first) on the same bump, passive: a chassis and a seat figure,
/// and the DOFs only the last model has, with its seat.
pub(super) fn comparison<R: Registry>(
    study: &mut Study,
    names: &[&str],
    plot_times: &[f64],
) -> Result<()> {
    study.push_heading("2-, 3- and 7-DOF quarter models on the same bump (paper section 5.3)");
    study.push_paragraph(
        "The 3- and 2-DOF models lump the passenger (and seat) into one mass, so all three carry the same total \
         mass (paper-model.md); passive suspensions.",
    );
    // The runs of `qov compare`'s time domain: the bump, passive, at the report's step.
    let options = CompareOptions {
        road: RoadSpec::bump(),
        controller: ControllerSpec::passive(),
        options: Options {
            dt: DT,
            duration: BUMP_DURATION,
            integrator: Integrator::Rk4,
        },
        ..CompareOptions::default()
    };
    let mut runs: Vec<(&str, Plant<R>, Run)> = Vec::new();
    for name in names {
        let plant = Plant::<R>::builtin(name)?;
        let run = compare::run(&plant, &options)?;
        runs.push((name, plant, run));
    }
    let Some((_, largest, largest_run)) = runs.last() else {
        return Ok(());
    };
    let largest = largest.model();
    for (what, place) in [("chassis", chassis(largest)), ("seat", seat(largest))] {
        let Some(dof) = place else { continue };
        let trajectories: Vec<(&str, &Trajectory)> = runs
            .iter()
            .map(|(name, _, run)| (*name, run.trajectory()))
            .collect();
        let kind = largest.dofs[largest.dof_index(&dof).unwrap_or(0)].kind;
        let f = compare::displacement_figure(
            &trajectories,
            &dof,
            kind,
            format!("comparison_{dof}"),
            format!("The {what} displacement {dof} of each model on the bump."),
            format!("{what} ({dof}) on the bump: 2/3/7-DOF models"),
        );
        study.blocks.push(f.into());
    }
    // The DOFs only the largest model has (the passenger's body, for the paper's models), and its seat.
    let smaller: Vec<&str> = runs[..runs.len() - 1]
        .iter()
        .flat_map(|(_, p, _)| p.model().dofs.iter().map(|d| d.name.as_str()))
        .collect();
    let largest_seat = seat(largest);
    let trajectory = largest_run.trajectory();
    let mut f = Figure::over_time(
        "comparison_body".into(),
        "Head, chest, stomach, pelvis and seat of the 7-DOF model on the bump (passive).".into(),
        "What only the 7-DOF model shows: the passenger's body".into(),
        "displacement [mm]".into(),
    );
    f.data.x = plot_times.to_vec();
    for d in largest
        .dofs
        .iter()
        .filter(|d| !smaller.contains(&d.name.as_str()) || Some(d.name.clone()) == largest_seat)
    {
        let Some(j) = trajectory.state_names.iter().position(|s| *s == d.name) else {
            continue;
        };
        let points = decimate(&trajectory.times, trajectory.state(j), 1e3);
        f.data.columns.push((format!("{}_mm", d.name), ys(&points)));
        f.series.push(Series {
            label: format!("{} {}", d.name, largest.bodies[d.body].name),
            points,
        });
    }
    study.blocks.push(f.into());
    Ok(())
}
