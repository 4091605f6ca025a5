//! numpy in and out: array-likes of any dtype in (converted to float64), float64 arrays out.

use std::borrow::Cow;

use numpy::ndarray::Array2;
use numpy::{
    AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLike1, PyArrayLike2, PyArrayMethods,
    PyReadwriteArray2,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A 1-D array-like (list, tuple, any numeric numpy dtype), as float64.
pub(crate) type In1<'py> = PyArrayLike1<'py, f64, AllowTypeChange>;
/// A 2-D array-like, as float64.
pub(crate) type In2<'py> = PyArrayLike2<'py, f64, AllowTypeChange>;

/// The values of a 1-D input, borrowed when contiguous.
pub(crate) fn slice<'a>(a: &'a In1<'_>) -> Cow<'a, [f64]> {
    match a.as_slice() {
        Ok(s) => Cow::Borrowed(s),
        Err(_) => Cow::Owned(a.as_array().to_vec()),
    }
}

/// The rows of an `(n, K)` input as `[f64; K]`, borrowed when the array is C-contiguous (numpy's
/// default), copied otherwise; `name` is the argument's name for the error.
pub(crate) fn rows<'a, const K: usize>(
    a: &'a In2<'_>,
    name: &str,
) -> PyResult<Cow<'a, [[f64; K]]>> {
    let v = a.as_array();
    if v.ncols() != K {
        return Err(PyValueError::new_err(format!(
            "{name} must have shape (n, {K}), not {:?}",
            v.shape()
        )));
    }
    // ndarray's slice exists for the standard (row-major) layout only, where the flat data
    // is whole rows of K; numpy's own would also take a Fortran-ordered array, column by column.
    if let Some(flat) = a.as_array().to_slice() {
        return Ok(Cow::Borrowed(flat.as_chunks::<K>().0));
    }
    Ok(Cow::Owned(
        v.rows()
            .into_iter()
            .map(|r| core::array::from_fn(|i| r[i]))
            .collect(),
    ))
}

/// Checks that every input of an array run has the length of the first.
pub(crate) fn same_len(lens: &[(&str, usize)]) -> PyResult<usize> {
    let n = lens.first().map_or(0, |l| l.1);
    for (name, len) in lens {
        if *len != n {
            return Err(PyValueError::new_err(format!(
                "{name} has {len} samples, {} has {n}",
                lens[0].0
            )));
        }
    }
    Ok(n)
}

/// A float64 1-D array.
pub(crate) fn out1(py: Python<'_>, v: Vec<f64>) -> Bound<'_, PyArray1<f64>> {
    v.into_pyarray(py)
}

/// A float64 `(n, K)` array from rows.
pub(crate) fn out2<const K: usize>(
    py: Python<'_>,
    rows: Vec<[f64; K]>,
) -> Bound<'_, PyArray2<f64>> {
    let n = rows.len();
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    // The shape is n x K by construction.
    Array2::from_shape_vec((n, K), flat)
        .map(|a| a.into_pyarray(py))
        .unwrap_or_else(|_| PyArray2::zeros(py, (0, K), false))
}

/// A new float64 `(n, K)` array of zeros from numpy's allocator (as [`zeros`]), for a run to
/// write its rows into.
pub(crate) fn zeros2<const K: usize>(py: Python<'_>, n: usize) -> Bound<'_, PyArray2<f64>> {
    PyArray2::zeros(py, (n, K), false)
}

/// The rows of an array from [`zeros2`] (C-contiguous by construction), to write into.
pub(crate) fn rows_mut<'a, const K: usize>(
    w: &'a mut PyReadwriteArray2<'_, f64>,
) -> PyResult<&'a mut [[f64; K]]> {
    let flat = w
        .as_slice_mut()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(flat.as_chunks_mut::<K>().0)
}

/// `[f32; K]` from `[f64; K]` (the firmware path is f32; the cast rounds to nearest).
pub(crate) fn f32s<const K: usize>(v: [f64; K]) -> [f32; K] {
    v.map(|x| x as f32)
}

/// `[f64; K]` from `[f32; K]` (exact).
pub(crate) fn f64s<const K: usize>(v: [f32; K]) -> [f64; K] {
    v.map(f64::from)
}

