//! The road-spec grammar: `KIND` or `KIND:key=value,...` (`bump:height=0.05`, `iso8608:class=C,speed=20`,
//! `csv:FILE,axis=distance,speed=20`), parsed once into a [`RoadSpec`] and made into profiles for a run.
//!
//! Every setting has a default; a setting may also be given apart from the text ([`RoadSpec::set_from`],
//! as the command line's `--bump-height` or `--speed` do), but never twice.

use crate::freq::spectral::RoadSpectrum;
use crate::lang::diagnostic::did_you_mean;
use crate::model::{Model, Track};
use crate::time::road::{
    Axis, Bump, Chirp, Iso8608, Profile, RoadClass, RoadError, RoadInput, Sine, Step, Table,
};
use std::fmt;
use std::str::FromStr;

/// The road kinds, as written in a spec.
pub const ROAD_KINDS: [&str; 7] = ["bump", "step", "sine", "chirp", "iso8608", "csv", "flat"];

/// Why a road spec was refused.
#[derive(Debug, thiserror::Error)]
pub enum RoadSpecError {
    /// The text or a setting is not valid; the message names the setting and the fix.
    #[error("{message}")]
    Invalid {
        /// What is wrong, for a person.
        message: String,
    },
    /// A CSV profile could not be read.
    #[error("cannot read `{path}`: {source}")]
    Read {
        /// The path as given.
        path: String,
        /// Why.
        source: std::io::Error,
    },
}

fn invalid(message: impl Into<String>) -> RoadSpecError {
    RoadSpecError::Invalid {
        message: message.into(),
    }
}

/// A parsed road spec: the kind, the CSV file (for `csv`) and the settings given, each at most once.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadSpec {
    kind: &'static str,
    file: Option<String>,
    values: Vec<(&'static str, String)>,
}

impl Default for RoadSpec {
    /// The paper's bump.
    fn default() -> Self {
        RoadSpec::bump()
    }
}

impl fmt::Display for RoadSpec {
    /// The spec as it would be written: `bump:height=0.05`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.kind)?;
        let mut parts: Vec<String> = self.file.iter().cloned().collect();
        parts.extend(self.values.iter().map(|(k, v)| format!("{k}={v}")));
        if !parts.is_empty() {
            write!(f, ":{}", parts.join(","))?;
        }
        Ok(())
    }
}

/// `its settings are a, b` for a road with settings, ``--road KIND` takes no settings`` for one without.
fn settings_list(kind: &str, keys: &[&str]) -> String {
    if keys.is_empty() {
        format!("`--road {kind}` takes no settings")
    } else {
        format!("its settings are {}", keys.join(", "))
    }
}

/// The settings each kind takes.
fn keys_of(kind: &str) -> Option<(&'static str, &'static [&'static str])> {
    Some(match kind {
        "bump" => ("bump", &["height", "start", "length"]),
        "step" => ("step", &["height", "start", "rise"]),
        "sine" => ("sine", &["amplitude", "frequency", "start"]),
        "chirp" => ("chirp", &["amplitude", "f0", "f1", "start", "sweep"]),
        "iso8608" | "iso" => (
            "iso8608",
            &[
                "class",
                "speed",
                "seed",
                "length",
                "nmin",
                "nmax",
                "spacing",
                "taper",
                "coherence",
            ],
        ),
        "csv" => ("csv", &["axis", "speed"]),
        "flat" | "none" => ("flat", &[]),
        _ => return None,
    })
}

/// `key=value` pairs of a spec's settings.
fn pairs(text: &str) -> Result<Vec<(String, String)>, RoadSpecError> {
    text.split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|kv| {
            kv.split_once('=')
                .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
                .ok_or_else(|| {
                    invalid(format!(
                        "`{kv}` in --road is not key=value (e.g. `--road bump:height=0.05`)"
                    ))
                })
        })
        .collect()
}

