//! A sweep's window of runs on the batched kernel: the runs grouped by the parameter values their
//! setup depends on (hashed keys), the setups kept across windows ([`SetupCache`]), each group's
//! controller measurements and road made once, and the batches of lanes.
//!
//! Runs with the same values of the parameters the model uses (they may differ in controller settings
//! and in parameters of role `Unused`) share one [`Setup`] and one set of controller measurements and
//! road, and are batched together, so a batch's lanes share its matrices; the runs left over go into
//! mixed batches. A run's result does not depend on its lane's neighbours. A run the batch cannot take
//! or finish (its parameters, law, controller, road or setup fail, or its state stops being finite) runs
//! on the scalar path, which gives its error.

use super::batch::{LANES, LANES_F32, Lane, Outcome, Plan, Setup};
use super::sweep::{Precision, RunLaw, Sweep, SweepRow, SweepStudyError};
use crate::model::{ParameterSet, Role};
use crate::plant::error::Result;
use crate::system::engine::Registry;
use crate::time::control::{ActuatorSensors, Suspension};
use crate::time::road::RoadInput;
use rayon::prelude::*;
use std::collections::HashMap;
use std::hash::BuildHasherDefault;
use std::sync::{Arc, Mutex};

/// The most parameter setups [`SetupCache`] keeps before it starts over.
const SETUP_CACHE: usize = 8192;

/// The batched path's parameter setups by parameter values (their bits), shared by the windows of a
/// sweep; `None` where the setup failed (such runs go to the scalar path, which gives the error).
#[derive(Debug, Default)]
pub(super) struct SetupCache(Mutex<HashMap<Vec<u64>, Option<Arc<Setup>>>>);

/// A hasher for keys that are hashes already: the key itself.
#[derive(Default)]
struct Prehashed(u64);

impl std::hash::Hasher for Prehashed {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = self.0.rotate_left(8) ^ u64::from(b);
        }
    }

    fn write_u64(&mut self, v: u64) {
        self.0 = v;
    }
}

/// A run's values, and when it could be set up its parameters and control law, its setup key (the
/// values of the parameters the model's equations use: the setup does not depend on controller gains
/// kept beside the model, role `Unused`) and the key's hash.
type Prepared = (Vec<f64>, Option<(RunLaw, Vec<u64>, u64)>);

/// Runs by setup key, in order of first appearance: each group's key and its members (indices into
/// the window).
type Groups<'k> = Vec<(&'k [u64], Vec<usize>)>;

/// A group's controller measurements and road.
type Shared = Option<(Arc<[ActuatorSensors]>, RoadInput)>;

