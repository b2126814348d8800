//! The road under every channel of a model, each channel on its track and with its own delay.

use super::{Profile, RoadError};
use crate::model::{Model, Track};

/// The road under every channel of a model: the left track's profile, optionally a different right track's,
/// each channel following its track (`road ... track = right`) with its own delay.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadInput {
    profile: Profile,
    right: Option<Profile>,
    delays: Vec<f64>,
    tracks: Vec<Track>,
}

impl RoadInput {
    /// A profile with explicit per-channel delays (s).
    pub fn new(profile: Profile, delays: Vec<f64>) -> Result<Self, RoadError> {
        profile.validate()?;
        for (i, d) in delays.iter().enumerate() {
            if !d.is_finite() || *d < 0.0 {
                return Err(RoadError::BadDelay {
                    channel: format!("#{i}"),
                    value: *d,
                });
            }
        }
        let tracks = vec![Track::Left; delays.len()];
        Ok(RoadInput {
            profile,
            right: None,
            delays,
            tracks,
        })
    }

    /// A profile for every road channel of `model`, each delayed by its `delay = ...` expression
    /// evaluated at the parameter values `values` (declaration order); no delay means 0.
    pub fn for_model(model: &Model, values: &[f64], profile: Profile) -> Result<Self, RoadError> {
        profile.validate()?;
        let lookup = |name: &str| model.parameter_index(name).map_or(f64::NAN, |i| values[i]);
        let mut delays = Vec::with_capacity(model.roads.len());
        for road in &model.roads {
            let d = road.delay.as_ref().map_or(0.0, |e| e.evaluate(&lookup));
            if !d.is_finite() || d < 0.0 {
                return Err(RoadError::BadDelay {
                    channel: road.name.clone(),
                    value: d,
                });
            }
            delays.push(d);
        }
        let tracks = model.roads.iter().map(|r| r.track).collect();
        Ok(RoadInput {
            profile,
            right: None,
            delays,
            tracks,
        })
    }

    /// The same road with a different profile under the right track (channels declared `track = right`).
    pub fn with_right_track(mut self, right: Profile) -> Result<Self, RoadError> {
        right.validate()?;
        self.right = Some(right);
        Ok(self)
    }

    /// The right track's profile, when it differs from the left's.
    pub fn right_track(&self) -> Option<&Profile> {
        self.right.as_ref()
    }

    /// The profile.
    pub fn profile(&self) -> &Profile {
        &self.profile
    }

    /// Each channel's delay, s.
    pub fn delays(&self) -> &[f64] {
        &self.delays
    }

    /// Number of channels.
    pub fn channels(&self) -> usize {
        self.delays.len()
    }

    /// Writes every channel's height and velocity at time t.
    #[inline]
    pub fn sample(&self, t: f64, heights: &mut [f64], rates: &mut [f64]) {
        for (((d, track), h), r) in self
            .delays
            .iter()
            .zip(&self.tracks)
            .zip(heights.iter_mut())
            .zip(rates.iter_mut())
        {
            let profile = match (track, &self.right) {
                (Track::Right, Some(right)) => right,
                _ => &self.profile,
            };
            let (height, rate) = profile.evaluate(t - d);
            *h = height;
            *r = rate;
        }
    }
}
