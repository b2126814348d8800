//! [`Plant::sweep`]: a parameter study of the plant, one row of metrics per run, in one call.

use super::Plant;
use super::error::Result;
use crate::study::sweep::{Sweep, SweepRows, SweepStudy};
use crate::system::engine::Registry;

impl<R: Registry> Plant<R> {
    /// Sets `study` up on the plant and checks its settings (comfort at the study's DOF, else the
    /// plant's); the kernel ([`Sweep::choose_kernel`]) and the corners ([`Sweep::check_corners`]) are
    /// checked next, then [`Sweep::for_each`] runs any slice of the runs.
    pub fn prepare_sweep(&self, study: &SweepStudy) -> Result<Sweep<'_, R>> {
        let comfort_at = study.comfort_at.as_deref().or(self.comfort_at.as_deref());
        Sweep::new(self, study, comfort_at)
    }

    /// Runs the parameter study `study` on every core: each run's varied values and metrics, in run order,
    /// on the kernel the study asks for ([`crate::study::sweep::Kernel::Auto`]: the batched one whenever
    /// every metric has a batched form).
    ///
    /// ```
    /// use qov_core::study::sweep::SweepStudy;
    /// use qov_core::time::simulate::Options;
    ///
    /// let text = "model car\nparam ms = 400 kg\nparam mu = 40 kg\nparam ks = 20000 N/m\n\
    ///             param cs = 1500 N*s/m\nparam kt = 180000 N/m\nmass body dof = zs mass = ms\n\
    ///             mass wheel dof = zu mass = mu\nroad zr\nspring ks body -- wheel\n\
    ///             damper cs body -- wheel\nspring kt wheel -- zr\nactuator fd body -- wheel\n";
    /// let plant: qov_core::Plant = qov_core::Plant::from_text("car.qov", text)?;
    /// let study = SweepStudy {
    ///     vary: vec!["ks=15000:30000:4".into()],
    ///     metrics: vec!["zs.rms".into()],
    ///     options: Options { dt: 1e-3, duration: 1.0, ..Options::default() },
    ///     ..SweepStudy::default()
    /// };
    /// let rows = plant.sweep(&study)?;
    /// assert_eq!(rows.len(), 4);
    /// assert_eq!(rows.rows()[3].values, [30000.0]);
    /// # Ok::<(), qov_core::Error>(())
    /// ```
    pub fn sweep(&self, study: &SweepStudy) -> Result<SweepRows> {
        let mut sweep = self.prepare_sweep(study)?;
        sweep.choose_kernel()?;
        let engine = sweep.check_corners()?;
        SweepRows::collect(&sweep, engine)
    }
}
