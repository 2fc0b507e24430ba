//! Conversions between Python and the core: arrays in and out, energy breakdowns, names of
//! enums, and the mapping of the core's errors to Python exceptions.
//!
//! Arrays received are converted with `numpy.asarray(x, dtype=float64)` (so lists, float32
//! and non-contiguous arrays are fine) and must have exactly the expected shape; a wrong
//! shape raises `PolytubeError` naming the expected and the received shape. Arrays
//! returned are new float64 arrays in C order, owned by Python.

use crate::{BlowUpError, PolytubeError};
use numpy::ndarray::{Array, Dimension};
use numpy::{AllowTypeChange, PyArray, PyArrayLikeDyn, PyUntypedArrayMethods};
use polytube_core::dynamics::DynamicsError;
use polytube_core::params::{Diagonals, InitialShape, IntegratorKind, ParamError, Precision};
use polytube_core::vec3::V3;
use polytube_core::EnergyTerms;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A `PolytubeError` with this message.
pub fn bad(msg: impl Into<String>) -> PyErr {
    PolytubeError::new_err(msg.into())
}

/// A parameter out of range, with the core's one-line message.
pub fn param_err(e: ParamError) -> PyErr {
    bad(e.to_string())
}

/// A run's error: `BlowUpError` for a blow-up, `PolytubeError` for everything else
/// (parameters, shapes, checkpoint formats), with the core's one-line message.
pub fn dyn_err(e: DynamicsError) -> PyErr {
    match e {
        DynamicsError::BlowUp { .. } => BlowUpError::new_err(e.to_string()),
        _ => bad(e.to_string()),
    }
}

/// An error building a run (new, or from a checkpoint): always `PolytubeError`, a blow-up
/// included (positions whose energy is not finite are bad input).
pub fn start_err(e: DynamicsError) -> PyErr {
    bad(e.to_string())
}

/// A shape as Python prints it: `(533, 3)`, `(8,)`.
pub fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Marks an array returned as state read-only, so that writing into the copy raises
/// instead of being silently lost.
pub fn readonly<'py, T: numpy::Element, D: Dimension>(
    a: Bound<'py, PyArray<T, D>>,
) -> PyResult<Bound<'py, PyArray<T, D>>> {
    let kw = PyDict::new(a.py());
    kw.set_item("write", false)?;
    a.call_method("setflags", (), Some(&kw))?;
    Ok(a)
}

/// Reads `obj` as a float64 array of exactly `shape` and returns its values in C order:
/// real numbers (not booleans, not complex numbers, which numpy would convert), every one
/// finite.
pub fn floats_in(obj: &Bound<'_, PyAny>, what: &str, shape: &[usize]) -> PyResult<Vec<f64>> {
    let py = obj.py();
    let not_numbers = |e: PyErr| {
        bad(format!(
            "{what}: expected an array of numbers of shape {}, got {}",
            shape_text(shape),
            one_line(&e.to_string())
        ))
    };
    let asarray = py.import("numpy")?.getattr("asarray")?;
    let obj = &asarray.call1((obj,)).map_err(not_numbers)?;
    let dtype = obj.getattr("dtype")?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if kind == "b" || kind == "c" {
        return Err(bad(format!(
            "{what}: expected real numbers, got an array of {} (dtype {})",
            if kind == "b" {
                "booleans"
            } else {
                "complex numbers"
            },
            dtype.str()?
        )));
    }
    let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract().map_err(not_numbers)?;
    if arr.shape() != shape {
        return Err(bad(format!(
            "{what}: expected shape {}, got {}",
            shape_text(shape),
            shape_text(arr.shape())
        )));
    }
    let values: Vec<f64> = arr.as_array().iter().copied().collect();
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        let at: Vec<String> = index_of(i, shape).iter().map(|d| d.to_string()).collect();
        return Err(bad(format!(
            "{what}: [{}] = {}: expected finite numbers",
            at.join(", "),
            values[i]
        )));
    }
    Ok(values)
}

/// The index in an array of `shape` of its `i`-th value in C order.
fn index_of(mut i: usize, shape: &[usize]) -> Vec<usize> {
    let mut at = vec![0; shape.len()];
    for (a, &d) in at.iter_mut().zip(shape).rev() {
        *a = i % d.max(1);
        i /= d.max(1);
    }
    at
}

/// Reads `obj` as positions (or velocities) of `nv` vertices: an `(nv, 3)` array.
pub fn vectors_in(obj: &Bound<'_, PyAny>, what: &str, nv: usize) -> PyResult<Vec<V3>> {
    let flat = floats_in(obj, what, &[nv, 3])?;
    Ok(flat.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

fn one_line(s: &str) -> String {
    s.lines().next().unwrap_or("").to_string()
}

/// A new array of `shape` from `flat` values in C order.
pub fn array_out<'py, D: Dimension>(
    py: Python<'py>,
    shape: D,
    flat: Vec<f64>,
) -> Bound<'py, PyArray<f64, D>> {
    let a = Array::from_shape_vec(shape, flat).expect("the shape fits the values");
    PyArray::from_owned_array(py, a)
}

