//! numpy in and out: any array-like of numbers (lists, integer arrays, strided views) read as float64 with its shape checked, and nalgebra / faer matrices written as new C-ordered float64 arrays.

use crate::errors::input;
use nalgebra::{Dim, Matrix, RawStorage};
use numpy::ndarray::{Array2, ArrayViewD};
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLikeDyn};
use pyo3::prelude::*;

/// A shape as Python prints it: `(7,)`, `(6, 7)`.
fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        s => format!(
            "({})",
            s.iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// `obj` as a float64 array (converted if needed; views keep their strides).
fn array<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
) -> PyResult<PyArrayLikeDyn<'py, f64, AllowTypeChange>> {
    obj.extract().map_err(|_| {
        let ty = obj
            .get_type()
            .name()
            .map_or_else(|_| "?".to_string(), |n| n.to_string());
        input(format!(
            "{name}: expected an array of real numbers, got a {ty} that numpy cannot read as float64"
        ))
    })
}

/// Calls `f` with the array's view after checking it has `ndim` dimensions.
fn with_view<T>(
    obj: &Bound<'_, PyAny>,
    name: &str,
    ndim: usize,
    expected: &str,
    f: impl FnOnce(ArrayViewD<'_, f64>) -> PyResult<T>,
) -> PyResult<T> {
    let a = array(obj, name)?;
    let v = a.as_array();
    if v.ndim() != ndim {
        return Err(input(format!(
            "{name} has shape {}, expected {expected}",
            shape_text(v.shape())
        )));
    }
    f(v)
}

/// A vector of exactly `n` entries.
pub fn vector(obj: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Vec<f64>> {
    let expected = shape_text(&[n]);
    with_view(obj, name, 1, &expected, |v| {
        if v.len() != n {
            return Err(input(format!(
                "{name} has shape {}, expected {expected}",
                shape_text(v.shape())
            )));
        }
        Ok(v.iter().copied().collect())
    })
}

/// A vector of `n` entries, zeros when `obj` is `None`.
pub fn vector_or_zeros(obj: Option<&Bound<'_, PyAny>>, name: &str, n: usize) -> PyResult<Vec<f64>> {
    match obj {
        Some(o) if !o.is_none() => vector(o, name, n),
        _ => Ok(vec![0.0; n]),
    }
}

/// A 2-D array as rows, each of `cols` entries when `cols` is given.
pub fn rows(obj: &Bound<'_, PyAny>, name: &str, cols: Option<usize>) -> PyResult<Vec<Vec<f64>>> {
    let expected = cols.map_or("(rows, cols)".to_string(), |c| format!("(rows, {c})"));
    with_view(obj, name, 2, &expected, |v| {
        if let Some(c) = cols
            && v.shape()[1] != c
        {
            return Err(input(format!(
                "{name} has shape {}, expected {expected}",
                shape_text(v.shape())
            )));
        }
        Ok(v.outer_iter()
            .map(|r| r.iter().copied().collect())
            .collect())
    })
}

/// A 2-D array as a faer matrix (any shape; the solvers check theirs).
pub fn faer_matrix(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<faer::Mat<f64>> {
    with_view(obj, name, 2, "a 2-D array", |v| {
        Ok(faer::Mat::from_fn(v.shape()[0], v.shape()[1], |i, j| {
            v[[i, j]]
        }))
    })
}

/// A new `(rows, cols)` float64 array with the entries of a nalgebra matrix.
pub fn from_nalgebra<'py, R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    py: Python<'py>,
    m: &Matrix<f64, R, C, S>,
) -> Bound<'py, PyArray2<f64>> {
    PyArray2::from_owned_array(
        py,
        Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]),
    )
}

/// A new 1-D float64 array with the entries of a nalgebra vector (or any column matrix).
pub fn vector_from_nalgebra<'py, R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
    py: Python<'py>,
    m: &Matrix<f64, R, C, S>,
) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_iter(py, m.iter().copied())
}

/// A new `(rows, cols)` float64 array with the entries of a faer matrix.
pub fn from_faer<'py>(py: Python<'py>, m: faer::MatRef<'_, f64>) -> Bound<'py, PyArray2<f64>> {
    PyArray2::from_owned_array(
        py,
        Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]),
    )
}

/// A new `(len(rows), width)` float64 array from equally long rows.
pub fn from_rows<'py>(
    py: Python<'py>,
    rows: &[Vec<f64>],
    width: usize,
) -> Bound<'py, PyArray2<f64>> {
    PyArray2::from_owned_array(
        py,
        Array2::from_shape_fn((rows.len(), width), |(i, j)| rows[i][j]),
    )
}