impl FromStr for RoadSpec {
    type Err = RoadSpecError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let (kind, rest) = text.split_once(':').unwrap_or((text, ""));
        let kind = kind.trim();
        let Some((kind, keys)) = keys_of(kind) else {
            let hint = did_you_mean(kind, ROAD_KINDS.iter().copied())
                .map(|h| format!("; {h}"))
                .unwrap_or_default();
            return Err(invalid(format!(
                "unknown road `{kind}`: use one of {}{hint} (see `qov sim --help`)",
                ROAD_KINDS.join(", ")
            )));
        };
        let (file, inline) = if kind == "csv" {
            let (file, opts) = rest.split_once(',').unwrap_or((rest, ""));
            if file.trim().is_empty() {
                return Err(invalid("--road csv needs a file: `--road csv:profile.csv`"));
            }
            (Some(file.trim().to_string()), pairs(opts)?)
        } else {
            (None, pairs(rest)?)
        };
        let mut values = Vec::new();
        for (k, v) in inline {
            let Some(key) = keys.iter().find(|key| **key == k) else {
                let hint = did_you_mean(&k, keys.iter().copied())
                    .map(|h| format!("; {h}"))
                    .unwrap_or_default();
                return Err(invalid(format!(
                    "`{k}` is not a setting of `--road {kind}`; {}{hint}",
                    settings_list(kind, keys)
                )));
            };
            if values.iter().any(|(existing, _)| existing == key) {
                return Err(invalid(format!("`{k}` is given twice in --road")));
            }
            values.push((*key, v));
        }
        Ok(RoadSpec { kind, file, values })
    }
}

impl RoadSpec {
    fn of(kind: &'static str) -> Self {
        RoadSpec {
            kind,
            file: None,
            values: Vec::new(),
        }
    }

    /// The paper's raised-cosine bump: 3 cm, from 0.5 s, over 0.25 s.
    pub fn bump() -> Self {
        Self::of("bump")
    }

    /// A step, 3 cm at 0.5 s.
    pub fn step() -> Self {
        Self::of("step")
    }

    /// A sine, 1.5 cm at 1 Hz.
    pub fn sine() -> Self {
        Self::of("sine")
    }

    /// A linear chirp from 0.5 to 20 Hz over the run.
    pub fn chirp() -> Self {
        Self::of("chirp")
    }

    /// An ISO 8608 random road of class C at 20 m/s, seed 1.
    pub fn iso8608() -> Self {
        Self::of("iso8608")
    }

    /// A profile read from a two-column CSV file (time or distance, height in m).
    pub fn csv(path: impl Into<String>) -> Self {
        RoadSpec {
            file: Some(path.into()),
            ..Self::of("csv")
        }
    }

    /// No road input.
    pub fn flat() -> Self {
        Self::of("flat")
    }

