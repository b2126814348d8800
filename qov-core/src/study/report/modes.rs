//! The modes section: natural and damped frequencies, damping ratios and the dominant DOF of every
//! oscillating mode, and the time constants of the overdamped ones.

use super::{Study, opt};
use crate::plant::Plant;
use crate::plant::error::Result;
use crate::system::engine::Registry;

/// The modal analysis at the plant's parameter values as tables, and the natural frequencies in the summary.
pub(super) fn modes<R: Registry>(study: &mut Study, plant: &Plant<R>) -> Result<()> {
    study.push_heading("Modes");
    let modes = plant.modes()?;
    let header = [
        "natural frequency [Hz]",
        "damped frequency [Hz]",
        "damping ratio",
        "dominant DOF",
    ];
    let rows = modes
        .modes
        .iter()
        .map(|m| {
            vec![
                format!("{:.3}", m.frequency_hz),
                format!("{:.3}", m.damped_frequency_hz),
                format!("{:.3}", m.damping_ratio),
                m.dominant.clone(),
            ]
        })
        .collect();
    study.push_table("modes", &header, rows);
    if !modes.overdamped.is_empty() {
        let rows = modes
            .overdamped
            .iter()
            .map(|m| vec![opt(m.time_constant_s, 1.0, 4), m.dominant.clone()])
            .collect();
        study.push_paragraph("Overdamped (real) modes:");
        study.push_table(
            "modes_overdamped",
            &["time constant [s]", "dominant DOF"],
            rows,
        );
    }
    study.push_summary(
        "natural frequencies [Hz]",
        modes
            .modes
            .iter()
            .map(|m| format!("{:.2} ({})", m.frequency_hz, m.dominant))
            .collect::<Vec<_>>()
            .join(", "),
    );
    Ok(())
}
