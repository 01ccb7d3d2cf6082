//! Crossing the boundary: numpy arrays in and out, Python values to and
//! from JSON and TOML values (for settings and results).

use numpy::{
    PyArray1, PyArrayDescr, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyOverflowError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::errors::{ConfigError, DimensionError};

/// A real array read from Python: its values (row-major) and shape.
pub struct Array {
    /// The values, C order.
    pub values: Vec<f64>,
    /// The shape.
    pub shape: Vec<usize>,
}

/// Reads `obj` (a numpy array or anything `numpy.asarray` accepts) as
/// float64. Integer arrays are converted; any other dtype (complex, bool,
/// string, object) is a `TypeError` naming `what`.
pub fn read_array(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Array> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        let ro = a.readonly();
        let view = ro.as_array();
        return Ok(Array {
            values: view.iter().copied().collect(),
            shape: view.shape().to_vec(),
        });
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(Array {
            values: vec![f.value()],
            shape: vec![],
        });
    }
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np.call_method1("asarray", (obj,))?;
    let untyped = arr.cast::<PyUntypedArray>()?;
    let kind = untyped.dtype().kind();
    if !matches!(kind, b'f' | b'i' | b'u') {
        return Err(PyTypeError::new_err(format!(
            "{what}: need a real (float or integer) array, got dtype {}",
            untyped.dtype()
        )));
    }
    let as_float = arr.call_method1("astype", ("float64",))?;
    let a = as_float.cast::<PyArrayDyn<f64>>()?;
    let ro = a.readonly();
    let view = ro.as_array();
    Ok(Array {
        values: view.iter().copied().collect(),
        shape: view.shape().to_vec(),
    })
}

/// Warns (a `RuntimeWarning`) if `obj`, a value a user function returned
/// (`what` names it), is a numpy array or scalar of a float type narrower
/// than float64: its values carry that type's rounding (~6e-8 relative
/// for float32), which the finite differences slag takes where a model
/// gives no derivative divide by a step of ~6e-6, leaving them accurate to
/// about 1 %. (Under `-W error` the warning is raised.)
pub fn warn_if_narrow_float(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<()> {
    let Ok(dtype) = obj.getattr("dtype") else {
        return Ok(());
    };
    let Ok(dtype) = dtype.cast::<PyArrayDescr>() else {
        return Ok(());
    };
    if dtype.kind() != b'f' || dtype.itemsize() >= 8 {
        return Ok(());
    }
    let py = obj.py();
    let message = format!(
        "{what} returned {dtype} values; slag computes in float64, and finite-difference \
         derivatives of {dtype} values keep about two digits: return float64 (or give the \
         derivatives)"
    );
    let text = std::ffi::CString::new(message.replace('\0', " ")).unwrap_or_default();
    let category = py.get_type::<pyo3::exceptions::PyRuntimeWarning>();
    PyErr::warn(py, category.as_any(), &text, 1)
}

/// Reads a vector: a 1-D array (or a scalar, when `len` is 1), of length
/// `len` if given. A wrong shape is a [`DimensionError`].
pub fn read_vector(obj: &Bound<'_, PyAny>, what: &str, len: Option<usize>) -> PyResult<Vec<f64>> {
    let a = read_array(obj, what)?;
    let ok_shape = match a.shape.len() {
        0 => len.is_none_or(|n| n == 1),
        1 => len.is_none_or(|n| a.shape[0] == n),
        _ => false,
    };
    if !ok_shape {
        return Err(DimensionError::new_err(format!(
            "{what}: expected shape ({},), got {:?}",
            len.map_or("n".to_string(), |n| n.to_string()),
            a.shape
        )));
    }
    Ok(a.values)
}

/// Reads a matrix of shape `(rows, cols)` (`None` for any), C order.
pub fn read_matrix(
    obj: &Bound<'_, PyAny>,
    what: &str,
    rows: Option<usize>,
    cols: Option<usize>,
) -> PyResult<(Vec<f64>, usize, usize)> {
    let a = read_array(obj, what)?;
    let fits = a.shape.len() == 2
        && rows.is_none_or(|r| a.shape[0] == r)
        && cols.is_none_or(|c| a.shape[1] == c);
    if !fits {
        let show = |d: Option<usize>| d.map_or("_".to_string(), |v| v.to_string());
        return Err(DimensionError::new_err(format!(
            "{what}: expected shape ({}, {}), got {:?}",
            show(rows),
            show(cols),
            a.shape
        )));
    }
    Ok((a.values, a.shape[0], a.shape[1]))
}

/// The name of `obj`'s type, for error messages (`?` if it has none).
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    obj.get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| n.to_string())
}

