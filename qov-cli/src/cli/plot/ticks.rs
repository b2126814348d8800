//! Axis ticks and their labels: round steps (1, 2 or 5 times a power of ten) on linear axes, and 1, 2
//! and 5 of every decade on log axes, with the other integers of each decade as unlabelled minor ticks.

/// A tick: where, and its label (`None` for a minor tick, drawn as a grid line only).
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    /// The value.
    pub value: f64,
    /// The label of a major tick.
    pub label: Option<String>,
}

/// At most this many labelled ticks on a log axis before only the decades are labelled.
const MAX_LOG_LABELS: usize = 12;

/// A round step near `span / target`: 1, 2 or 5 times a power of ten.
fn nice_step(span: f64, target: usize) -> f64 {
    let raw = span / target.max(1) as f64;
    let power = 10f64.powf(raw.log10().floor());
    let m = raw / power;
    let nice = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    };
    nice * power
}

/// The ticks of a linear axis from `lo` to `hi`: multiples of a round step inside the range, about
/// `target` of them, labelled with as many decimals as the step needs.
pub fn linear(lo: f64, hi: f64, target: usize) -> Vec<Tick> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Vec::new();
    }
    let step = nice_step(hi - lo, target);
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let largest = lo.abs().max(hi.abs());
    (first..=last)
        .map(|k| {
            let value = k as f64 * step;
            Tick {
                value,
                label: Some(format_linear(value, step, largest)),
            }
        })
        .collect()
}

/// A linear tick's label: fixed decimals from the step, or scientific for very large or small values.
fn format_linear(value: f64, step: f64, largest: f64) -> String {
    if value.abs() < step * 1e-6 {
        return "0".into();
    }
    if !(1e-3..1e6).contains(&largest) {
        return scientific(value);
    }
    let decimals = (-(step.log10() + 1e-9).floor()).max(0.0) as usize;
    format!("{value:.decimals$}")
}

/// `2e-4`, `1.5e6`: the shortest mantissa that shows the value to 3 digits.
fn scientific(value: f64) -> String {
    let exponent = value.abs().log10().floor() as i32;
    let mantissa = value / 10f64.powi(exponent);
    let text = format!("{mantissa:.2}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    format!("{text}e{exponent}")
}

/// A value of the 1-2-5 series, written with the decimals it needs (`0.02`, `5`, `200`); very large or
/// small ones in scientific notation (`1e-4`).
pub fn format_log(value: f64) -> String {
    let exponent = (value.log10() + 1e-9).floor() as i32;
    if !(-3..6).contains(&exponent) {
        return scientific(value);
    }
    let decimals = (-exponent).max(0) as usize;
    format!("{value:.decimals$}")
}

/// The ticks of a log axis from `lo` to `hi` (both positive): 1, 2 and 5 of every decade labelled
/// (only the decades when that would be more than a dozen labels), the other integers of each decade
/// minor. A range narrower than one step of the series gets linear ticks instead.
pub fn log(lo: f64, hi: f64) -> Vec<Tick> {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Vec::new();
    }
    let d0 = (lo.log10() - 1e-9).floor() as i32;
    let d1 = (hi.log10() + 1e-9).floor() as i32;
    let inside = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    let mut values = Vec::new();
    for d in d0..=d1 {
        for m in 1..10 {
            let v = f64::from(m) * 10f64.powi(d);
            if inside(v) {
                values.push((m, v));
            }
        }
    }
    let labelled = values.iter().filter(|(m, _)| [1, 2, 5].contains(m)).count();
    if labelled < 2 {
        return linear(lo, hi, 5);
    }
    let label_set: &[i32] = if labelled > MAX_LOG_LABELS {
        &[1]
    } else {
        &[1, 2, 5]
    };
    values
        .into_iter()
        .map(|(m, value)| Tick {
            value,
            label: label_set.contains(&m).then(|| format_log(value)),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(ticks: &[Tick]) -> Vec<&str> {
        ticks.iter().filter_map(|t| t.label.as_deref()).collect()
    }

    #[test]
    fn log_ticks_label_one_two_and_five_of_every_decade() {
        let t = log(0.1, 20.0);
        assert_eq!(labels(&t), ["0.1", "0.2", "0.5", "1", "2", "5", "10", "20"]);
        // Every integer of a decade is a tick; the unlabelled ones are minor.
        assert_eq!(t.len(), 9 + 9 + 2);
        assert!(
            t.iter()
                .any(|t| (t.value - 3.0).abs() < 1e-12 && t.label.is_none())
        );
        // Ticks stay inside the range and rise.
        assert!(t.windows(2).all(|w| w[0].value < w[1].value));
        assert!(
            t.iter()
                .all(|t| t.value >= 0.1 - 1e-12 && t.value <= 20.0 + 1e-12)
        );
        // A range not starting at a decade.
        assert_eq!(labels(&log(0.3, 7.0)), ["0.5", "1", "2", "5"]);
        assert_eq!(labels(&log(0.5, 20.0)), ["0.5", "1", "2", "5", "10", "20"]);
    }

    #[test]
    fn log_ticks_over_many_decades_label_only_the_decades() {
        let t = log(1e-3, 1e4);
        assert_eq!(
            labels(&t),
            ["0.001", "0.01", "0.1", "1", "10", "100", "1000", "10000"]
        );
        assert_eq!(labels(&log(1e-5, 1e7))[0], "1e-5");
    }

    #[test]
    fn a_narrow_log_range_falls_back_to_linear_ticks() {
        let t = log(1.1, 1.9);
        assert!(labels(&t).len() >= 3, "{t:?}");
        assert!(t.iter().all(|t| t.value >= 1.1 && t.value <= 1.9));
    }

    #[test]
    fn linear_ticks_are_round_and_inside() {
        assert_eq!(labels(&linear(0.0, 5.0, 6)), ["0", "1", "2", "3", "4", "5"]);
        assert_eq!(
            labels(&linear(-0.0213, 0.0335, 6)),
            ["-0.02", "-0.01", "0", "0.01", "0.02", "0.03"]
        );
        assert_eq!(
            labels(&linear(-3.0e-4, 2.1e-4, 5)),
            ["-3e-4", "-2e-4", "-1e-4", "0", "1e-4", "2e-4"]
        );
        assert_eq!(
            labels(&linear(-180.0, 0.0, 4)),
            ["-150", "-100", "-50", "0"]
        );
        assert!(linear(1.0, 1.0, 5).is_empty());
        assert!(linear(f64::NAN, 1.0, 5).is_empty());
    }
}
