//! The comparison of model sizes on one bump (the paper's section 5.3): the chassis and seat of each
//! model, and what only the largest model shows (the passenger's body).

use super::{BUMP_DURATION, Figure, Run, Series, Study, decimate, simulate, ys};
use crate::model::Model;
use crate::plant::Plant;
use crate::plant::error::Result;
use crate::system::engine::Registry;
use crate::time::control::Law;
use crate::time::metrics;
use crate::time::road::{Bump, Profile};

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

/// A displacement figure over time in mm, one curve per (label, points) and one CSV column per curve.
fn figure(
    head: Figure,
    plot_times: &[f64],
    curves: Vec<(String, Vec<(f64, f64)>)>,
    column: impl Fn(&str) -> String,
) -> Figure {
    let mut f = head;
    f.data.x = plot_times.to_vec();
    for (label, points) in curves {
        f.data.columns.push((column(&label), ys(&points)));
        f.series.push(Series { label, points });
    }
    f
}

/// The built-in models `names` (smallest first) on the same bump, passive: a chassis and a seat figure,
/// and the DOFs only the last model has, with its seat.
pub(super) fn comparison<R: Registry>(
    study: &mut Study,
    names: &[&str],
    bump: Bump,
    plot_times: &[f64],
) -> Result<()> {
    study.push_heading("2-, 3- and 7-DOF quarter models on the same bump (paper section 5.3)");
    study.push_paragraph(
        "The 3- and 2-DOF models lump the passenger (and seat) into one mass, so all three carry the same total \
         mass (paper-model.md); passive suspensions.",
    );
    let mut runs: Vec<(&str, Plant<R>, Run)> = Vec::new();
    for name in names {
        let plant = Plant::<R>::builtin(name)?;
        let run = simulate(&plant, Profile::Bump(bump), Law::Passive, BUMP_DURATION)?;
        runs.push((name, plant, run));
    }
    let Some((_, largest, largest_run)) = runs.last() else {
        return Ok(());
    };
    let largest = largest.model();
    for (what, place) in [("chassis", chassis(largest)), ("seat", seat(largest))] {
        let Some(dof) = place else { continue };
        let curves = runs
            .iter()
            .filter_map(|(name, plant, run)| {
                plant.model().dof_index(&dof).map(|j| {
                    (
                        name.to_string(),
                        decimate(&run.trajectory.times, run.trajectory.state(2 * j), 1e3),
                    )
                })
            })
            .collect();
        let head = Figure::over_time(
            format!("comparison_{dof}"),
            format!("The {what} displacement {dof} of each model on the bump."),
            format!("{what} ({dof}) on the bump: 2/3/7-DOF models"),
            format!("{dof} [mm]"),
        );
        let f = figure(head, plot_times, curves, |n| format!("{dof}_{n}_mm"));
        study.blocks.push(f.into());
    }
    // The DOFs only the largest model has (the passenger's body, for the paper's models), and its seat.
    let smaller: Vec<&str> = runs[..runs.len() - 1]
        .iter()
        .flat_map(|(_, p, _)| p.model().dofs.iter().map(|d| d.name.as_str()))
        .collect();
    let largest_seat = seat(largest);
    let parts = largest
        .dofs
        .iter()
        .enumerate()
        .filter(|(_, d)| {
            !smaller.contains(&d.name.as_str()) || Some(d.name.clone()) == largest_seat
        })
        .map(|(j, d)| {
            (
                format!("{} {}", d.name, largest.bodies[d.body].name),
                decimate(
                    &largest_run.trajectory.times,
                    largest_run.trajectory.state(2 * j),
                    1e3,
                ),
            )
        })
        .collect();
    let head = Figure::over_time(
        "comparison_body".into(),
        "Head, chest, stomach, pelvis and seat of the 7-DOF model on the bump (passive).".into(),
        "What only the 7-DOF model shows: the passenger's body".into(),
        "displacement [mm]".into(),
    );
    let f = figure(head, plot_times, parts, |n| {
        format!("{}_mm", n.split(' ').next().unwrap_or(n))
    });
    study.blocks.push(f.into());
    Ok(())
}