    /// The kind: `bump`, `step`, `sine`, `chirp`, `iso8608`, `csv` or `flat`.
    pub fn kind(&self) -> &'static str {
        self.kind
    }

    /// The spec with setting `key` (e.g. `height`) given the value `value`.
    pub fn with(mut self, key: &str, value: impl fmt::Display) -> Result<Self, RoadSpecError> {
        let (_, keys) = keys_of(self.kind).expect("a known kind");
        let Some(key) = keys.iter().find(|k| **k == key) else {
            let hint = did_you_mean(key, keys.iter().copied())
                .map(|h| format!("; {h}"))
                .unwrap_or_default();
            return Err(invalid(format!(
                "`{key}` is not a setting of `--road {}`; {}{hint}",
                self.kind,
                settings_list(self.kind, keys)
            )));
        };
        if self.values.iter().any(|(k, _)| k == key) {
            return Err(invalid(format!("`{key}` is given twice in --road")));
        }
        self.values.push((key, value.to_string()));
        Ok(self)
    }

    /// Adds setting `key` from a source apart from the text (`source`, e.g. the flag `--bump-height`),
    /// which applies to the kinds `applies` only; refuses it for another kind or when the text gave it.
    pub fn set_from(
        &mut self,
        source: &str,
        key: &'static str,
        applies: &[&str],
        value: Option<String>,
    ) -> Result<(), RoadSpecError> {
        let Some(value) = value else { return Ok(()) };
        if !applies.contains(&self.kind) {
            return Err(invalid(format!(
                "{source} applies to --road {}, not to --road {}",
                applies.join(" or "),
                self.kind
            )));
        }
        if self.values.iter().any(|(k, _)| *k == key) {
            return Err(invalid(format!(
                "{source} and `{key}=` in --road {} say the same thing; give one",
                self.kind
            )));
        }
        self.values.push((key, value));
        Ok(())
    }

    fn text(&self, key: &str) -> Option<&str> {
        self.values
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, v)| v.as_str())
    }

    fn number(&self, key: &str, default: f64) -> Result<f64, RoadSpecError> {
        match self.text(key) {
            None => Ok(default),
            Some(v) => v
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    invalid(format!(
                        "`{key}` of --road {} must be a finite number, found `{v}`",
                        self.kind
                    ))
                }),
        }
    }

    /// The profile under the left track for a run of `duration` seconds (a chirp sweeps over the run, a
    /// random road covers it).
    pub fn profile(&self, duration: f64) -> Result<Profile, RoadSpecError> {
        self.profiles(duration).map(|(left, _)| left)
    }

    /// The profile under the left track, and the right track's when it differs (an ISO 8608 road with
    /// `coherence=`), for a run of `duration` seconds.
    pub fn profiles(&self, duration: f64) -> Result<(Profile, Option<Profile>), RoadSpecError> {
        let mut right = None;
        let left = match self.kind {
            "bump" => {
                let d = Bump::default();
                Profile::Bump(Bump {
                    height: self.number("height", d.height)?,
                    start: self.number("start", d.start)?,
                    duration: self.number("length", d.duration)?,
                })
            }
            "step" => {
                let d = Step::default();
                Profile::Step(Step {
                    height: self.number("height", d.height)?,
                    start: self.number("start", d.start)?,
                    rise: self.number("rise", d.rise)?,
                })
            }
            "sine" => {
                let d = Sine::default();
                Profile::Sine(Sine {
                    amplitude: self.number("amplitude", d.amplitude)?,
                    frequency: self.number("frequency", d.frequency)?,
                    start: self.number("start", d.start)?,
                })
            }
            "chirp" => {
                let d = Chirp::default();
                let start = self.number("start", d.start)?;
                Profile::Chirp(Chirp {
                    amplitude: self.number("amplitude", d.amplitude)?,
                    f_start: self.number("f0", d.f_start)?,
                    f_end: self.number("f1", d.f_end)?,
                    start,
                    sweep: self.number("sweep", (duration - start).max(1e-3))?,
                })
            }
            "iso8608" => {
                let (left, r) = self.iso8608_profiles(duration)?;
                right = r;
                left
            }
            "csv" => self.csv_profile()?,
            _ => Profile::Flat,
        };
        Ok((left, right))
    }

    fn iso8608_profiles(&self, duration: f64) -> Result<(Profile, Option<Profile>), RoadSpecError> {
        let d = Iso8608::default();
        let class = match self.text("class") {
            Some(c) => RoadClass::parse(c).map_err(|e| invalid(e.to_string()))?,
            None => d.class,
        };
        let speed = self.number("speed", d.speed)?;
        let seed = match self.text("seed") {
            Some(v) => v.parse::<u64>().map_err(|_| {
                invalid(format!(
                    "`seed` of --road iso8608 must be a whole number, found `{v}`"
                ))
            })?,
            None => d.seed,
        };
        let iso = Iso8608 {
            class,
            speed,
            seed,
            length: self.number("length", speed * duration + 1.0)?,
            n_min: self.number("nmin", d.n_min)?,
            n_max: self.number("nmax", d.n_max)?,
            spacing: self.number("spacing", d.spacing)?,
            taper: self.number("taper", d.taper)?,
        };
        let road_error = |e: RoadError| invalid(format!("--road iso8608: {e}"));
        let right = if self.text("coherence").is_some() {
            let c = self.number("coherence", 1.0)?;
            Some(Profile::Table(iso.right_track(c).map_err(road_error)?))
        } else {
            None
        };
        Ok((Profile::Table(iso.table().map_err(road_error)?), right))
    }

    fn csv_profile(&self) -> Result<Profile, RoadSpecError> {
        let path = self.file.as_deref().unwrap_or_default();
        let text = std::fs::read_to_string(path).map_err(|source| RoadSpecError::Read {
            path: path.to_string(),
            source,
        })?;
        let speed = self
            .text("speed")
            .map(|_| self.number("speed", 0.0))
            .transpose()?;
        let axis = match self.text("axis") {
            None => None,
            Some("time") => Some(Axis::Time),
            Some("distance") => Some(Axis::Distance {
                speed: speed.ok_or_else(|| {
                    invalid(format!(
                        "--road csv:{path},axis=distance needs the speed: add `,speed=20` or --speed 20"
                    ))
                })?,
            }),
            Some(other) => {
                return Err(invalid(format!(
                    "`axis` of --road csv must be `time` or `distance`, found `{other}`"
                )));
            }
        };
        let table = Table::from_csv(&text, axis, speed).map_err(|e| {
            invalid(match e {
                RoadError::MissingSpeed => format!(
                    "{path}: the profile is over distance; give the speed: `--road csv:{path},speed=20` or --speed 20"
                ),
                other => format!("{path}: {other}"),
            })
        })?;
        Ok(Profile::Table(table))
    }

    /// The road input of `model` at parameter `values` for a run of `duration` seconds: the profile on
    /// every road channel, each delayed by its `delay`, and the right track's own profile where given.
    pub fn input(
        &self,
        model: &Model,
        values: &[f64],
        duration: f64,
    ) -> Result<RoadInput, RoadSpecError> {
        let (profile, right) = self.profiles(duration)?;
        let mut road = RoadInput::for_model(model, values, profile)
            .map_err(|e| invalid(format!("--road: {e}")))?;
        if let Some(right) = right {
            if !model.roads.iter().any(|r| r.track == Track::Right) {
                return Err(invalid(format!(
                    "--road ...,coherence: model `{}` has no road channel on the right track (`road NAME track = right`)",
                    model.name
                )));
            }
            road = road
                .with_right_track(right)
                .map_err(|e| invalid(format!("--road: {e}")))?;
        }
        Ok(road)
    }
}

