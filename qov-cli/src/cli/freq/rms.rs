//! `qov freq MODEL --road iso8608:... --rms`: the RMS of every output on a random road, from the
//! spectral density (the library's `Plant::random_road_study`), as text, JSON or CSV.

use super::files::{RMS_CSV_FILE, RMS_JSON_FILE, csv_field, prepare_out, write_files};
use super::{Format, FreqArgs, name_of};
use crate::cli::error::CliError;
use crate::cli::load;
use crate::cli::sim::{self, ControllerKind};
use crate::cli::table::{Align, TextTable};
use qov::Error;
use qov::core::freq::study::RmsStudy;
use qov::core::model::Model;
use qov::core::time::iso2631;
use qov::core::time::road_spec::RoadSpec;
use serde_json::{Map, Value, json};
use std::fmt::Write as _;

/// Runs `qov freq MODEL --road iso8608:... --rms` with the controllers `kinds` (passive only).
pub(super) fn run(args: &FreqArgs, kinds: &[ControllerKind]) -> Result<String, CliError> {
    if let Some(k) = kinds.iter().find(|k| **k != ControllerKind::Passive) {
        return Err(CliError::Invalid(format!(
            "`--rms` integrates the linear model's transfer functions, which a switching `{}` controller does \
             not have; use `--controller passive`, or simulate the random road with `qov sim MODEL --road \
             iso8608:... --controller {}`",
            name_of(*k),
            name_of(*k)
        )));
    }
    let road = RoadSpec::spectrum_of(args.road.as_deref().unwrap_or_default())?;
    let out = prepare_out(args)?;
    let loaded = load::load(&args.model)?;
    let (params, _) = sim::parameters(
        loaded.model(),
        args.parameters.params.as_deref(),
        &args.parameters.set,
    )?;
    let plant = loaded.with_parameters(params)?;
    let study = plant.random_road_study(&road).map_err(|e| match e {
        Error::RoadInput(e) => CliError::Invalid(format!("--road: {e}")),
        Error::Spectral(e) => CliError::Invalid(format!("--rms: {e}")),
        other => other.into(),
    })?;
    let model = plant.model();
    let json_text = || crate::cli::json::to_string(&rms_json(args, model, &study));
    let csv = rms_csv(&study);
    if let Some(out) = out {
        write_files(
            out,
            &[(RMS_CSV_FILE, csv.clone()), (RMS_JSON_FILE, json_text()?)],
        )?;
    }
    Ok(match args.format {
        Format::Json => json_text()?,
        Format::Csv => csv,
        Format::Text => rms_text(model, &study),
    })
}

/// The RMS study as one JSON object.
fn rms_json(args: &FreqArgs, model: &Model, study: &RmsStudy) -> Value {
    let (result, channels) = (&study.result, &study.channels);
    let mut rms = Map::new();
    let mut unit_map = Map::new();
    let mut description_map = Map::new();
    for (((name, v), u), d) in result
        .outputs
        .iter()
        .zip(&result.rms)
        .zip(&study.units)
        .zip(&study.descriptions)
    {
        rms.insert(name.clone(), json!(v));
        unit_map.insert(name.clone(), json!(u));
        description_map.insert(name.clone(), json!(d));
    }
    let comfort: Vec<Value> = result
        .outputs
        .iter()
        .zip(&result.rms)
        .filter(|(name, _)| name.ends_with("_ddot_wk"))
        .map(|(name, a_w)| {
            let comfort = iso2631::Comfort::of(*a_w);
            json!({
                "output": name,
                "a_w": a_w,
                "comfort": comfort,
                "category": comfort.iter().map(|c| c.label()).collect::<Vec<_>>().join(" / "),
            })
        })
        .collect();
    let mut value = json!({
        "model": model.name,
        "controller": "passive",
        "method": "spectral",
        "road": {
            "kind": "iso8608",
            "class": format!("{:?}", result.road.class),
            "gd_n0_m3": result.road.class.gd_n0(),
            "speed_m_s": result.road.speed,
            "n_min": result.road.n_min,
            "n_max": result.road.n_max,
            "coherence": result.road.coherence,
            "height_rms_m": result.road.height_rms(),
        },
        "band_hz": [result.band_hz.0, result.band_hz.1],
        "channels": model.roads.iter().zip(&channels.delays).zip(&channels.tracks)
            .map(|((r, d), t)| json!({"name": r.name, "delay_s": d, "track": t})).collect::<Vec<_>>(),
        "outputs": result.outputs,
        "rms": rms,
        "units": unit_map,
        "descriptions": description_map,
        "iso2631": comfort,
        "quadrature": {
            "rule": "composite Simpson in ln f",
            "intervals": result.intervals,
            "relative_change": result.relative_change,
        },
    });
    if args.measure.timing {
        value["timing"] = json!({ "seconds": study.seconds });
    }
    value
}

