//! The time-domain sections: the bump, passive against skyhook (the paper's Figure 3), the skyhook gain
//! study (section 3.2), and the ISO 2631 comfort on an ISO 8608 class C road.

use super::{
    BUMP_DURATION, DT, Figure, GAINS, PLOT_EVERY, ROAD_LENGTH, ROAD_SPEED, Run, Series, Study,
    decimate, dof_unit, opt, percent, simulate, skyhook, sprung_dof, ys,
};
use crate::model::DofKind;
use crate::plant::Plant;
use crate::plant::error::Result;
use crate::system::engine::Registry;
use crate::time::control::Law;
use crate::time::metrics::{self, Context};
use crate::time::road::{Bump, Iso8608, Profile};

/// The passive and skyhook bump runs, and the decimated times every bump figure shares.
pub(super) struct BumpRuns {
    passive: Run,
    sky: Run,
    times: Vec<f64>,
    pub(super) plot_times: Vec<f64>,
}

/// A passive-against-skyhook curve pair on the bump, with the road as a third curve and first column.
struct Pair<'a> {
    figure: Figure,
    passive: (Vec<(f64, f64)>, String),
    skyhook: (Vec<(f64, f64)>, String),
    skyhook_label: &'a str,
    road: Option<&'a [(f64, f64)]>,
    road_column: Option<&'a [(f64, f64)]>,
}

impl Pair<'_> {
    fn finish(self, plot_times: &[f64]) -> Figure {
        let mut f = self.figure;
        f.data.x = plot_times.to_vec();
        if let Some(road) = self.road_column {
            f.data.columns.push(("road_mm".into(), ys(road)));
        }
        f.data.columns.push((self.passive.1, ys(&self.passive.0)));
        f.data.columns.push((self.skyhook.1, ys(&self.skyhook.0)));
        f.series.push(Series {
            label: "passive".into(),
            points: self.passive.0,
        });
        f.series.push(Series {
            label: self.skyhook_label.to_string(),
            points: self.skyhook.0,
        });
        if let Some(road) = self.road {
            f.series.push(Series {
                label: "road".into(),
                points: road.to_vec(),
            });
        }
        f
    }
}

/// The bump runs, passive and skyhook `csky`: a displacement and an acceleration figure per DOF, the
/// metrics table, and the suspension deflection in the summary.
pub(super) fn bump<R: Registry>(
    study: &mut Study,
    plant: &Plant<R>,
    bump: Bump,
    csky: f64,
) -> Result<BumpRuns> {
    let model = plant.model();
    study.push_heading("Road bump: displacement and acceleration of every mass (paper Figure 3)");
    study.push_paragraph(format!(
        "Raised-cosine bump of {} cm from t = {} s lasting {} s; RK4 at dt = {DT} s for {BUMP_DURATION} s.",
        bump.height * 100.0,
        bump.start,
        bump.duration
    ));
    let passive = simulate(plant, Profile::Bump(bump), Law::Passive, BUMP_DURATION)?;
    let sky = simulate(plant, Profile::Bump(bump), skyhook(csky), BUMP_DURATION)?;
    let times: Vec<f64> = passive.trajectory.times.clone();
    let plot_times: Vec<f64> = times.iter().step_by(PLOT_EVERY).copied().collect();
    let road = decimate(&times, passive.trajectory.road(0), 1e3);
    let skyhook_label = format!("skyhook {csky} Ns/m");
    for (j, dof) in model.dofs.iter().enumerate() {
        let (unit, scale, acc_unit) = dof_unit(dof.kind);
        let body = &model.bodies[dof.body].name;
        let name = &dof.name;
        let displacement = Pair {
            figure: Figure::over_time(
                format!("bump_{name}_displacement"),
                format!("Displacement of {name} ({body}) on the bump, passive and skyhook."),
                format!("{name} ({body}): displacement on the bump"),
                format!("{name} [{unit}]"),
            ),
            passive: (
                decimate(&times, passive.trajectory.state(2 * j), scale),
                format!("{name}_passive_{unit}"),
            ),
            skyhook: (
                decimate(&times, sky.trajectory.state(2 * j), scale),
                format!("{name}_skyhook_{unit}"),
            ),
            skyhook_label: &skyhook_label,
            road: (dof.kind == DofKind::Heave).then_some(&road[..]),
            road_column: Some(&road[..]),
        };
        study.blocks.push(displacement.finish(&plot_times).into());
        let acceleration = Pair {
            figure: Figure::over_time(
                format!("bump_{name}_acceleration"),
                format!("Acceleration of {name} ({body}) on the bump, passive and skyhook."),
                format!("{name} ({body}): acceleration on the bump"),
                format!("{name}'' [{acc_unit}]"),
            ),
            passive: (
                decimate(&times, passive.trajectory.acceleration(j), 1.0),
                format!("{name}_acc_passive"),
            ),
            skyhook: (
                decimate(&times, sky.trajectory.acceleration(j), 1.0),
                format!("{name}_acc_skyhook"),
            ),
            skyhook_label: &skyhook_label,
            road: None,
            road_column: None,
        };
        study.blocks.push(acceleration.finish(&plot_times).into());
    }
    let runs = BumpRuns {
        passive,
        sky,
        times,
        plot_times,
    };
    bump_metrics(study, plant, &runs);
    Ok(runs)
}