/// Reads a non-negative integer argument (a seed, a count): a Python int or
/// anything with `__index__` (a numpy integer). A negative value, or one
/// too large for `T`, is a [`ConfigError`] naming `what`; a value that is
/// not an integer, a `TypeError` naming it.
pub fn non_negative<T: TryFrom<u64>>(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    let py = obj.py();
    let shown = || {
        obj.repr()
            .map_or_else(|_| "?".to_string(), |r| r.to_string())
    };
    let too_large = || {
        ConfigError::new_err(format!(
            "{what}: need a non-negative integer below 2**{}, got {}",
            8 * std::mem::size_of::<T>(),
            shown()
        ))
    };
    match obj.extract::<u64>() {
        Ok(v) => T::try_from(v).map_err(|_| too_large()),
        Err(e) if e.is_instance_of::<PyOverflowError>(py) => {
            if obj.lt(0).unwrap_or(false) {
                Err(ConfigError::new_err(format!(
                    "{what}: need a non-negative integer, got {}",
                    shown()
                )))
            } else {
                Err(too_large())
            }
        }
        Err(e) if e.is_instance_of::<PyTypeError>(py) => Err(PyTypeError::new_err(format!(
            "{what}: need a non-negative integer, got {}",
            type_name(obj)
        ))),
        Err(e) => Err(e),
    }
}

/// Extractors for `#[pyo3(from_py_with = ...)]`: each reads one named
/// non-negative integer argument by [`non_negative`].
macro_rules! non_negative_args {
    ($($name:ident: $t:ty = $what:literal;)*) => {
        $(
            #[doc = concat!("The `", $what, "` argument, a non-negative integer.")]
            pub fn $name(obj: &Bound<'_, PyAny>) -> PyResult<$t> {
                non_negative(obj, $what)
            }
        )*
    };
}

non_negative_args! {
    seed_arg: u64 = "seed";
    trials_arg: u64 = "trials";
    first_seed_arg: u64 = "first_seed";
    jobs_arg: usize = "jobs";
    horizon_arg: usize = "horizon";
}

/// The `bins` argument: a sequence of positive integers (cells per
/// dimension).
pub fn bins_arg(obj: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    if obj.is_instance_of::<PyString>() {
        return Err(PyTypeError::new_err(
            "bins: need a sequence of positive integers, got str",
        ));
    }
    let items = obj.try_iter().map_err(|_| {
        PyTypeError::new_err(format!(
            "bins: need a sequence of positive integers, got {}",
            type_name(obj)
        ))
    })?;
    items
        .enumerate()
        .map(|(i, item)| {
            let item = item?;
            let what = format!("bins[{i}]");
            let not_positive = || {
                ConfigError::new_err(format!(
                    "{what}: need a positive integer (cells along dimension {i}), got {}",
                    item.repr()
                        .map_or_else(|_| "?".to_string(), |r| r.to_string())
                ))
            };
            match non_negative::<usize>(&item, &what) {
                Ok(0) => Err(not_positive()),
                Err(e)
                    if e.is_instance_of::<ConfigError>(item.py())
                        && item.lt(0).unwrap_or(false) =>
                {
                    Err(not_positive())
                }
                other => other,
            }
        })
        .collect()
}

/// A 1-D float64 numpy array.
pub fn vector<'py>(py: Python<'py>, values: Vec<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, values)
}

/// A float64 numpy array of `shape` from C-order `values`.
pub fn array<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let flat = PyArray1::from_vec(py, values);
    Ok(flat.reshape(shape.to_vec())?.into_any())
}