/// The time steps of an array run: `None` steps at the filter's fixed sample period (`step`),
/// a number is every sample's dt (s), an array (n,) gives each sample's dt (s).
pub(crate) enum Dt {
    /// The fixed sample period (`step`).
    Step,
    /// One dt for every sample, s.
    Const(f32),
    /// One dt per sample, s.
    Each(Vec<f32>),
}

impl Dt {
    /// Reads the `dt_s` argument of a run.
    pub(crate) fn from_arg(dt_s: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let Some(d) = dt_s else {
            return Ok(Self::Step);
        };
        if let Ok(x) = d.extract::<f64>() {
            return Ok(Self::Const(x as f32));
        }
        let a: In1<'_> = d.extract()?;
        Ok(Self::Each(slice(&a).iter().map(|&x| x as f32).collect()))
    }

    /// Checks an array dt's length against the samples'.
    pub(crate) fn check_len(&self, n: usize) -> PyResult<()> {
        if let Self::Each(v) = self {
            same_len(&[("samples", n), ("dt_s", v.len())])?;
        }
        Ok(())
    }

    /// The dt of sample `k`, None for `step`.
    #[inline]
    pub(crate) fn at(&self, k: usize) -> Option<f32> {
        match self {
            Self::Step => None,
            Self::Const(x) => Some(*x),
            Self::Each(v) => Some(v[k]),
        }
    }
}

/// A new float64 array of `n` zeros (numpy's allocator, which asks for huge pages on large
/// arrays: a run over 10^6 samples writes its results there, not into a Vec first).
pub(crate) fn zeros(py: Python<'_>, n: usize) -> Bound<'_, PyArray1<f64>> {
    PyArray1::zeros(py, n, false)
}

/// The inputs of an array run of a filter: a measurement per sample (NaN: none this sample),
/// an input per sample (a gyro rate, an acceleration), each with its argument's name.
pub(crate) struct Samples<'a> {
    /// Measurements (NaN: none), or None when the filter takes none.
    pub(crate) meas: Option<(&'a [f64], &'a str)>,
    /// Inputs, or None when the filter takes none (0 is passed).
    pub(crate) input: Option<(&'a [f64], &'a str)>,
}

/// The results of an array run: one array, or two (angle and bias, position and velocity).
pub(crate) type RunOut<'py> = (Bound<'py, PyArray1<f64>>, Option<Bound<'py, PyArray1<f64>>>);

/// Runs `f(measurement or None, input, dt or None for the fixed period)` over the samples,
/// writing its one or two results (`two`) per sample into new arrays. An error names the
/// sample; the samples before it have been applied.
pub(crate) fn run_samples<'py, E: core::fmt::Display>(
    py: Python<'py>,
    s: &Samples<'_>,
    dt: &Dt,
    two: bool,
    mut f: impl FnMut(Option<f32>, f32, Option<f32>) -> Result<[f32; 2], E>,
) -> PyResult<RunOut<'py>> {
    let mut lens = Vec::with_capacity(2);
    lens.extend(s.input.map(|(v, name)| (name, v.len())));
    lens.extend(s.meas.map(|(v, name)| (name, v.len())));
    let n = same_len(&lens)?;
    dt.check_len(n)?;
    let first = zeros(py, n);
    let second = two.then(|| zeros(py, n));
    {
        let mut a = first.readwrite();
        let a = a
            .as_slice_mut()
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let mut b = second.as_ref().map(|b| b.readwrite());
        let b = match b.as_mut() {
            Some(b) => Some(
                b.as_slice_mut()
                    .map_err(|e| PyValueError::new_err(e.to_string()))?,
            ),
            None => None,
        };
        // Every slice cut to n, so that the compiler sees each index in bounds.
        let meas = s.meas.map(|(m, _)| &m[..n]);
        let input = s.input.map(|(u, _)| &u[..n]);
        let a = &mut a[..n];
        let mut b = b.map(|b| &mut b[..n]);
        for k in 0..n {
            let z = meas.and_then(|m| {
                let z = m[k];
                (!z.is_nan()).then_some(z as f32)
            });
            let u = input.map_or(0.0, |u| u[k] as f32);
            let [x, y] = f(z, u, dt.at(k))
                .map_err(|e| crate::errors::at_sample::<crate::errors::EstimatorError>(k, e))?;
            a[k] = f64::from(x);
            if let Some(b) = b.as_mut() {
                b[k] = f64::from(y);
            }
        }
    }
    Ok((first, second))
}
