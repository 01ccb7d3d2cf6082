//! Beliefs over the uncertain part of the state, readable as numpy arrays.

use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::PyType;
use slag_core::belief::{
    Belief, Grid, HistogramBelief as CoreHistogram, ParticleBelief as CoreParticles,
};

use crate::convert::{array, bins_arg, read_array, read_matrix, read_vector, seed_arg, vector};
use crate::errors::{ConfigError, DimensionError, PyResultOf};

/// A histogram belief on a regular grid over the uncertain state.
///
/// `HistogramBelief(lower, upper, bins)` is uniform; give `probabilities`
/// (shape `bins`, any non-negative scale) or `log_density`, a callable
/// taking the `(cells, d)` array of cell centres and returning `(cells,)`
/// log densities (called once, vectorised).
#[pyclass(module = "slag._slag", frozen)]
#[derive(Clone)]
pub struct HistogramBelief {
    pub(crate) inner: CoreHistogram,
}

fn grid_from(
    lower: &Bound<'_, PyAny>,
    upper: &Bound<'_, PyAny>,
    bins: Vec<usize>,
) -> PyResultOf<Arc<Grid>> {
    let d = bins.len();
    let lower = read_vector(lower, "lower", Some(d))?;
    let upper = read_vector(upper, "upper", Some(d))?;
    Ok(Arc::new(Grid::new(lower, upper, bins)?))
}

#[pymethods]
impl HistogramBelief {
    /// Args:
    ///     lower, upper: the grid's bounds, `(d,)` each.
    ///     bins: cells per dimension (C order: the last dimension varies fastest).
    ///     probabilities: optional, shape `bins` (normalised here).
    ///     log_density: optional `f(centres (cells, d)) -> (cells,)`.
    #[new]
    #[pyo3(signature = (lower, upper, bins, *, probabilities = None, log_density = None))]
    fn new(
        lower: &Bound<'_, PyAny>,
        upper: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = bins_arg)] bins: Vec<usize>,
        probabilities: Option<&Bound<'_, PyAny>>,
        log_density: Option<&Bound<'_, PyAny>>,
    ) -> PyResultOf<Self> {
        let grid = grid_from(lower, upper, bins.clone())?;
        let inner = match (probabilities, log_density) {
            (Some(_), Some(_)) => {
                return Err(
                    ConfigError::new_err("give probabilities or log_density, not both").into(),
                );
            }
            (Some(p), None) => {
                let a = read_array(p, "probabilities")?;
                if a.shape != bins && a.shape != [grid.cell_count()] {
                    return Err(DimensionError::new_err(format!(
                        "probabilities: expected shape {bins:?}, got {:?}",
                        a.shape
                    ))
                    .into());
                }
                CoreHistogram::from_probabilities(grid, a.values)?
            }
            (None, Some(f)) => {
                let py = f.py();
                let d = grid.dim();
                let centres = array(py, grid.all_centres(), &[grid.cell_count(), d])?;
                let out = f.call1((centres,))?;
                let log_p = read_vector(&out, "log_density(centres)", Some(grid.cell_count()))?;
                CoreHistogram::from_log_probabilities(grid, log_p)?
            }
            (None, None) => CoreHistogram::uniform(grid),
        };
        Ok(Self { inner })
    }

    #[classmethod]
    fn _from_log_probabilities(
        _cls: &Bound<'_, PyType>,
        lower: &Bound<'_, PyAny>,
        upper: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = bins_arg)] bins: Vec<usize>,
        log_probabilities: &Bound<'_, PyAny>,
    ) -> PyResultOf<Self> {
        let grid = grid_from(lower, upper, bins)?;
        let log_p = read_vector(
            log_probabilities,
            "log_probabilities",
            Some(grid.cell_count()),
        )?;
        Ok(Self {
            inner: CoreHistogram::from_log_probabilities(grid, log_p)?,
        })
    }

    /// Cell probabilities, shape `bins`.
    #[getter]
    fn probabilities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(
            py,
            self.inner.probabilities().to_vec(),
            self.inner.grid().bins(),
        )
    }

    /// Natural-log cell probabilities, shape `bins`.
    #[getter]
    fn log_probabilities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(
            py,
            self.inner.log_probabilities().to_vec(),
            self.inner.grid().bins(),
        )
    }

    /// Every cell centre, `(cells, d)`, in the order of `probabilities.ravel()`.
    #[getter]
    fn centres<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let g = self.inner.grid();
        array(py, g.all_centres(), &[g.cell_count(), g.dim()])
    }

    /// The grid's lower bounds, `(d,)`.
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vector(py, self.inner.grid().lower().to_vec()).into_any()
    }

    /// The grid's upper bounds, `(d,)`.
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vector(py, self.inner.grid().upper().to_vec()).into_any()
    }

    /// Cells per dimension.
    #[getter]
    fn bins(&self) -> Vec<usize> {
        self.inner.grid().bins().to_vec()
    }

    /// The most probable cell's centre, `(d,)`.
    fn mode<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vector(py, self.inner.mode().as_slice().to_vec()).into_any()
    }

    /// The mean, `(d,)`.
    fn mean<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vector(py, self.inner.mean().as_slice().to_vec()).into_any()
    }

    /// The covariance, `(d, d)`.
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrix_array(py, &self.inner.covariance())
    }

    fn __repr__(&self) -> String {
        let grid = self.inner.grid();
        format!(
            "HistogramBelief(bins {:?} over {:?} to {:?}, mode {:?})",
            grid.bins(),
            grid.lower(),
            grid.upper(),
            self.inner.mode().as_slice()
        )
    }

    /// The probability in the grid's boundary cells (first or last bin
    /// along some axis): near 1 when the measurements point outside the
    /// grid (the truth is not in it).
    #[getter]
    fn edge_mass(&self) -> f64 {
        self.inner.edge_mass()
    }

    /// `D_KL[self ‖ other]` in nats.
    fn kl_divergence(&self, other: &Self) -> PyResultOf<f64> {
        Ok(self.inner.kl_divergence(&other.inner)?)
    }

    /// The probability within Euclidean distance `radius` of `centre`.
    ///
    /// Raises:
    ///     ConfigError: `radius` is negative or not finite.
    ///     NonFiniteError: `centre` holds NaN or infinity.
    fn ball_probability(&self, centre: &Bound<'_, PyAny>, radius: f64) -> PyResultOf<f64> {
        // (The core checks the centre's finiteness and the radius.)
        let c = read_vector(centre, "centre", Some(self.inner.dim()))?;
        Ok(self.inner.ball_probability(&c, radius)?)
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Reduced<'py>> {
        let py = slf.py();
        let b = slf.get();
        let g = b.inner.grid();
        Ok((
            slf.get_type().getattr("_from_log_probabilities")?,
            (
                vector(py, g.lower().to_vec()).into_any(),
                vector(py, g.upper().to_vec()).into_any(),
                g.bins().to_vec(),
                vector(py, b.inner.log_probabilities().to_vec()).into_any(),
            ),
        ))
    }
}

