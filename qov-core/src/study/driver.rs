//! The parallel driver: a study's runs on every core, their results handed on in run order.

/// Runs `job` for every index of `runs` on all cores (rayon's global pool), `chunk` runs at a time,
/// and hands the results to `sink` in run order, so memory stays bounded by one chunk. Stops at the
/// first error of a job or of the sink.
pub fn run_ordered<T, E, J, S>(
    runs: std::ops::Range<usize>,
    chunk: usize,
    job: J,
    mut sink: S,
) -> Result<(), E>
where
    T: Send,
    E: Send,
    J: Fn(usize) -> Result<T, E> + Sync + Send,
    S: FnMut(usize, T) -> Result<(), E>,
{
    use rayon::prelude::*;
    let chunk = chunk.max(1);
    let mut start = runs.start;
    while start < runs.end {
        let end = start.saturating_add(chunk).min(runs.end);
        let results: Vec<T> = (start..end)
            .into_par_iter()
            .map(&job)
            .collect::<Result<_, E>>()?;
        for (k, r) in results.into_iter().enumerate() {
            sink(start + k, r)?;
        }
        start = end;
    }
    Ok(())
}
