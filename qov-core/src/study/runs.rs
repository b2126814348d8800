//! The run list of a study: the varied ranges, grid or seeded random design, and each run's values.

use crate::study::StudyError;
use crate::time::road::SplitMix64;

/// The most runs a study may have.
pub const MAX_RUNS: usize = 1_000_000_000;

/// A grid COUNT above this that MATLAB would read as START:STEP:STOP is refused unless written `n=COUNT`.
pub const MATLAB_COUNT: usize = 10;

/// SplitMix64's increment: one draw advances the state by this.
const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// One varied parameter: `NAME=START:STOP:COUNT` (grid) or `NAME=START:STOP` (random sampling).
#[derive(Debug, Clone, PartialEq)]
pub struct Range {
    /// The parameter (or controller setting) varied.
    pub name: String,
    /// First value.
    pub start: f64,
    /// Last value (inclusive).
    pub stop: f64,
    /// Grid points (`None` for random sampling).
    pub count: Option<usize>,
    /// Whether COUNT was written `n=COUNT`, so that it cannot be read as MATLAB's STOP.
    pub explicit: bool,
}

impl Range {
    /// Parses `NAME=START:STOP:COUNT` or `NAME=START:STOP`; checks the numbers are finite, not the range
    /// (see [`Range::check`]).
    pub fn parse(text: &str) -> Result<Range, StudyError> {
        let bad = |reason: String| StudyError::BadRange {
            text: text.to_string(),
            reason,
        };
        let form = "expected NAME=START:STOP:COUNT (e.g. `csky=1000:8000:8`), or NAME=START:STOP with --samples";
        let (name, rest) = text
            .split_once('=')
            .ok_or_else(|| bad(format!("no `=`; {form}")))?;
        let name = name.trim();
        if name.is_empty() {
            return Err(bad(format!("no parameter name before `=`; {form}")));
        }
        let parts: Vec<&str> = rest.split(':').map(str::trim).collect();
        if !(2..=3).contains(&parts.len()) {
            return Err(bad(format!(
                "{} `:`-separated fields after `=`; {form}",
                parts.len()
            )));
        }
        let number = |what: &str, s: &str| -> Result<f64, StudyError> {
            let v: f64 = s
                .parse()
                .map_err(|_| bad(format!("{what} `{s}` is not a number")))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(format!("{what} must be a finite number, found {s}")))
            }
        };
        let start = number("START", parts[0])?;
        let stop = number("STOP", parts[1])?;
        let explicit = parts.get(2).is_some_and(|s| s.starts_with("n="));
        let count = match parts.get(2) {
            None => None,
            Some(s) => {
                let digits = s.strip_prefix("n=").unwrap_or(s).trim();
                Some(digits.parse::<usize>().map_err(|_| {
                    bad(format!(
                        "COUNT `{s}` is not a whole number of points (e.g. `:10` or `:n=10`)"
                    ))
                })?)
            }
        };
        Ok(Range {
            name: name.to_string(),
            start,
            stop,
            count,
            explicit,
        })
    }

    /// The range as written.
    pub fn text(&self) -> String {
        match self.count {
            Some(n) if self.explicit => format!("{}={}:{}:n={n}", self.name, self.start, self.stop),
            Some(n) => format!("{}={}:{}:{n}", self.name, self.start, self.stop),
            None => format!("{}={}:{}", self.name, self.start, self.stop),
        }
    }

    /// Checks the range for a grid (`random == false`) or for random sampling.
    pub fn check(&self, random: bool) -> Result<(), StudyError> {
        let bad = |reason: String| StudyError::BadRange {
            text: self.text(),
            reason,
        };
        for (what, v) in [("START", self.start), ("STOP", self.stop)] {
            if !v.is_finite() {
                return Err(bad(format!("{what} must be a finite number, found {v}")));
            }
        }
        if self.stop < self.start {
            return Err(bad(format!(
                "the range is reversed (STOP {} < START {}); give the smaller value first",
                self.stop, self.start
            )));
        }
        if random {
            if self.count.is_some() {
                return Err(bad(
                    "--samples draws the points at random: give NAME=START:STOP, without COUNT"
                        .into(),
                ));
            }
            if self.start == self.stop {
                return Err(bad(format!(
                    "the range is empty (START = STOP = {}); widen it, or fix the value with --set",
                    self.start
                )));
            }
        } else {
            match self.count {
                None => {
                    return Err(bad(
                        "a grid needs the number of points: NAME=START:STOP:COUNT (or use --samples N)"
                            .into(),
                    ));
                }
                Some(0) => {
                    return Err(bad(
                        "COUNT is 0, so the range has no points; give COUNT >= 1".into(),
                    ));
                }
                Some(n) if n > 1 && self.start == self.stop => {
                    return Err(bad(format!(
                        "the range is empty (START = STOP = {}) but COUNT = {n} asks for {n} distinct points; \
                         widen it or use COUNT=1",
                        self.start
                    )));
                }
                Some(_) => {}
            }
        }
        Ok(())
    }

    /// MATLAB's reading of a grid range `A:B:C` as START:STEP:STOP (A to C in steps of B), when it is a
    /// range of at least two points and C, read here as a count, is above [`MATLAB_COUNT`] and not
    /// written `n=C`: its number of points and its last point.
    pub fn matlab_reading(&self) -> Option<(usize, f64)> {
        let c = self.count.filter(|&c| c > MATLAB_COUNT && !self.explicit)?;
        let (a, step, stop) = (self.start, self.stop, c as f64);
        if !(step > 0.0 && stop >= a + step) {
            return None;
        }
        let steps = ((stop - a) / step * (1.0 + 1e-12)).floor();
        // More points than a study may have: still MATLAB's reading, with the count saturated.
        let points = if steps < MAX_RUNS as f64 {
            steps as usize + 1
        } else {
            MAX_RUNS.saturating_add(1)
        };
        Some((points, a + steps * step))
    }

    /// The i-th of the grid's points (COUNT = 1: START).
    pub fn point(&self, i: usize) -> f64 {
        let n = self.count.unwrap_or(1);
        if n <= 1 {
            self.start
        } else if i + 1 >= n {
            self.stop
        } else {
            self.start + (self.stop - self.start) * i as f64 / (n - 1) as f64
        }
    }
}

