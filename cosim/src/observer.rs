//! Observers of a run: called at every communication point, in the spirit of libcosim's
//! observers. The CSV recorder is one ([`crate::recorder::CsvRecorder`]); a study's
//! metrics are another.
//!
//! The master reads from the FMUs, at every step, only the columns some observer asks for
//! in [`Observer::every_step_columns`] (and the connection sources); the other columns are
//! complete only in the rows that are recorded (every `record_every` steps, and the last).

use anyhow::Result;

/// Watches the rows of a run.
///
/// Two moments per communication point t_k: [`Observer::observe`] as soon as the row of
/// t_k is complete — while the instances step on to t_k+1, on a worker thread beside them,
/// hence `Send` — and [`Observer::step_complete`] after that step succeeded (or at the
/// final point). A failing step ends the run after `observe` and before `step_complete`
/// of its start time.
pub trait Observer: Send {
    /// Columns (indices into the row) this observer reads at every communication point.
    fn every_step_columns(&self) -> Vec<usize> {
        Vec::new()
    }

    /// The row of t_k.
    fn observe(&mut self, _t: f64, _row: &[f64]) {}

    /// Right after [`Observer::observe`], still beside the step from t_k: work for
    /// [`Observer::step_complete`] that may be done before the step is known to succeed,
    /// so that it is off the step's serial path (the recorder formats the row here and
    /// writes it only once the step succeeded). `recorded`: the row holds every column and
    /// will be recorded.
    fn prepare(&mut self, _k: u64, _t: f64, _row: &[f64], _recorded: bool) {}

    /// The step from t_k succeeded (`last`: t_k is the final point of the run, after the
    /// stop time was reached or an interrupt). `recorded`: the row holds every column.
    /// An error stops the run at this point.
    fn step_complete(&mut self, _k: u64, _t: f64, _row: &[f64], _recorded: bool, _last: bool) -> Result<()> {
        Ok(())
    }

    /// Asked after each completed step: `Some(reason)` stops the run at this communication
    /// point like a failing FMU (the rows so far are kept, the outcome is incomplete with
    /// this reason).
    fn stop_reason(&self) -> Option<String> {
        None
    }
}

/// No observer.
impl Observer for () {}

/// Two observers, called in order.
impl<A: Observer, B: Observer> Observer for (A, B) {
    fn every_step_columns(&self) -> Vec<usize> {
        let mut c = self.0.every_step_columns();
        c.extend(self.1.every_step_columns());
        c
    }

    fn observe(&mut self, t: f64, row: &[f64]) {
        self.0.observe(t, row);
        self.1.observe(t, row);
    }

    fn prepare(&mut self, k: u64, t: f64, row: &[f64], recorded: bool) {
        self.0.prepare(k, t, row, recorded);
        self.1.prepare(k, t, row, recorded);
    }

    fn step_complete(&mut self, k: u64, t: f64, row: &[f64], recorded: bool, last: bool) -> Result<()> {
        self.0.step_complete(k, t, row, recorded, last)?;
        self.1.step_complete(k, t, row, recorded, last)
    }

    fn stop_reason(&self) -> Option<String> {
        self.0.stop_reason().or_else(|| self.1.stop_reason())
    }
}

/// A boxed observer.
impl Observer for Box<dyn Observer> {
    fn every_step_columns(&self) -> Vec<usize> {
        (**self).every_step_columns()
    }

    fn observe(&mut self, t: f64, row: &[f64]) {
        (**self).observe(t, row);
    }

    fn prepare(&mut self, k: u64, t: f64, row: &[f64], recorded: bool) {
        (**self).prepare(k, t, row, recorded);
    }

    fn step_complete(&mut self, k: u64, t: f64, row: &[f64], recorded: bool, last: bool) -> Result<()> {
        (**self).step_complete(k, t, row, recorded, last)
    }

    fn stop_reason(&self) -> Option<String> {
        (**self).stop_reason()
    }
}

/// An observer that may be absent.
impl<T: Observer> Observer for Option<T> {
    fn every_step_columns(&self) -> Vec<usize> {
        self.as_ref().map(T::every_step_columns).unwrap_or_default()
    }

    fn observe(&mut self, t: f64, row: &[f64]) {
        if let Some(o) = self {
            o.observe(t, row);
        }
    }

    fn prepare(&mut self, k: u64, t: f64, row: &[f64], recorded: bool) {
        if let Some(o) = self {
            o.prepare(k, t, row, recorded);
        }
    }

    fn step_complete(&mut self, k: u64, t: f64, row: &[f64], recorded: bool, last: bool) -> Result<()> {
        match self {
            Some(o) => o.step_complete(k, t, row, recorded, last),
            None => Ok(()),
        }
    }

    fn stop_reason(&self) -> Option<String> {
        self.as_ref().and_then(T::stop_reason)
    }
}