/// Rows of equal length as a `(rows, cols)` array; `cols` is used when
/// there are no rows. Ragged rows are a [`DimensionError`].
pub fn rows_array<'py, R: AsRef<[f64]>>(
    py: Python<'py>,
    rows: &[R],
    cols: usize,
    what: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let width = rows.first().map_or(cols, |r| r.as_ref().len());
    let mut values = Vec::with_capacity(rows.len() * width);
    for r in rows {
        let r = r.as_ref();
        if r.len() != width {
            return Err(DimensionError::new_err(format!(
                "{what}: rows of different lengths ({width} and {})",
                r.len()
            )));
        }
        values.extend_from_slice(r);
    }
    array(py, values, &[rows.len(), width])
}

/// A Python value (dict, list, str, bool, int, float, None) as JSON.
pub fn to_json(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<serde_json::Value> {
    use serde_json::Value;
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(Value::from(i));
        }
        return Ok(Value::from(obj.extract::<u64>()?));
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        // JSON has no NaN or infinity: name the value rather than pass on
        // a null that reads as a missing one.
        return serde_json::Number::from_f64(f.value())
            .map(Value::Number)
            .ok_or_else(|| {
                ConfigError::new_err(format!("`{path}`: {} is not a finite number", f.value()))
            });
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_str()?.to_string()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                ConfigError::new_err(format!("`{path}`: keys must be strings, got {k:?}"))
            })?;
            let sub = child_path(path, &key);
            map.insert(key, to_json(&v, &sub)?);
        }
        return Ok(Value::Object(map));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<Value>> = obj
            .try_iter()?
            .enumerate()
            .map(|(i, v)| to_json(&v?, &format!("{path}[{i}]")))
            .collect();
        return Ok(Value::Array(items?));
    }
    if obj.hasattr("tolist")? {
        return to_json(&obj.call_method0("tolist")?, path);
    }
    Err(ConfigError::new_err(format!(
        "`{path}`: cannot use a value of type {} here",
        obj.get_type().name()?
    )))
}

/// A JSON value as a Python value (objects as dicts).
pub fn from_json<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use pyo3::IntoPyObjectExt;
    use serde_json::Value;
    match value {
        Value::Null => Ok(py.None().into_bound(py)),
        Value::Bool(b) => b.into_bound_py_any(py),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_bound_py_any(py),
            (None, Some(u)) => u.into_bound_py_any(py),
            _ => n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py),
        },
        Value::String(s) => s.into_bound_py_any(py),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for v in items {
                list.append(from_json(py, v)?)?;
            }
            Ok(list.into_any())
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, v) in map {
                dict.set_item(k, from_json(py, v)?)?;
            }
            Ok(dict.into_any())
        }
    }
}

/// A TOML value as a Python value (tables as dicts). Unlike JSON, TOML
/// keeps `inf` and `nan`, so a configuration reads back as it was.
pub fn from_toml<'py>(py: Python<'py>, value: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    use pyo3::IntoPyObjectExt;
    use toml::Value;
    match value {
        Value::String(s) => s.into_bound_py_any(py),
        Value::Integer(i) => i.into_bound_py_any(py),
        Value::Float(f) => f.into_bound_py_any(py),
        Value::Boolean(b) => b.into_bound_py_any(py),
        Value::Datetime(d) => d.to_string().into_bound_py_any(py),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for v in items {
                list.append(from_toml(py, v)?)?;
            }
            Ok(list.into_any())
        }
        Value::Table(map) => {
            let dict = PyDict::new(py);
            for (k, v) in map {
                dict.set_item(k, from_toml(py, v)?)?;
            }
            Ok(dict.into_any())
        }
    }
}