/// How the runs' values are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Design {
    /// The cartesian product of the grid ranges.
    Grid,
    /// `samples` runs, each parameter uniform in its range, reproducible from `seed`.
    Random {
        /// Number of runs.
        samples: usize,
        /// The seed of the SplitMix64 stream.
        seed: u64,
    },
}

/// The runs of a study: which parameters vary, and each run's values.
#[derive(Debug, Clone, PartialEq)]
pub struct RunList {
    ranges: Vec<Range>,
    design: Design,
    total: usize,
}

impl RunList {
    /// Checks the ranges for the design and counts the runs.
    pub fn new(ranges: Vec<Range>, design: Design) -> Result<Self, StudyError> {
        if ranges.is_empty() {
            return Err(StudyError::BadDesign(
                "nothing is varied: give at least one --vary NAME=START:STOP:COUNT".into(),
            ));
        }
        let random = matches!(design, Design::Random { .. });
        for (i, r) in ranges.iter().enumerate() {
            r.check(random)?;
            if ranges[..i].iter().any(|q| q.name == r.name) {
                return Err(StudyError::BadDesign(format!(
                    "`{}` is varied twice; give one --vary per parameter",
                    r.name
                )));
            }
        }
        let total = match design {
            Design::Grid => ranges
                .iter()
                .try_fold(1usize, |n, r| n.checked_mul(r.count.unwrap_or(1)))
                .filter(|&n| n <= MAX_RUNS),
            Design::Random { samples, .. } => {
                if samples == 0 {
                    return Err(StudyError::BadDesign(
                        "--samples 0 asks for no runs; give at least 1".into(),
                    ));
                }
                Some(samples).filter(|&n| n <= MAX_RUNS)
            }
        };
        let total = total.ok_or_else(|| {
            StudyError::BadDesign(format!(
                "the study has more than {MAX_RUNS} runs; use fewer points, or split it into several studies"
            ))
        })?;
        if design == Design::Grid {
            for r in &ranges {
                if let (Some((points, last)), Some(c)) = (r.matlab_reading(), r.count) {
                    return Err(StudyError::BadRange {
                        text: r.text(),
                        reason: format!(
                            "the third number is a COUNT of points here (NAME=START:STOP:COUNT): this asks for \
                             {c} points from {} to {}, where MATLAB's START:STEP:STOP would mean {points} points from {} to {last} \
                             in steps of {}; write `{}={}:{last}:n={points}` for those {points} points, or `{}={}:{}:n={c}` \
                             for {c} points from {} to {}",
                            r.start,
                            r.stop,
                            r.start,
                            r.stop,
                            r.name,
                            r.start,
                            r.name,
                            r.start,
                            r.stop,
                            r.start,
                            r.stop
                        ),
                    });
                }
            }
        }
        Ok(RunList {
            ranges,
            design,
            total,
        })
    }

