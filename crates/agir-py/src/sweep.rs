//! The experiments of `agir repro` for `agir.sweep`: the runs of one experiment, each trained
//! by a call that releases the GIL (so a Ray worker process trains one run in Rust), then the
//! report `agir repro` writes.

use agir_lab::experiments::sweep::{Sweep, SweepRequest};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// An experiment of `agir repro` as a list of runs.
#[pyclass(name = "Sweep", module = "agir._agir", frozen)]
pub struct PySweep {
    sweep: Sweep,
}

#[pymethods]
impl PySweep {
    /// `Sweep(request_json, command)`: the experiment's options as JSON (`experiment`,
    /// `scale`, `seeds`, `out`, `methods`, `frames`, `env`, `rewardless`, `sets`), checked.
    #[new]
    fn new(request_json: &str, command: &str) -> PyResult<PySweep> {
        let req: SweepRequest = serde_json::from_str(request_json)
            .map_err(|e| PyValueError::new_err(format!("sweep options: {e}")))?;
        let sweep = Sweep::new(req, command.to_string())
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(PySweep { sweep })
    }

    /// The experiment's name.
    #[getter]
    fn experiment(&self) -> &'static str {
        self.sweep.name()
    }

    /// The output directory.
    #[getter]
    fn out(&self) -> String {
        self.sweep.out().display().to_string()
    }

    /// Every run as `(method, seed, run directory)`, in the experiment's order.
    fn runs(&self) -> PyResult<Vec<(String, u64, String)>> {
        let runs = self
            .sweep
            .runs()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(runs
            .into_iter()
            .map(|r| (r.method, r.seed, r.dir.display().to_string()))
            .collect())
    }

    /// Whether each run has trained its whole budget.
    fn finished(&self) -> PyResult<Vec<bool>> {
        self.sweep
            .finished()
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// Trains (or resumes, or only reads back) run `index`, the GIL released.
    fn train(&self, py: Python<'_>, index: usize) -> PyResult<()> {
        let sweep = &self.sweep;
        py.allow_threads(|| sweep.train(index))
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// Once every run has finished: writes `summary.json` and the figures as `agir repro`
    /// does, and returns the lines it prints.
    fn report(&self, py: Python<'_>) -> PyResult<Vec<String>> {
        let sweep = &self.sweep;
        py.allow_threads(|| sweep.report())
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
}
