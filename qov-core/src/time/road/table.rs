//! Profiles given by samples: [`Table`], read from CSV or built from an ISO 8608 synthesis.

use super::{RoadError, check};

/// What a table's first column is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Axis {
    /// Time, s.
    Time,
    /// Distance along the road, m, driven over at `speed` m/s.
    Distance {
        /// Vehicle speed, m/s.
        speed: f64,
    },
}

/// A profile given by samples, interpolated linearly, held at its end values outside its range.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    axis: Axis,
    positions: Vec<f64>,
    heights: Vec<f64>,
    /// `Some((first, spacing))` when the positions are uniform, for O(1) lookup.
    uniform: Option<(f64, f64)>,
}

impl Table {
    /// A table from strictly increasing positions (s or m) and heights (m).
    pub fn new(axis: Axis, positions: Vec<f64>, heights: Vec<f64>) -> Result<Self, RoadError> {
        if let Axis::Distance { speed } = axis {
            check("csv", "speed", speed, speed > 0.0, "a positive speed (m/s)")?;
        }
        if positions.len() != heights.len() || positions.is_empty() {
            return Err(RoadError::Csv {
                line: 0,
                message: "a profile needs at least one (position, height) row".into(),
            });
        }
        if let Some(bad) = positions.iter().chain(&heights).find(|v| !v.is_finite()) {
            return Err(RoadError::Csv {
                line: 0,
                message: format!("positions and heights must be finite, found {bad}"),
            });
        }
        for (i, w) in positions.windows(2).enumerate() {
            if w[1] <= w[0] {
                return Err(RoadError::Csv {
                    line: i + 2,
                    message: format!(
                        "positions must increase strictly, but sample {} ({}) follows {}",
                        i + 2,
                        w[1],
                        w[0]
                    ),
                });
            }
        }
        let n = positions.len();
        let uniform = if n >= 2 {
            let spacing = (positions[n - 1] - positions[0]) / (n - 1) as f64;
            let tolerance = 1e-9 * spacing;
            positions
                .iter()
                .enumerate()
                .all(|(i, p)| (p - (positions[0] + i as f64 * spacing)).abs() <= tolerance)
                .then_some((positions[0], spacing))
        } else {
            None
        };
        Ok(Table {
            axis,
            positions,
            heights,
            uniform,
        })
    }

    /// A table sampled uniformly from `first` with `spacing`.
    pub fn uniform(
        axis: Axis,
        first: f64,
        spacing: f64,
        heights: Vec<f64>,
    ) -> Result<Self, RoadError> {
        let positions = (0..heights.len())
            .map(|i| first + i as f64 * spacing)
            .collect();
        Self::new(axis, positions, heights)
    }

    /// What the first column is.
    pub fn axis(&self) -> Axis {
        self.axis
    }

    /// The sample positions (s or m).
    pub fn positions(&self) -> &[f64] {
        &self.positions
    }

    /// The sample heights (m).
    pub fn heights(&self) -> &[f64] {
        &self.heights
    }

    /// The segment index i such that positions[i] <= p < positions[i + 1] (p inside the range).
    fn segment(&self, p: f64) -> usize {
        let last = self.positions.len() - 2;
        match self.uniform {
            Some((first, spacing)) => (((p - first) / spacing).floor().max(0.0) as usize).min(last),
            None => self
                .positions
                .partition_point(|&x| x <= p)
                .saturating_sub(1)
                .min(last),
        }
    }

    /// Height and slope (per unit of the axis) at position p.
    pub(super) fn at(&self, p: f64) -> (f64, f64) {
        let n = self.positions.len();
        if n == 1 || p <= self.positions[0] {
            return (self.heights[0], 0.0);
        }
        if p >= self.positions[n - 1] {
            return (self.heights[n - 1], 0.0);
        }
        let i = self.segment(p);
        let (x0, x1) = (self.positions[i], self.positions[i + 1]);
        let (y0, y1) = (self.heights[i], self.heights[i + 1]);
        let slope = (y1 - y0) / (x1 - x0);
        (y0 + slope * (p - x0), slope)
    }

    /// The axis units per second: 1 over time, the speed over distance.
    pub(super) fn scale(&self) -> f64 {
        match self.axis {
            Axis::Time => 1.0,
            Axis::Distance { speed } => speed,
        }
    }

    /// Reads a CSV profile: two columns (position, height), an optional header row, `#` comments.
    ///
    /// The axis is `axis` when given; otherwise the header's first name decides (`t`, `time`, `time_s` for
    /// time; `x`, `s`, `distance`, `distance_m`, `position` for distance), and without a header the
    /// first column is time. A distance profile needs `speed`.
    pub fn from_csv(text: &str, axis: Option<Axis>, speed: Option<f64>) -> Result<Self, RoadError> {
        let mut positions = Vec::new();
        let mut heights = Vec::new();
        let mut header_axis: Option<bool> = None; // Some(true) = distance
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let content = raw.split('#').next().unwrap_or("").trim();
            if content.is_empty() {
                continue;
            }
            let fields: Vec<&str> = content.split([',', ';', '\t']).map(str::trim).collect();
            if fields.len() < 2 {
                return Err(RoadError::Csv {
                    line,
                    message: format!("expected two columns (position, height), found `{content}`"),
                });
            }
            let numbers = (fields[0].parse::<f64>(), fields[1].parse::<f64>());
            match numbers {
                (Ok(p), Ok(h)) => {
                    if !p.is_finite() || !h.is_finite() {
                        return Err(RoadError::Csv {
                            line,
                            message: format!("values must be finite numbers, found `{content}`"),
                        });
                    }
                    if let Some(&previous) = positions.last()
                        && p <= previous
                    {
                        return Err(RoadError::Csv {
                            line,
                            message: format!(
                                "the first column must increase strictly, but {p} follows {previous}"
                            ),
                        });
                    }
                    positions.push(p);
                    heights.push(h);
                }
                _ if positions.is_empty() && header_axis.is_none() => {
                    let name = fields[0].trim_matches('"').to_ascii_lowercase();
                    header_axis = Some(match name.as_str() {
                        "t" | "time" | "time_s" | "t_s" | "time [s]" => false,
                        "x" | "s" | "distance" | "distance_m" | "position" | "x_m"
                        | "distance [m]" => true,
                        _ => {
                            return Err(RoadError::Csv {
                                line,
                                message: format!(
                                    "header column `{}` names neither time (`time`, `t`) nor distance \
                                     (`distance`, `x`)",
                                    fields[0]
                                ),
                            });
                        }
                    });
                }
                _ => {
                    return Err(RoadError::Csv {
                        line,
                        message: format!("expected two numbers, found `{content}`"),
                    });
                }
            }
        }
        let distance = match axis {
            Some(Axis::Distance { .. }) => true,
            Some(Axis::Time) => false,
            None => header_axis.unwrap_or(false),
        };
        let axis = if distance {
            let speed = match axis {
                Some(Axis::Distance { speed }) => speed,
                _ => speed.ok_or(RoadError::MissingSpeed)?,
            };
            Axis::Distance { speed }
        } else {
            Axis::Time
        };
        if positions.is_empty() {
            return Err(RoadError::Csv {
                line: text.lines().count().max(1),
                message: "no data rows".into(),
            });
        }
        Self::new(axis, positions, heights)
    }
}