/// The settings of an ISO 8608 road given by its spectral density (the average over every profile of
/// the class): the settings of `iso8608` less those that shape one drawn profile.
pub const SPECTRAL_SETTINGS: [&str; 5] = ["class", "speed", "nmin", "nmax", "coherence"];

/// A road kind that is not a spectrum, refused for the spectral RMS (a time history is simulated).
fn not_spectral(text: &str, kind: &str) -> RoadSpecError {
    invalid(format!(
        "`--road {text}`: the spectral RMS needs a random road given by its spectrum, \
         `--road iso8608[:class=C,speed=20,nmin=0.011,nmax=2.83,coherence=1]`{}",
        if ["bump", "step", "sine", "chirp", "csv", "flat"].contains(&kind) {
            format!("; a `{kind}` road is a time history: run it with `qov sim --road {text}`")
        } else {
            String::new()
        }
    ))
}

impl RoadSpec {
    /// Reads `text` (the [`RoadSpec`] grammar) as a random road given by its spectrum: an `iso8608`
    /// spec's [`RoadSpec::spectrum`]; any other kind is refused first, pointing to the time-domain run.
    pub fn spectrum_of(text: &str) -> Result<RoadSpectrum, RoadSpecError> {
        let kind = text.split_once(':').map_or(text, |(kind, _)| kind).trim();
        if !matches!(keys_of(kind), Some(("iso8608", _))) {
            return Err(not_spectral(text, kind));
        }
        text.parse::<RoadSpec>()?.spectrum()
    }