/// What `HistogramBelief.__reduce__` returns: the constructor and its arguments.
type Reduced<'py> = (
    Bound<'py, PyAny>,
    (
        Bound<'py, PyAny>,
        Bound<'py, PyAny>,
        Vec<usize>,
        Bound<'py, PyAny>,
    ),
);

/// A weighted particle belief over the uncertain state.
///
/// `ParticleBelief(particles, seed=0, log_weights=None)`: `particles` is
/// `(N, d)`; equal weights unless `log_weights` `(N,)` is given; `seed`
/// seeds the belief's own random stream (resampling, sampling).
#[pyclass(module = "slag._slag", frozen)]
#[derive(Clone)]
pub struct ParticleBelief {
    pub(crate) inner: CoreParticles,
}

#[pymethods]
impl ParticleBelief {
    #[new]
    #[pyo3(signature = (particles, *, seed = 0, log_weights = None))]
    fn new(
        particles: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = seed_arg)] seed: u64,
        log_weights: Option<&Bound<'_, PyAny>>,
    ) -> PyResultOf<Self> {
        let (values, n, d) = read_matrix(particles, "particles", None, None)?;
        let log_w = match log_weights {
            Some(w) => read_vector(w, "log_weights", Some(n))?,
            None => vec![0.0; n],
        };
        Ok(Self {
            inner: CoreParticles::with_log_weights(d, values, log_w, seed)?,
        })
    }

    /// The particles, `(N, d)`.
    #[getter]
    fn particles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(
            py,
            self.inner.particles().to_vec(),
            &[self.inner.len(), self.inner.dim()],
        )
    }

    /// Normalised weights, `(N,)`.
    #[getter]
    fn weights<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vector(py, self.inner.weights().to_vec()).into_any()
    }

    /// The effective sample size.
    #[getter]
    fn effective_sample_size(&self) -> f64 {
        self.inner.effective_sample_size()
    }

    /// The mode (the particle of highest kernel density), `(d,)`.
    fn mode<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vector(py, self.inner.mode().as_slice().to_vec()).into_any()
    }

    /// The weighted mean, `(d,)`.
    fn mean<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        vector(py, self.inner.mean().as_slice().to_vec()).into_any()
    }

    /// The weighted covariance, `(d, d)`.
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrix_array(py, &self.inner.covariance())
    }

    fn __repr__(&self) -> String {
        format!(
            "ParticleBelief({} particles, dimension {}, effective sample size {:.1}, mean {:?})",
            self.inner.len(),
            self.inner.dim(),
            self.inner.effective_sample_size(),
            self.inner.mean().as_slice()
        )
    }

    /// The probability within Euclidean distance `radius` of `centre`.
    ///
    /// Raises:
    ///     ConfigError: `radius` is negative or not finite.
    ///     NonFiniteError: `centre` holds NaN or infinity.
    fn ball_probability(&self, centre: &Bound<'_, PyAny>, radius: f64) -> PyResultOf<f64> {
        // (The core checks the centre's finiteness and the radius.)
        let c = read_vector(centre, "centre", Some(self.inner.dim()))?;
        Ok(self.inner.ball_probability(&c, radius)?)
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }
}

/// A matrix as a `(rows, cols)` numpy array (nalgebra stores columns first).
fn matrix_array<'py>(py: Python<'py>, m: &nalgebra::DMatrix<f64>) -> PyResult<Bound<'py, PyAny>> {
    array(
        py,
        m.transpose().as_slice().to_vec(),
        &[m.nrows(), m.ncols()],
    )
}

/// A core belief as its Python class (a copy), for callbacks.
pub trait ToPython {
    /// The belief as a Python `HistogramBelief` or `ParticleBelief`.
    fn to_python<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>>;
}

impl ToPython for CoreHistogram {
    fn to_python<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(Bound::new(
            py,
            HistogramBelief {
                inner: self.clone(),
            },
        )?
        .into_any())
    }
}

impl ToPython for CoreParticles {
    fn to_python<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(Bound::new(
            py,
            ParticleBelief {
                inner: self.clone(),
            },
        )?
        .into_any())
    }
}

/// Adds the belief classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<HistogramBelief>()?;
    m.add_class::<ParticleBelief>()
}