impl<R: Registry> Sweep<'_, R> {
    /// The rows of runs `runs`, in order, on the batched kernel `plan`, on every core, each mapped by
    /// `map` on the core that made it.
    pub(super) fn rows_batched<T, M>(
        &self,
        plan: &Plan<'_>,
        cache: &SetupCache,
        runs: std::ops::Range<usize>,
        map: &M,
    ) -> Result<Vec<T>>
    where
        T: Send,
        M: Fn(SweepRow) -> T + Sync + Send,
    {
        let prepared = self.prepare(runs.clone());
        let groups = group(&prepared);
        let first = |g: usize| -> &ParameterSet {
            let ((p, _, _), _, _) = prepared[groups[g].1[0]]
                .1
                .as_ref()
                .expect("grouped runs are ready");
            p
        };
        let setups = self.setups(plan, cache, &groups, first)?;
        // A group's controller measurements and road, made once: they depend only on parameters the
        // model uses (a parameter of role `Unused` is in no kinematics and no delay), which the
        // group's runs share.
        let model = self.plant.model();
        let shared: Vec<Shared> = (0..groups.len())
            .into_par_iter()
            .map(|g| {
                let p = first(g);
                let road = self.road(p).ok()?;
                Some((ActuatorSensors::resolve(model, p.values()).into(), road))
            })
            .collect();
        let mut group_of_run = vec![usize::MAX; prepared.len()];
        for (g, (_, members)) in groups.iter().enumerate() {
            for &k in members {
                group_of_run[k] = g;
            }
        }
        let controllers: Vec<Option<Suspension>> = prepared
            .par_iter()
            .zip(&group_of_run)
            .map(|((_, ready), &g)| {
                let ((_, law, limits), _, _) = ready.as_ref()?;
                let (sensors, _) = shared.get(g)?.as_ref()?;
                Suspension::with_sensors(model, *law, *limits, sensors.clone()).ok()
            })
            .collect();
        let batches = batches(&groups, &setups, &shared, &controllers, self.precision);
        let done: Vec<Vec<(usize, Outcome)>> = batches
            .par_iter()
            .map(|batch| {
                let lanes: Vec<Lane<'_>> = batch
                    .iter()
                    .map(|&(g, k)| Lane {
                        setup: setups[g].as_deref().expect("set up"),
                        controller: controllers[k].as_ref().expect("a controller"),
                        road: &shared[g].as_ref().expect("measurements and road").1,
                    })
                    .collect();
                let outcomes = match self.precision {
                    Precision::F64 => plan.run_lanes::<LANES>(&lanes),
                    Precision::F32 => plan.run_lanes_in::<f32, LANES_F32>(&lanes),
                };
                batch.iter().map(|&(_, k)| k).zip(outcomes).collect()
            })
            .collect();
        let mut outcomes: Vec<Option<Outcome>> = vec![None; prepared.len()];
        for (k, o) in done.into_iter().flatten() {
            outcomes[k] = Some(o);
        }
        // By value: each run's preparation is dropped on the core that made its row, not afterwards on
        // one.
        prepared
            .into_par_iter()
            .zip(outcomes)
            .enumerate()
            .map(|(i, ((values, _), outcome))| {
                let run = runs.start + i;
                match outcome {
                    Some(Outcome::Metrics(metrics)) => Ok(map(SweepRow {
                        run,
                        values,
                        metrics,
                    })),
                    _ => self.row(run).map(map),
                }
            })
            .collect()
    }

    /// Each run's values and, where it can be set up, its law, setup key and the key's hash, made on
    /// every core.
    fn prepare(&self, runs: std::ops::Range<usize>) -> Vec<Prepared> {
        let params = &self.plant.model().parameters;
        let key = |p: &ParameterSet| {
            params
                .iter()
                .zip(p.values())
                .filter(|(d, _)| d.role != Role::Unused)
                .map(|(_, v)| v.to_bits())
                .collect::<Vec<u64>>()
        };
        runs.into_par_iter()
            .map(|run| {
                let values = self.runs.run_values(run);
                let ready = self.law(&values).ok().map(|law| {
                    let k = key(&law.0);
                    let h = std::hash::BuildHasher::hash_one(
                        &BuildHasherDefault::<std::hash::DefaultHasher>::default(),
                        &k,
                    );
                    (law, k, h)
                });
                (values, ready)
            })
            .collect()
    }

    /// The setup of every group: from `cache`, else built (on every core) from the group's first run's
    /// parameters (`first`), and added to the cache.
    fn setups<'k>(
        &self,
        plan: &Plan<'_>,
        cache: &SetupCache,
        groups: &Groups<'k>,
        first: impl Fn(usize) -> &'k ParameterSet + Sync,
    ) -> Result<Vec<Option<Arc<Setup>>>> {
        let missing: Vec<usize> = {
            let known = cache.0.lock().map_err(|_| SweepStudyError::Poisoned)?;
            (0..groups.len())
                .filter(|&g| !known.contains_key(groups[g].0))
                .collect()
        };
        let built: Vec<(Vec<u64>, Option<Arc<Setup>>)> = missing
            .par_iter()
            .map(|&g| {
                let p = first(g);
                let setup = self
                    .numeric(p)
                    .and_then(|numeric| plan.setup(&numeric, p.values()).ok())
                    .map(Arc::new);
                (groups[g].0.to_vec(), setup)
            })
            .collect();
        let mut known = cache.0.lock().map_err(|_| SweepStudyError::Poisoned)?;
        let mut fresh: HashMap<Vec<u64>, Option<Arc<Setup>>> = built.into_iter().collect();
        // This window's setups are taken before the cache may start over, so that a group it knew is
        // not left without one (its runs would go to the scalar path).
        let setups: Vec<Option<Arc<Setup>>> = groups
            .iter()
            .map(|(key, _)| match fresh.get(*key) {
                Some(s) => s.clone(),
                None => known.get(*key).cloned().flatten(),
            })
            .collect();
        if known.len() + fresh.len() > SETUP_CACHE {
            // Start over with this window's setups.
            known.clear();
            for ((key, _), setup) in groups.iter().zip(&setups) {
                known.insert(key.to_vec(), setup.clone());
            }
        }
        known.extend(fresh.drain());
        Ok(setups)
    }
}

/// The ready runs by setup key, in order of first appearance. A run with its predecessor's key (as a
/// sweep's innermost controller gain gives) joins its group without a look-up; else its key's hash,
/// made on every core, finds the groups to compare it with (this loop runs on one).
fn group(prepared: &[Prepared]) -> Groups<'_> {
    let mut groups: Groups<'_> = Vec::new();
    let mut group_of: HashMap<u64, Vec<usize>, BuildHasherDefault<Prehashed>> = HashMap::default();
    let mut last: Option<(&[u64], usize)> = None;
    for (k, (_, ready)) in prepared.iter().enumerate() {
        if let Some((_, key, hash)) = ready {
            let g = match last {
                Some((previous, g)) if previous == key.as_slice() => g,
                _ => {
                    let same_hash = group_of.entry(*hash).or_default();
                    match same_hash.iter().find(|&&g| groups[g].0 == key.as_slice()) {
                        Some(&g) => g,
                        None => {
                            groups.push((key, Vec::new()));
                            same_hash.push(groups.len() - 1);
                            groups.len() - 1
                        }
                    }
                }
            };
            last = Some((key, g));
            groups[g].1.push(k);
        }
    }
    groups
}

/// The batches, `(group, run)` pairs: each group's runs with a setup, a road and a controller in lanes
/// of the precision's width, then the rest of every group mixed.
fn batches(
    groups: &Groups<'_>,
    setups: &[Option<Arc<Setup>>],
    shared: &[Shared],
    controllers: &[Option<Suspension>],
    precision: Precision,
) -> Vec<Vec<(usize, usize)>> {
    let width = precision.lanes();
    let mut batches: Vec<Vec<(usize, usize)>> = Vec::new();
    let mut rest: Vec<(usize, usize)> = Vec::new();
    for (g, (_, members)) in groups.iter().enumerate() {
        if setups[g].is_none() || shared[g].is_none() {
            continue;
        }
        let members: Vec<usize> = members
            .iter()
            .copied()
            .filter(|&k| controllers[k].is_some())
            .collect();
        let mut chunks = members.chunks_exact(width);
        batches.extend(chunks.by_ref().map(|c| c.iter().map(|&k| (g, k)).collect()));
        rest.extend(chunks.remainder().iter().map(|&k| (g, k)));
    }
    batches.extend(rest.chunks(width).map(<[_]>::to_vec));
    batches
}