/// One row per output: its name, RMS and unit.
fn rms_csv(study: &RmsStudy) -> String {
    let result = &study.result;
    let mut out = String::from("output,rms,unit\n");
    for ((name, v), u) in result.outputs.iter().zip(&result.rms).zip(&study.units) {
        let _ = writeln!(out, "{},{v},{}", csv_field(name), csv_field(u));
    }
    out
}

/// The road and band, every output's RMS, and the ISO 2631-1 comfort.
fn rms_text(model: &Model, study: &RmsStudy) -> String {
    let (result, channels) = (&study.result, &study.channels);
    let r = &result.road;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: RMS on an ISO 8608 class {:?} road (Gd(n0) = {:e} m^3) at {} m/s, passive (the linear model), from \
         the spectral density",
        model.name,
        r.class,
        r.class.gd_n0(),
        r.speed
    );
    let delayed = channels.delays.iter().any(|d| *d != 0.0);
    let right = channels.tracks.contains(&qov::core::model::Track::Right);
    let _ = writeln!(
        out,
        "band {}-{} cycles/m = {:.4}-{:.4} Hz (road RMS height {:.4} mm){}{}; Simpson in ln f on {} intervals \
         (last halving changed a mean square by {:.1e})",
        r.n_min,
        r.n_max,
        result.band_hz.0,
        result.band_hz.1,
        1e3 * r.height_rms(),
        if delayed {
            format!(
                "; road channels delayed by {} s",
                channels
                    .delays
                    .iter()
                    .map(|d| format!("{d:.4}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        } else {
            String::new()
        },
        if right {
            format!(
                "; right track's squared coherence with the left {}",
                r.coherence
            )
        } else {
            String::new()
        },
        result.intervals,
        result.relative_change
    );
    let mut table = TextTable::new("  ")
        .column(Align::Left, 0, "")
        .fixed(Align::Right, 12, "  ")
        .fixed(Align::Left, 7, "  ")
        .column(Align::Left, 0, "  ");
    table.row(["output", "rms", "unit", "what"]);
    for (((name, v), u), d) in result
        .outputs
        .iter()
        .zip(&result.rms)
        .zip(&study.units)
        .zip(&study.descriptions)
    {
        table.row([name.clone(), format!("{v:.5e}"), u.clone(), d.clone()]);
    }
    out.push('\n');
    out.push_str(&table.render());
    for (name, a_w) in result.outputs.iter().zip(&result.rms) {
        if name.ends_with("_ddot_wk") {
            let comfort: Vec<&str> = iso2631::Comfort::of(*a_w)
                .iter()
                .map(|c| c.label())
                .collect();
            let _ = writeln!(
                out,
                "\nISO 2631-1 at {}: a_w = {a_w:.4} m/s^2: {}",
                name.trim_end_matches("_ddot_wk"),
                comfort.join(" / ")
            );
        }
    }
    out
}