    /// The spectral density of an `iso8608` spec: its class, speed, band and right-track coherence
    /// (defaults those of [`RoadSpectrum::default`]), checked; the settings that shape one drawn profile
    /// (`seed`, `length`, `spacing`, `taper`) are refused, as the spectrum is every profile's average.
    pub fn spectrum(&self) -> Result<RoadSpectrum, RoadSpecError> {
        if self.kind != "iso8608" {
            return Err(not_spectral(&self.to_string(), self.kind));
        }
        let mut road = RoadSpectrum::default();
        for (key, v) in &self.values {
            let number = || {
                v.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        invalid(format!(
                            "`{key}` of --road iso8608 must be a finite number, found `{v}`"
                        ))
                    })
            };
            match *key {
                "class" => road.class = RoadClass::parse(v).map_err(|e| invalid(e.to_string()))?,
                "speed" => road.speed = number()?,
                "nmin" => road.n_min = number()?,
                "nmax" => road.n_max = number()?,
                "coherence" => road.coherence = number()?,
                other => {
                    return Err(invalid(format!(
                        "`{other}` is not a setting of the spectral `--road iso8608`; its settings are {}; \
                         `{other}` shapes one generated profile, and the spectral RMS draws none (it is the \
                         average over every profile of the class)",
                        SPECTRAL_SETTINGS.join(", ")
                    )));
                }
            }
        }
        road.validate()
            .map_err(|e| invalid(format!("--road: {e}")))?;
        Ok(road)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spec_reads_back_as_written() {
        let spec: RoadSpec = "bump:height=0.05,start=1".parse().unwrap();
        assert_eq!(spec.kind(), "bump");
        assert_eq!(spec.to_string(), "bump:height=0.05,start=1");
        let Profile::Bump(b) = spec.profile(5.0).unwrap() else {
            panic!("a bump")
        };
        assert_eq!((b.height, b.start, b.duration), (0.05, 1.0, 0.25));
    }

    #[test]
    fn bad_specs_name_the_fix() {
        let err = |t: &str| t.parse::<RoadSpec>().unwrap_err().to_string();
        assert!(
            err("bumpy").contains("did you mean `bump`"),
            "{}",
            err("bumpy")
        );
        assert!(err("bump:heigth=1").contains("did you mean `height`"));
        assert!(err("bump:height").contains("is not key=value"));
        assert!(err("bump:height=1,height=2").contains("given twice"));
        assert!(err("csv:").contains("needs a file"));
        let nan = "sine:amplitude=nan".parse::<RoadSpec>().unwrap();
        assert!(
            nan.profile(1.0)
                .unwrap_err()
                .to_string()
                .contains("finite number")
        );
    }

    #[test]
    fn a_setting_from_elsewhere_is_given_once() {
        let mut spec: RoadSpec = "bump:height=0.05".parse().unwrap();
        let twice = spec.set_from("--bump-height", "height", &["bump"], Some("0.1".into()));
        assert!(
            twice
                .unwrap_err()
                .to_string()
                .contains("say the same thing")
        );
        let other = spec.set_from("--frequency", "frequency", &["sine"], Some("2".into()));
        assert!(
            other
                .unwrap_err()
                .to_string()
                .contains("applies to --road sine")
        );
        assert!(RoadSpec::sine().with("frequency", 2.0).is_ok());
        assert!(RoadSpec::sine().with("height", 2.0).is_err());
    }
}