/// Vectors as a new `(n, 3)` array.
pub fn vectors_out<'py>(py: Python<'py>, v: &[V3]) -> Bound<'py, PyArray<f64, numpy::Ix2>> {
    let flat: Vec<f64> = v.iter().flatten().copied().collect();
    array_out(py, numpy::Ix2(v.len(), 3), flat)
}

/// Indices as a new int64 array.
pub fn indices_out(py: Python<'_>, idx: Vec<i64>) -> Bound<'_, PyArray<i64, numpy::Ix1>> {
    PyArray::from_vec(py, idx)
}

/// The energy keys ([`crate::ENERGY_KEYS`]) and their values, as a dict.
pub fn energy_dict<'py>(py: Python<'py>, e: &EnergyTerms) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in EnergyTerms::KEYS.iter().zip(e.values()) {
        d.set_item(*k, v)?;
    }
    Ok(d)
}

/// The energy keys with one value per replica each, as a dict of `(R,)` arrays.
pub fn energy_dict_lanes<'py>(py: Python<'py>, es: &[EnergyTerms]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (t, k) in EnergyTerms::KEYS.iter().enumerate() {
        let col: Vec<f64> = es.iter().map(|e| e.values()[t]).collect();
        d.set_item(*k, PyArray::from_vec(py, col))?;
    }
    Ok(d)
}

fn pick<T: Copy>(what: &str, name: &str, all: &[T], name_of: fn(T) -> &'static str) -> PyResult<T> {
    all.iter()
        .copied()
        .find(|&t| name_of(t) == name)
        .ok_or_else(|| {
            let known: Vec<&str> = all.iter().map(|&t| name_of(t)).collect();
            bad(format!(
                "`{what}` = {name:?}: expected one of {}",
                known.join(", ")
            ))
        })
}

/// Every split of the squares.
pub const DIAGONALS: [Diagonals; 3] = [Diagonals::Crossed, Diagonals::Zigzag, Diagonals::Uniform];

/// Every integrator.
pub const INTEGRATORS: [IntegratorKind; 3] = [
    IntegratorKind::Bbk,
    IntegratorKind::Baoab,
    IntegratorKind::Gjf,
];

/// Every precision of the force kernel.
pub const PRECISIONS: [Precision; 2] = [Precision::F64, Precision::Mixed];

/// Every initial shape.
pub const INITIAL_SHAPES: [InitialShape; 6] = [
    InitialShape::Cylinder,
    InitialShape::Full,
    InitialShape::Arc,
    InitialShape::Zigzag,
    InitialShape::Helix,
    InitialShape::Random,
];

/// The split named `name` (`crossed`, `zigzag`, `uniform`).
pub fn diagonals(name: &str) -> PyResult<Diagonals> {
    pick("model.diagonals", name, &DIAGONALS, Diagonals::name)
}

/// The integrator named `name` (`bbk`, `baoab`, `gjf`).
pub fn integrator(name: &str) -> PyResult<IntegratorKind> {
    pick(
        "dynamics.integrator",
        name,
        &INTEGRATORS,
        IntegratorKind::name,
    )
}

/// The precision named `name` (`f64`, `mixed`).
pub fn precision(name: &str) -> PyResult<Precision> {
    pick("dynamics.precision", name, &PRECISIONS, Precision::name)
}

/// The initial shape named `name` (`cylinder`, `full`, `arc`, `zigzag`, `helix`, `random`).
pub fn initial_shape(name: &str) -> PyResult<InitialShape> {
    pick(
        "dynamics.initial",
        name,
        &INITIAL_SHAPES,
        InitialShape::name,
    )
}

/// A count given as a Python int: negative values are an error naming `key`.
pub fn count(key: &str, v: i64) -> PyResult<usize> {
    usize::try_from(v).map_err(|_| {
        param_err(ParamError {
            key: key.to_string(),
            value: v.to_string(),
            expected: "an integer ≥ 0".to_string(),
        })
    })
}

/// A 64-bit unsigned value given as a Python int (seeds, replica indices).
pub fn unsigned(key: &str, v: &Bound<'_, PyAny>) -> PyResult<u64> {
    v.extract::<u64>().map_err(|_| {
        bad(format!(
            "`{key}` = {}: expected an integer in 0 ≤ x < 2^64",
            v.repr().map(|r| r.to_string()).unwrap_or_default()
        ))
    })
}