    /// Number of runs.
    pub fn len(&self) -> usize {
        self.total
    }

    /// Whether there are no runs (never: a run list has at least one).
    pub fn is_empty(&self) -> bool {
        self.total == 0
    }

    /// The ranges, in the order given.
    pub fn ranges(&self) -> &[Range] {
        &self.ranges
    }

    /// The design.
    pub fn design(&self) -> Design {
        self.design
    }

    /// The varied names, in the order given.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.ranges.iter().map(|r| r.name.as_str())
    }

    /// Writes run `run`'s value of every range into `out` (one per range).
    pub fn values(&self, run: usize, out: &mut [f64]) {
        debug_assert!(run < self.total && out.len() == self.ranges.len());
        match self.design {
            Design::Grid => {
                let mut rest = run;
                for (r, o) in self.ranges.iter().zip(out.iter_mut()).rev() {
                    let n = r.count.unwrap_or(1).max(1);
                    *o = r.point(rest % n);
                    rest /= n;
                }
            }
            Design::Random { seed, .. } => {
                let d = self.ranges.len() as u64;
                let first = (run as u64).wrapping_mul(d);
                let mut rng = SplitMix64::new(seed.wrapping_add(first.wrapping_mul(GOLDEN_GAMMA)));
                for (r, o) in self.ranges.iter().zip(out.iter_mut()) {
                    let u = rng.next_f64();
                    *o = (r.start + u * (r.stop - r.start)).min(r.stop);
                }
            }
        }
    }

    /// Run `run`'s values.
    pub fn run_values(&self, run: usize) -> Vec<f64> {
        let mut v = vec![0.0; self.ranges.len()];
        self.values(run, &mut v);
        v
    }

    /// The corners of the box the runs lie in (every START/STOP combination; for more than 10 ranges
    /// only the all-START and all-STOP corners), to check settings before the study starts.
    pub fn corners(&self) -> Vec<Vec<f64>> {
        let d = self.ranges.len();
        let ends = |r: &Range| {
            if r.count == Some(1) {
                (r.start, r.start)
            } else {
                (r.start, r.stop)
            }
        };
        if d > 10 {
            return vec![
                self.ranges.iter().map(|r| ends(r).0).collect(),
                self.ranges.iter().map(|r| ends(r).1).collect(),
            ];
        }
        let mut out: Vec<Vec<f64>> = Vec::new();
        for mask in 0..(1usize << d) {
            let c: Vec<f64> = self
                .ranges
                .iter()
                .enumerate()
                .map(|(k, r)| {
                    let (a, b) = ends(r);
                    if mask >> k & 1 == 1 { b } else { a }
                })
                .collect();
            if !out.contains(&c) {
                out.push(c);
            }
        }
        out
    }

    /// `grid 100 x 100` or `random, 1000 samples, seed 1`.
    pub fn describe(&self) -> String {
        match self.design {
            Design::Grid => format!(
                "grid {}",
                self.ranges
                    .iter()
                    .map(|r| r.count.unwrap_or(1).to_string())
                    .collect::<Vec<_>>()
                    .join(" x ")
            ),
            Design::Random { samples, seed } => {
                format!("random, {samples} samples, seed {seed} (SplitMix64)")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_points_hit_both_ends_exactly() {
        let r = Range::parse("k=1000:8000:8").unwrap();
        let pts: Vec<f64> = (0..8).map(|i| r.point(i)).collect();
        assert_eq!(
            pts,
            [
                1000.0, 2000.0, 3000.0, 4000.0, 5000.0, 6000.0, 7000.0, 8000.0
            ]
        );
        let r = Range::parse("k=0.1:0.7:7").unwrap();
        assert_eq!(r.point(6), 0.7);
        assert_eq!(Range::parse("k=3:9:1").unwrap().point(0), 3.0);
    }

    #[test]
    fn random_runs_are_draws_of_one_stream() {
        let ranges = vec![
            Range::parse("a=0:1").unwrap(),
            Range::parse("b=10:20").unwrap(),
        ];
        let list = RunList::new(
            ranges,
            Design::Random {
                samples: 5,
                seed: 42,
            },
        )
        .unwrap();
        let mut rng = SplitMix64::new(42);
        for run in 0..5 {
            let v = list.run_values(run);
            assert_eq!(v[0], rng.next_f64());
            assert_eq!(v[1], 10.0 + rng.next_f64() * 10.0);
        }
    }

    fn grid(texts: &[&str]) -> Result<RunList, StudyError> {
        let ranges = texts
            .iter()
            .map(|t| Range::parse(t))
            .collect::<Result<_, _>>()?;
        RunList::new(ranges, Design::Grid)
    }

    #[test]
    fn a_range_matlab_would_read_as_start_step_stop_is_refused_with_both_spellings() {
        // MATLAB's 0:500:5000 is 0, 500, ..., 5000 (11 points); here it would be 5000 runs over 0-500.
        let e = grid(&["csky=0:500:5000"]).unwrap_err().to_string();
        assert!(e.contains("5000 points from 0 to 500"), "{e}");
        assert!(e.contains("11 points from 0 to 5000"), "{e}");
        assert!(
            e.contains("`csky=0:5000:n=11`") && e.contains("`csky=0:500:n=5000`"),
            "{e}"
        );
        // A MATLAB range that stops short of its STOP: 0:300:1000 is 0, 300, 600, 900.
        let e = grid(&["ks=0:300:1000"]).unwrap_err().to_string();
        assert!(e.contains("`ks=0:900:n=4`"), "{e}");
        // Both suggested spellings are accepted and mean what they say.
        let matlab = grid(&["csky=0:5000:n=11"]).unwrap();
        // The suggested MATLAB spelling is accepted even where its own count would look like MATLAB's.
        assert_eq!(grid(&["a=0:100:n=101"]).unwrap().len(), 101);
        let values: Vec<f64> = (0..11).map(|r| matlab.run_values(r)[0]).collect();
        let expected: Vec<f64> = (0..11).map(|i| 500.0 * i as f64).collect();
        assert_eq!(values, expected);
        let explicit = grid(&["csky=0:500:n=5000"]).unwrap();
        assert_eq!(explicit.len(), 5000);
        assert_eq!(explicit.run_values(4999)[0], 500.0);
        assert_eq!(explicit.ranges()[0].text(), "csky=0:500:n=5000");
        assert_eq!(
            Range::parse(&explicit.ranges()[0].text()).unwrap(),
            explicit.ranges()[0]
        );
        // Counts no MATLAB range could mean, and small counts, are taken as they are.
        for ok in [
            "csky=1000:8000:100",
            "alpha=0:1:3",
            "k=0.1:0.7:7",
            "mu=-10:40:3",
        ] {
            assert!(grid(&[ok]).is_ok(), "{ok}");
        }
        // `n=` takes a whole number only.
        assert!(Range::parse("csky=0:500:n=x").is_err());
    }
}