/// The bump metrics per DOF, passive against skyhook, and the suspension deflection in the summary.
fn bump_metrics<R: Registry>(study: &mut Study, plant: &Plant<R>, runs: &BumpRuns) {
    let header = [
        "DOF",
        "peak passive",
        "peak skyhook",
        "change",
        "settling passive [s]",
        "settling skyhook [s]",
        "peak acc passive [m/s^2]",
        "peak acc skyhook [m/s^2]",
        "acc change",
    ];
    let (passive, sky) = (&runs.passive.metrics, &runs.sky.metrics);
    let mut rows = Vec::new();
    for dof in &plant.model().dofs {
        let (Some(p), Some(s)) = (passive.metrics.get(&dof.name), sky.metrics.get(&dof.name))
        else {
            continue;
        };
        let (unit, scale, _) = dof_unit(dof.kind);
        rows.push(vec![
            dof.name.clone(),
            format!("{:.2} {unit}", p.peak * scale),
            format!("{:.2} {unit}", s.peak * scale),
            percent(s.peak, p.peak),
            opt(p.settling_time, 1.0, 2),
            opt(s.settling_time, 1.0, 2),
            opt(p.peak_acceleration, 1.0, 3),
            opt(s.peak_acceleration, 1.0, 3),
            match (p.peak_acceleration, s.peak_acceleration) {
                (Some(a), Some(b)) => percent(b, a),
                _ => "-".into(),
            },
        ]);
    }
    study.push_paragraph(
        "Bump metrics per DOF (settling: 2 % band of the bump height, from the bump's start).",
    );
    study.push_table("bump_metrics", &header, rows);
    if let (Some(p), Some(s)) = (&passive.suspension_deflection, &sky.suspension_deflection) {
        study.push_summary(
            "suspension deflection on the bump [mm]",
            format!(
                "passive {:.1}..{:.1}, skyhook {:.1}..{:.1} (limit ±{:.0}: {})",
                p.min * 1e3,
                p.max * 1e3,
                s.min * 1e3,
                s.max * 1e3,
                s.limit * 1e3,
                if s.within_limit && p.within_limit {
                    "within"
                } else {
                    "exceeded"
                }
            ),
        );
    }
}

/// The sprung mass on the bump for each of [`GAINS`] and passive: a figure, a metrics table and the
/// `csky` run against passive in the summary. Returns the sprung DOF's name.
pub(super) fn gain_study<R: Registry>(
    study: &mut Study,
    plant: &Plant<R>,
    bump_runs: &BumpRuns,
    bump: Bump,
    csky: f64,
) -> Result<String> {
    let model = plant.model();
    study.push_heading("Skyhook gain study (paper section 3.2)");
    let sprung = sprung_dof(model);
    let sprung_name = model.dofs[sprung].name.clone();
    let mut runs: Vec<(String, Run)> = vec![("passive".into(), bump_runs.passive.clone())];
    for g in GAINS {
        let run = if g == csky {
            bump_runs.sky.clone()
        } else {
            simulate(plant, Profile::Bump(bump), skyhook(g), BUMP_DURATION)?
        };
        runs.push((format!("skyhook {g:.0}"), run));
    }
    let mut figure = Figure::over_time(
        "gain_study".into(),
        format!(
            "Displacement of {sprung_name} on the bump for skyhook gains {GAINS:?} Ns/m and passive."
        ),
        format!("{sprung_name}: bump response for skyhook gains"),
        format!("{sprung_name} [mm]"),
    );
    figure.data.x = bump_runs.plot_times.clone();
    for (n, run) in &runs {
        let points = decimate(&bump_runs.times, run.trajectory.state(2 * sprung), 1e3);
        figure.data.columns.push((
            format!("{sprung_name}_{}_mm", n.replace(' ', "_")),
            ys(&points),
        ));
        figure.series.push(Series {
            label: n.clone(),
            points,
        });
    }
    study.blocks.push(figure.into());
    gain_metrics(study, &runs, &sprung_name, csky);
    Ok(sprung_name)
}