/// Deserialises settings of type `T` from a Python dict (or `None` for
/// the defaults): missing keys keep their defaults, unknown keys and bad
/// types are a [`ConfigError`] naming them. Anything but a dict is a
/// `TypeError`, and so is a list where a group of settings (a dict) goes:
/// serde would read it by position (`[4, 8]` as the first two fields).
pub fn settings_from<T>(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<T>
where
    T: serde::de::DeserializeOwned + serde::Serialize + Default,
{
    match obj {
        None => Ok(T::default()),
        Some(o) if o.is_none() => Ok(T::default()),
        Some(o) => {
            if !o.is_instance_of::<PyDict>() {
                return Err(PyTypeError::new_err(format!(
                    "{what}: need a dict of settings, got {}",
                    type_name(o)
                )));
            }
            let value = to_json(o, "")?;
            // (The path names the field a bad type or value is in.)
            let settings: T = serde_path_to_error::deserialize(value.clone()).map_err(|e| {
                let path = e.path().to_string();
                let inner = e.into_inner();
                if path == "." {
                    ConfigError::new_err(format!("invalid {what}: {inner}"))
                } else {
                    ConfigError::new_err(format!("invalid {what}: {path}: {inner}"))
                }
            })?;
            let read = serde_json::to_value(&settings).map_err(|e| {
                crate::errors::SlagError::new_err(format!("cannot convert {what}: {e}"))
            })?;
            match list_read_as_dict(&value, &read, "") {
                Some(path) => Err(PyTypeError::new_err(format!(
                    "{what}: `{path}` is a group of settings: need a dict, got a list"
                ))),
                None => Ok(settings),
            }
        }
    }
}

/// The path of the first list in `given` that deserialised into a struct
/// (a JSON object in `read`, the settings serialised back), if any.
fn list_read_as_dict(
    given: &serde_json::Value,
    read: &serde_json::Value,
    path: &str,
) -> Option<String> {
    use serde_json::Value;
    match (given, read) {
        (Value::Array(_), Value::Object(_)) => Some(path.to_string()),
        (Value::Object(g), Value::Object(r)) => g.iter().find_map(|(k, v)| {
            r.get(k)
                .and_then(|w| list_read_as_dict(v, w, &child_path(path, k)))
        }),
        (Value::Array(g), Value::Array(r)) => g
            .iter()
            .zip(r)
            .enumerate()
            .find_map(|(i, (v, w))| list_read_as_dict(v, w, &format!("{path}[{i}]"))),
        _ => None,
    }
}

/// Serialises a value to a Python dict (through JSON).
pub fn to_python<'py, T: serde::Serialize>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let json = serde_json::to_value(value)
        .map_err(|e| crate::errors::SlagError::new_err(format!("cannot convert: {e}")))?;
    from_json(py, &json)
}

/// `path.key` (or `key` at the top).
fn child_path(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// A Python dict as a TOML table (for a configuration patch); `None`
/// values are an error naming the key (TOML has no null). Floats go
/// straight to TOML, which has `inf` and `nan` (JSON has neither): a patch
/// `{"planner": {"max_tip_depth_m": float("inf")}}` means what the TOML
/// `max_tip_depth_m = inf` means, and a NaN reaches the configuration's
/// validation, which names its field.
pub fn to_toml(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(toml::Value::Float(f.value()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                ConfigError::new_err(format!("`{path}`: keys must be strings, got {k:?}"))
            })?;
            let sub = child_path(path, &key);
            table.insert(key, to_toml(&v, &sub)?);
        }
        return Ok(toml::Value::Table(table));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items: PyResult<Vec<toml::Value>> = obj
            .try_iter()?
            .enumerate()
            .map(|(i, v)| to_toml(&v?, &format!("{path}[{i}]")))
            .collect();
        return Ok(toml::Value::Array(items?));
    }
    if !obj.is_instance_of::<PyString>() && obj.hasattr("tolist")? {
        return to_toml(&obj.call_method0("tolist")?, path);
    }
    // None, bool, int, str, or a type no configuration holds.
    json_leaf_to_toml(to_json(obj, path)?, path)
}

/// A JSON leaf (what [`to_json`] makes of None, a bool, an int or a str) as
/// TOML; [`to_toml`] walks the containers itself.
fn json_leaf_to_toml(value: serde_json::Value, path: &str) -> PyResult<toml::Value> {
    use serde_json::Value;
    Ok(match value {
        Value::Null => {
            return Err(ConfigError::new_err(format!(
                "`{path}`: None is not a configuration value (leave the key out for its default)"
            )));
        }
        Value::Bool(b) => toml::Value::Boolean(b),
        Value::Number(n) => match n.as_i64() {
            Some(i) => toml::Value::Integer(i),
            None => toml::Value::Float(n.as_f64().unwrap_or(f64::NAN)),
        },
        Value::String(s) => toml::Value::String(s),
        Value::Array(_) | Value::Object(_) => {
            return Err(ConfigError::new_err(format!(
                "`{path}`: not a configuration value"
            )));
        }
    })
}