/// The gain study's metrics table, and the `csky` run against passive in the summary.
fn gain_metrics(study: &mut Study, runs: &[(String, Run)], sprung_name: &str, csky: f64) {
    let header = [
        "suspension",
        "peak [mm]",
        "settling [s]",
        "peak acc [m/s^2]",
        "defl min [mm]",
        "defl max [mm]",
        "max force [N]",
    ];
    let rows: Vec<Vec<String>> = runs
        .iter()
        .map(|(n, run)| {
            let m = run.metrics.metrics.get(sprung_name);
            let d = run.metrics.suspension_deflection.as_ref();
            vec![
                n.clone(),
                opt(m.map(|m| m.peak), 1e3, 2),
                opt(m.and_then(|m| m.settling_time), 1.0, 2),
                opt(m.and_then(|m| m.peak_acceleration), 1.0, 3),
                opt(d.map(|d| d.min), 1e3, 1),
                opt(d.map(|d| d.max), 1e3, 1),
                format!("{:.0}", run.metrics.max_force),
            ]
        })
        .collect();
    study.push_table("gain_study_metrics", &header, rows);
    let sky = runs
        .iter()
        .find(|(n, _)| *n == format!("skyhook {csky:.0}"))
        .map(|(_, run)| run);
    let passive = &runs[0].1;
    let (Some(s), Some(p)) = (
        sky.and_then(|s| s.metrics.metrics.get(sprung_name)),
        passive.metrics.metrics.get(sprung_name),
    ) else {
        return;
    };
    study.push_summary(
        format!("{sprung_name} bump peak [mm]"),
        format!(
            "passive {:.2}, skyhook {:.2} ({})",
            p.peak * 1e3,
            s.peak * 1e3,
            percent(s.peak, p.peak)
        ),
    );
    if let (Some(ps), Some(ss)) = (p.settling_time, s.settling_time) {
        study.push_summary(
            format!("{sprung_name} settling time [s]"),
            format!("passive {ps:.2}, skyhook {ss:.2} ({})", percent(ss, ps)),
        );
    }
    if let (Some(pa), Some(sa)) = (p.peak_acceleration, s.peak_acceleration) {
        study.push_summary(
            format!("{sprung_name} peak acceleration [m/s^2]"),
            format!("passive {pa:.3}, skyhook {sa:.3} ({})", percent(sa, pa)),
        );
    }
}

/// ISO 2631-1 Wk comfort at the seat and the head (where the model has one), passive and skyhook `csky`,
/// on an ISO 8608 class C road.
pub(super) fn comfort<R: Registry>(
    study: &mut Study,
    plant: &Plant<R>,
    csky: f64,
    head: Option<&str>,
) -> Result<()> {
    let model = plant.model();
    study.push_heading("Ride comfort on an ISO 8608 class C road (ISO 2631-1 Wk)");
    let iso = Iso8608 {
        speed: ROAD_SPEED,
        length: ROAD_LENGTH,
        ..Iso8608::default()
    };
    let table = iso.table()?;
    let duration = ROAD_LENGTH / ROAD_SPEED;
    study.push_paragraph(format!(
        "Class C profile (seed {}), {ROAD_LENGTH} m at {ROAD_SPEED} m/s ({duration} s); frequency-weighted r.m.s. \
         acceleration a_w with the Wk weighting and the comfort category of ISO 2631-1 Annex C.",
        iso.seed
    ));
    let numeric = plant.numeric();
    let seat = metrics::comfort_dof(model).map(|j| model.dofs[j].name.clone());
    let mut rows = Vec::new();
    for (label, law) in [("passive", Law::Passive), ("skyhook", skyhook(csky))] {
        let run = simulate(plant, Profile::Table(table.clone()), law, duration)?;
        for location in [seat.as_deref(), head].into_iter().flatten() {
            let ctx = Context {
                model,
                values: plant.parameters().values(),
                numeric: &numeric,
                transient: None,
                comfort_dof: Some(location),
            };
            let m = metrics::compute(&ctx, &run.trajectory);
            if let Some(c) = m.iso2631 {
                rows.push(vec![
                    label.to_string(),
                    c.location.clone(),
                    format!("{:.3}", c.evaluation.a_w),
                    format!("{:.2}", c.evaluation.crest_factor),
                    c.evaluation.category.clone(),
                ]);
                study.push_summary(
                    format!("a_w at {} ({label}) [m/s^2]", c.location),
                    format!("{:.3} — {}", c.evaluation.a_w, c.evaluation.category),
                );
            }
        }
    }
    let header = [
        "suspension",
        "location",
        "a_w [m/s^2]",
        "crest factor",
        "comfort (ISO 2631-1 Annex C)",
    ];
    study.push_table("iso2631", &header, rows);
    Ok(())
}
