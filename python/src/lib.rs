//! `cropdust` for Python: the cropdust core at full speed, with NumPy arrays in and out.
//!
//! A thin layer over the CLI's own code (crate `cropdust-host`): scenarios are read and written
//! by `io` (no second parser), `evaluate` and `landings` are `simulate`'s evaluation,
//! `evaluate_many` is `batch`'s parallel path, `optimize` is `optimize`'s GA driver and
//! `release_timing`, `replay` and `Planner` ([`timing`]) are `release-timing`'s flight-stack
//! mode and `replay`'s loop, so every result has the same bits as the command that computes
//! it. Errors carry the one-line message
//! the CLI prints, as `cropdust.Error` (a `ValueError`).
//!
//! Long computations run with the interpreter detached (`Python::detach`, formerly
//! `allow_threads`): other Python threads run meanwhile, and the rayon workers never touch
//! Python objects.
//!
//! Choices the model leaves to the bindings:
//! * A design is a mapping of the 13 variables of MODEL.md 5 by name (`cropdust.VAR_NAMES`);
//!   a variable left out takes its value from the centre of the scenario's bounds (the seed
//!   bounds for its `T`; the drone's for `drone`), the design `simulate` starts from without
//!   `--design`.
//! * An outcome is the `outcome` object of `simulate --json` followed by the fields of its
//!   `spray` object (MODEL.md 10: volumes, volume fractions, D_V0.1/0.5/0.9), one flat dict
//!   (`cropdust.OUTCOME_FIELDS` then `cropdust.SPRAY_FIELDS`); `evaluate_many` gives the same
//!   keys as arrays.
//! * Real-valued results are `float64` (the `f32` values converted exactly, as the CLI prints
//!   them); counters keep their width (`uint32`, `uint64`), flags are `bool` and fates are
//!   strings (`<U12`, one of `cropdust.FATES`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use cropdust_core::eval::VectorIsa;
use cropdust_core::{Design, Fate, NVARS, Outcome, ParcelRecord, Real, VAR_NAMES};
use cropdust_host::batch;
use cropdust_host::cli_error::CliError;
use cropdust_host::evaluation::{self, HostEvaluator, OUTCOME_FIELDS};
use cropdust_host::io::{self, HostScenario};
use cropdust_host::optimize::{self as host_optimize, HostRecord};
use cropdust_host::simulate::{LANDING_COLUMNS, spectrum_name, spray_json};

mod timing;
use numpy::{PyArray1, PyFixedUnicode, PyReadonlyArray2};
use pyo3::exceptions::{PyException, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyMapping, PyString, PyTuple};

pyo3::create_exception!(
    cropdust,
    Error,
    PyValueError,
    "Invalid input (a scenario, design, setting or file). The message is the one line the \
     `cropdust` command prints for the same input."
);

pyo3::create_exception!(
    cropdust,
    StopOptimization,
    PyException,
    "Raise from an `optimize` callback to end the run after the current generation: `optimize` \
     then returns the result so far instead of raising."
);

/// A CLI error as a Python exception: bad input (exit code 2) is `cropdust.Error`, a failed
/// check (exit code 1) a `RuntimeError`.
pub(crate) fn py_err(e: CliError) -> PyErr {
    if e.exit_code() == 2 {
        Error::new_err(e.to_string())
    } else {
        PyRuntimeError::new_err(e.to_string())
    }
}

pub(crate) fn input_err(msg: impl Into<String>) -> PyErr {
    py_err(CliError::input(msg))
}

/// The precision an evaluation runs in.
#[derive(Clone, Copy)]
enum Precision {
    F32,
    F64,
}

fn precision(s: &str) -> PyResult<Precision> {
    match s {
        "f32" => Ok(Precision::F32),
        "f64" => Ok(Precision::F64),
        _ => Err(input_err(format!(
            "precision {s:?}: expected \"f32\" (production) or \"f64\""
        ))),
    }
}

/// A real type the bindings evaluate in, with its evaluator cache in [`Scenario`].
trait Prec: Real + Send {
    fn cache(s: &Scenario) -> &Mutex<Option<Box<HostEvaluator<Self>>>>;
}

impl Prec for f32 {
    fn cache(s: &Scenario) -> &Mutex<Option<Box<HostEvaluator<f32>>>> {
        &s.ev32
    }
}

impl Prec for f64 {
    fn cache(s: &Scenario) -> &Mutex<Option<Box<HostEvaluator<f64>>>> {
        &s.ev64
    }
}

/// A scenario: the physics, wind, target field, cost weights, integrator and horizon that
/// designs are evaluated on (MODEL.md 1-7; TOML keys in host/FORMATS.md).
///
/// ``Scenario()`` is the built-in ``seed``; ``Scenario("script")`` another built-in (see
/// ``Scenario.builtins()``); ``Scenario.from_file(path)`` and ``Scenario.from_toml(text)`` read
/// the CLI's TOML format with the CLI's own parser; ``Scenario.load(name_or_path)`` does what
/// ``--scenario`` does. Immutable; safe to share between threads.
#[pyclass(module = "cropdust", name = "Scenario", frozen)]
pub struct Scenario {
    h: HostScenario,
    /// An evaluator per precision, built on first use and reused by calls that find it free
    /// (evaluations do not depend on what an evaluator computed before).
    ev32: Mutex<Option<Box<HostEvaluator<f32>>>>,
    ev64: Mutex<Option<Box<HostEvaluator<f64>>>>,
}

impl Scenario {
    fn wrap(h: HostScenario) -> PyResult<Self> {
        // Build the production evaluator now, so that a scenario the core refuses is refused
        // where it is made, with the CLI's message.
        let ev = evaluation::evaluator::<f32>(&h).map_err(py_err)?;
        Ok(Scenario {
            h,
            ev32: Mutex::new(Some(Box::new(ev))),
            ev64: Mutex::new(None),
        })
    }

    /// Runs `f` on this scenario's cached evaluator, or on a fresh one when another thread is
    /// using it.
    fn with_evaluator<R: Prec, T>(
        &self,
        f: impl FnOnce(&mut HostEvaluator<R>) -> Result<T, CliError>,
    ) -> Result<T, CliError> {
        match R::cache(self).try_lock() {
            Ok(mut slot) => {
                let ev = match slot.take() {
                    Some(ev) => ev,
                    None => Box::new(evaluation::evaluator::<R>(&self.h)?),
                };
                let ev = slot.insert(ev);
                f(ev)
            }
            Err(_) => f(&mut evaluation::evaluator::<R>(&self.h)?),
        }
    }

    /// The design `cropdust simulate` starts from without `--design`: the centre of the
    /// scenario's own bounds (the drone's for `drone`, the seed's for this `T` otherwise).
    fn base_design(&self) -> PyResult<[f64; NVARS]> {
        let (d, _) = io::DesignArgs::default()
            .load_host(&self.h)
            .map_err(py_err)?;
        Ok(d.to_array())
    }
}

/// A design as a dict keyed by variable name.
fn design_dict<'py>(py: Python<'py>, a: &[f64; NVARS]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (n, x) in VAR_NAMES.iter().zip(a) {
        d.set_item(n, x)?;
    }
    Ok(d)
}

#[pymethods]
impl Scenario {
    /// The built-in scenario ``name`` (default ``"seed"``; see ``Scenario.builtins()``), with
    /// its explicit target points where it has them (the ``drone``'s plant grid), as
    /// ``--scenario NAME`` selects it.
    #[new]
    #[pyo3(signature = (name = "seed"))]
    fn new(name: &str) -> PyResult<Self> {
        // With the built-in's own target points (the drone's plants).
        let h = io::builtin_host(name).ok_or_else(|| {
            input_err(format!(
                "scenario {name:?} is not a built-in scenario (expected one of: {}; \
                 Scenario.from_file reads a TOML file)",
                io::BUILTIN.map(|b| b.0).join(", ")
            ))
        })?;
        Self::wrap(h)
    }

    /// What ``--scenario NAME|FILE`` selects: a built-in name that is not an existing file, or
    /// a TOML file.
    #[staticmethod]
    fn load(name_or_path: PathBuf) -> PyResult<Self> {
        Self::wrap(io::load_host_scenario(Some(&name_or_path)).map_err(py_err)?)
    }

    /// Reads a scenario TOML file (host/FORMATS.md); a relative ``targets.file`` is read from
    /// the file's folder.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let text = io::read_text(&path, "scenario file").map_err(py_err)?;
        Self::wrap(io::parse_scenario(&text, &path).map_err(py_err)?)
    }

    /// Parses scenario TOML text; ``source`` names it in messages (and a relative
    /// ``targets.file`` is read relative to ``source``'s folder, the current one by default).
    #[staticmethod]
    #[pyo3(signature = (text, source = "<string>"))]
    fn from_toml(text: &str, source: &str) -> PyResult<Self> {
        Self::wrap(io::parse_scenario(text, Path::new(source)).map_err(py_err)?)
    }

    /// The built-in scenarios: name -> one-line description.
    #[staticmethod]
    fn builtins(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        for (name, what) in io::BUILTIN {
            d.set_item(name, what)?;
        }
        Ok(d)
    }

    /// The scenario as complete, commented TOML (what ``cropdust scenario show`` prints);
    /// ``Scenario.from_toml`` reads it back to the same scenario.
    fn to_toml(&self) -> String {
        io::scenario_toml(&self.h)
    }

    /// Where the scenario came from: a built-in name, a file name or ``from_toml``'s source.
    #[getter]
    fn source(&self) -> &str {
        &self.h.source
    }

    /// The duration of the pass ``T``, s.
    #[getter]
    fn t_total(&self) -> f64 {
        self.h.scenario.t_total
    }

    /// The scenario's design bounds: variable -> (lower, upper). The drone's of MODEL.md 8
    /// for the built-in ``drone``, the seed bounds of MODEL.md 5 for this scenario's ``T``
    /// otherwise (what ``cropdust optimize`` searches without ``--bound``).
    fn bounds<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (n, b) in VAR_NAMES.iter().zip(io::scenario_bounds(&self.h)) {
            d.set_item(n, b)?;
        }
        Ok(d)
    }

    /// The design ``cropdust simulate`` starts from without ``--design``: the centre of
    /// ``bounds()``. Variables a design leaves out take these values.
    fn default_design<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        design_dict(py, &self.base_design()?)
    }

    /// The radius spectrum's name as ``cropdust simulate --json`` gives it (``spectrum``):
    /// ``"mono"``, ``"lognormal (gsd 1.5)"``, ``"table (N classes)"`` (MODEL.md 10).
    #[getter]
    fn spectrum(&self) -> String {
        spectrum_name(&self.h.scenario.spectrum)
    }

    /// The target field as the evaluator lays it out (``cropdust scenario targets``):
    /// ``{"x_m": float64 array, "y_m": float64 array}``, in the given precision's values.
    #[pyo3(signature = (*, precision = "f32"))]
    fn targets<'py>(&self, py: Python<'py>, precision: &str) -> PyResult<Bound<'py, PyDict>> {
        let pts = match self::precision(precision)? {
            Precision::F32 => self.with_evaluator::<f32, _>(|ev| Ok(target_points(ev))),
            Precision::F64 => self.with_evaluator::<f64, _>(|ev| Ok(target_points(ev))),
        }
        .map_err(py_err)?;
        let d = PyDict::new(py);
        d.set_item("x_m", PyArray1::from_iter(py, pts.iter().map(|p| p[0])))?;
        d.set_item("y_m", PyArray1::from_iter(py, pts.iter().map(|p| p[1])))?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!("<cropdust.Scenario from {:?}>", self.h.source)
    }
}

fn target_points<R: Real>(ev: &HostEvaluator<R>) -> Vec<[f64; 2]> {
    evaluation::targets_and_hits(ev).0
}

/// A Python value of a design mapping as the JSON value the host's design reader takes.
fn json_value(v: &Bound<'_, PyAny>, key: &str, ctx: &str) -> PyResult<serde_json::Value> {
    use serde_json::Value;
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract()?));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(m) = v.cast::<PyMapping>() {
        return Ok(Value::Object(json_object(m, ctx)?.into_iter().collect()));
    }
    if let Ok(x) = v.extract::<f64>() {
        // A non-finite number goes in as its text, which the reader refuses as not finite.
        return Ok(serde_json::Number::from_f64(x)
            .map(Value::Number)
            .unwrap_or_else(|| Value::String(format!("{x}"))));
    }
    let repr = v.repr().map(|r| r.to_string()).unwrap_or_default();
    Err(input_err(format!("{ctx}: {key} = {repr}: not a number")))
}

fn json_object(
    m: &Bound<'_, PyMapping>,
    ctx: &str,
) -> PyResult<BTreeMap<String, serde_json::Value>> {
    let mut out = BTreeMap::new();
    for item in m.items()?.iter() {
        let (k, v): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item.extract()?;
        let Ok(k) = k.cast::<PyString>() else {
            let repr = k.repr().map(|r| r.to_string()).unwrap_or_default();
            return Err(input_err(format!(
                "{ctx}: design variable names are strings, not {repr}"
            )));
        };
        let k = k.to_cow()?.into_owned();
        let v = json_value(&v, &k, ctx)?;
        out.insert(k, v);
    }
    Ok(out)
}

/// Sets the variables a design mapping gives (the host's `parse_design_map`: names checked,
/// values finite numbers; a `design` key holding a mapping is read instead, so the JSON of
/// `simulate --json` or `best.json` loads as it is).
fn apply_mapping(a: &mut [f64; NVARS], obj: &Bound<'_, PyAny>, ctx: &str) -> PyResult<()> {
    let Ok(m) = obj.cast::<PyMapping>() else {
        let ty = obj
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_default();
        return Err(input_err(format!(
            "{ctx}: expected a mapping of design variables such as {{\"R\": 0.1}}, not {ty}"
        )));
    };
    let map = json_object(m, ctx)?;
    let vals = io::parse_design_map(&map, ctx).map_err(py_err)?;
    for (x, v) in a.iter_mut().zip(vals) {
        if let Some(v) = v {
            *x = v;
        }
    }
    Ok(())
}

/// The design of a mapping and keyword arguments over the scenario's default design, checked
/// as the CLI checks a design (finite, in the core's domain, `T_f > T_i`).
fn read_design(
    s: &Scenario,
    design: Option<&Bound<'_, PyAny>>,
    variables: Option<&Bound<'_, PyDict>>,
    ctx: &str,
) -> PyResult<Design<f64>> {
    let mut a = s.base_design()?;
    if let Some(obj) = design {
        apply_mapping(&mut a, obj, ctx)?;
    }
    if let Some(kw) = variables {
        apply_mapping(&mut a, kw.as_any(), ctx)?;
    }
    let d = Design::from_array(a);
    io::check_design(&d, ctx).map_err(py_err)?;
    Ok(d)
}

/// The designs of `evaluate_many`: an `(n, 13)` array (anything `numpy.asarray` turns into
/// one) or a sequence of mappings.
fn read_designs(s: &Scenario, designs: &Bound<'_, PyAny>) -> PyResult<Vec<Design<f64>>> {
    let py = designs.py();
    let is_array = designs.hasattr("__array_interface__")? || designs.hasattr("__array__")?;
    if designs.cast::<PyMapping>().is_ok() {
        return Err(input_err(
            "designs: expected an (n, 13) array or a sequence of design mappings, not one \
             mapping (evaluate takes one design)",
        ));
    }
    if !is_array {
        let n = designs.len().unwrap_or(0);
        if n == 0 && designs.len().is_ok() {
            return Ok(Vec::new());
        }
        if designs
            .get_item(0)
            .is_ok_and(|d| d.cast::<PyMapping>().is_ok())
        {
            let mut out = Vec::with_capacity(n);
            for (i, item) in designs.try_iter()?.enumerate() {
                out.push(read_design(
                    s,
                    Some(&item?),
                    None,
                    &format!("designs[{i}]"),
                )?);
            }
            return Ok(out);
        }
    }
    let np = py.import("numpy")?;
    let arr = np
        .getattr("asarray")?
        .call1((designs, np.getattr("float64")?))
        .map_err(|e| {
            input_err(format!(
                "designs: not readable as an (n, 13) float array or a sequence of design \
                 mappings: {e}"
            ))
        })?;
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    if shape.len() != 2 || shape[1] != NVARS {
        return Err(input_err(format!(
            "designs: expected an array of shape (n, {NVARS}) (columns in the order of \
             VAR_NAMES), got shape {shape:?}"
        )));
    }
    let arr: PyReadonlyArray2<'_, f64> = arr.extract()?;
    let view = arr.as_array();
    let mut out = Vec::with_capacity(shape[0]);
    for (i, row) in view.outer_iter().enumerate() {
        let d = Design::from_array(std::array::from_fn(|j| row[j]));
        io::check_design(&d, &format!("designs[{i}]")).map_err(py_err)?;
        out.push(d);
    }
    Ok(out)
}

/// A JSON value (the CLI's JSON outputs) as the Python object `json.loads` would give.
pub(crate) fn py_json<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| py_json(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, py_json(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// The fields of `cropdust simulate --json`'s `spray` object (MODEL.md 10, host/FORMATS.md),
/// in the order of FORMATS.md's table: the volumes released, on target, off target and lost
/// (m^3), their fractions of the released volume, and the released spectrum's D_V0.1, D_V0.5
/// and D_V0.9 (m).
pub const SPRAY_FIELDS: [&str; 10] = [
    "volume_released_m3",
    "volume_on_target_m3",
    "volume_off_target_m3",
    "volume_lost_m3",
    "fraction_on_target",
    "fraction_off_target",
    "fraction_lost",
    "dv01_m",
    "dv05_m",
    "dv09_m",
];

/// An outcome as one dict: the fields of `cropdust simulate --json`'s `outcome` object in the
/// order of [`OUTCOME_FIELDS`], then those of its `spray` object in the order of
/// [`SPRAY_FIELDS`] (the CLI's own JSON functions give the values).
fn outcome_dict<'py, R: Real>(py: Python<'py>, o: &Outcome<R>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (json, names, what) in [
        (evaluation::outcome_json(o), &OUTCOME_FIELDS[..], "outcome"),
        (spray_json(o), &SPRAY_FIELDS[..], "spray"),
    ] {
        let n = json.as_object().map_or(0, |m| m.len());
        if n != names.len() {
            return Err(PyRuntimeError::new_err(format!(
                "the {what} JSON has {n} fields, the bindings know {} (a bug in the bindings)",
                names.len()
            )));
        }
        for name in names {
            let v = json.get(name).ok_or_else(|| {
                PyRuntimeError::new_err(format!(
                    "{what} field {name} is not in the {what}'s JSON (a bug in the bindings)"
                ))
            })?;
            d.set_item(name, py_json(py, v)?)?;
        }
    }
    Ok(d)
}

pub(crate) fn column<'py, T: numpy::Element, X>(
    py: Python<'py>,
    xs: &[X],
    f: impl Fn(&X) -> T,
) -> Bound<'py, PyAny> {
    PyArray1::from_iter(py, xs.iter().map(f)).into_any()
}

/// The outcome fields of many evaluations as arrays, keyed by [`OUTCOME_FIELDS`] and then
/// [`SPRAY_FIELDS`] (the values of [`outcome_dict`], element by element).
fn outcome_columns<'py, R: Real>(
    py: Python<'py>,
    outs: &[Outcome<R>],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for name in OUTCOME_FIELDS {
        let a = match name {
            "n_physical" => column(py, outs, |o| o.n_physical),
            "simulated" => column(py, outs, |o| o.simulated),
            "weighted" => column(py, outs, |o| o.weighted()),
            "landed" => column(py, outs, |o| o.landed),
            "lost" => column(py, outs, |o| o.lost),
            "truncated" => column(py, outs, |o| o.truncated),
            "step_limited" => column(py, outs, |o| o.step_limited),
            "targets_total" => column(py, outs, |o| o.targets_total),
            "targets_hit" => column(py, outs, |o| o.targets_hit),
            "parcels_hit" => column(py, outs, |o| o.parcels_hit),
            "pi1" => column(py, outs, |o| o.pi1.to_f64()),
            "pi2" => column(py, outs, |o| o.pi2.to_f64()),
            "pi" => column(py, outs, |o| o.pi.to_f64()),
            "steps" => column(py, outs, |o| o.steps),
            other => {
                return Err(PyRuntimeError::new_err(format!(
                    "outcome field {other} has no column (a bug in the bindings)"
                )));
            }
        };
        d.set_item(name, a)?;
    }
    for name in SPRAY_FIELDS {
        let a = match name {
            "volume_released_m3" => column(py, outs, |o| o.spray.released.to_f64()),
            "volume_on_target_m3" => column(py, outs, |o| o.spray.on_target.to_f64()),
            "volume_off_target_m3" => column(py, outs, |o| o.spray.off_target.to_f64()),
            "volume_lost_m3" => column(py, outs, |o| o.spray.lost.to_f64()),
            "fraction_on_target" => column(py, outs, |o| o.spray.fractions()[0].to_f64()),
            "fraction_off_target" => column(py, outs, |o| o.spray.fractions()[1].to_f64()),
            "fraction_lost" => column(py, outs, |o| o.spray.fractions()[2].to_f64()),
            "dv01_m" => column(py, outs, |o| o.spray.dv[0].to_f64()),
            "dv05_m" => column(py, outs, |o| o.spray.dv[1].to_f64()),
            "dv09_m" => column(py, outs, |o| o.spray.dv[2].to_f64()),
            other => {
                return Err(PyRuntimeError::new_err(format!(
                    "spray field {other} has no column (a bug in the bindings)"
                )));
            }
        };
        d.set_item(name, a)?;
    }
    Ok(d)
}

/// The longest fate name ("step_limited").
const FATE_LEN: usize = 12;

/// The fates as `cropdust.FATES` lists them.
const FATES: [Fate; 4] = [Fate::Landed, Fate::Lost, Fate::Truncated, Fate::StepLimited];

fn fate_text(f: Fate) -> PyFixedUnicode<FATE_LEN> {
    let mut a = [0u32; FATE_LEN];
    for (c, ch) in a.iter_mut().zip(evaluation::fate_name(f).chars()) {
        *c = ch as u32;
    }
    PyFixedUnicode(a)
}

/// Per-parcel columns keyed by [`LANDING_COLUMNS`] (the CSV of `simulate --landings`).
fn landing_columns<'py, R: Real>(
    py: Python<'py>,
    recs: &[ParcelRecord<R>],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for name in LANDING_COLUMNS {
        let a = match name {
            "index" => column(py, recs, |r| r.index),
            "nozzle" => column(py, recs, |r| r.nozzle),
            "release_time_s" => column(py, recs, |r| r.release_time.to_f64()),
            "release_x_m" => column(py, recs, |r| r.release_pos[0].to_f64()),
            "release_y_m" => column(py, recs, |r| r.release_pos[1].to_f64()),
            "release_z_m" => column(py, recs, |r| r.release_pos[2].to_f64()),
            "release_vx_mps" => column(py, recs, |r| r.release_vel[0].to_f64()),
            "release_vy_mps" => column(py, recs, |r| r.release_vel[1].to_f64()),
            "release_vz_mps" => column(py, recs, |r| r.release_vel[2].to_f64()),
            "landing_x_m" => column(py, recs, |r| r.landing[0].to_f64()),
            "landing_y_m" => column(py, recs, |r| r.landing[1].to_f64()),
            "flight_time_s" => column(py, recs, |r| r.flight_time.to_f64()),
            "fate" => column(py, recs, |r| fate_text(r.fate)),
            "hit" => column(py, recs, |r| r.hit),
            "radius_m" => column(py, recs, |r| r.radius.to_f64()),
            other => {
                return Err(PyRuntimeError::new_err(format!(
                    "landing column {other} has no array (a bug in the bindings)"
                )));
            }
        };
        d.set_item(name, a)?;
    }
    Ok(d)
}

/// What `evaluate` and `landings` do with one design, in either precision: a computation on
/// the scenario's evaluator (the interpreter detached) and its result as a Python dict.
trait OneDesign {
    /// The computation's result in precision `R`.
    type Out<R: Prec>: Send;
    /// Evaluates `d` on `ev`.
    fn compute<R: Prec>(
        ev: &mut HostEvaluator<R>,
        d: &Design<f64>,
    ) -> Result<Self::Out<R>, CliError>;
    /// The result as Python.
    fn to_py<'py, R: Prec>(py: Python<'py>, out: &Self::Out<R>) -> PyResult<Bound<'py, PyDict>>;
}

/// `evaluate`: the outcome.
struct OutcomeJob;

impl OneDesign for OutcomeJob {
    type Out<R: Prec> = Outcome<R>;
    fn compute<R: Prec>(
        ev: &mut HostEvaluator<R>,
        d: &Design<f64>,
    ) -> Result<Outcome<R>, CliError> {
        evaluation::evaluate(ev, d)
    }
    fn to_py<'py, R: Prec>(py: Python<'py>, out: &Outcome<R>) -> PyResult<Bound<'py, PyDict>> {
        outcome_dict(py, out)
    }
}

/// `landings`: every parcel's record.
struct LandingsJob;

impl OneDesign for LandingsJob {
    type Out<R: Prec> = Vec<ParcelRecord<R>>;
    fn compute<R: Prec>(
        ev: &mut HostEvaluator<R>,
        d: &Design<f64>,
    ) -> Result<Vec<ParcelRecord<R>>, CliError> {
        Ok(evaluation::evaluate_records(ev, d)?.1)
    }
    fn to_py<'py, R: Prec>(
        py: Python<'py>,
        out: &Vec<ParcelRecord<R>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        landing_columns(py, out)
    }
}

/// Reads the design of `evaluate`/`landings` and runs job `J` on it in the chosen precision.
fn one_design<'py, J: OneDesign>(
    py: Python<'py>,
    s: &Scenario,
    design: Option<&Bound<'py, PyAny>>,
    precision: &str,
    variables: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = read_design(s, design, variables, "design")?;
    match self::precision(precision)? {
        Precision::F32 => run_one::<J, f32>(py, s, &d),
        Precision::F64 => run_one::<J, f64>(py, s, &d),
    }
}

fn run_one<'py, J: OneDesign, R: Prec>(
    py: Python<'py>,
    s: &Scenario,
    d: &Design<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let out = py
        .detach(|| s.with_evaluator::<R, _>(|ev| J::compute(ev, d)))
        .map_err(py_err)?;
    J::to_py(py, &out)
}

/// Evaluates one design and returns its outcome (MODEL.md 4, 10) as a dict: the keys of
/// ``cropdust.OUTCOME_FIELDS`` (the ``outcome`` object of ``cropdust simulate --json``), then
/// those of ``cropdust.SPRAY_FIELDS`` (its ``spray`` object: volumes released, on target, off
/// target and lost, their fractions, and the released D_V0.1, D_V0.5, D_V0.9).
///
/// The design is a mapping of variables by name and/or keyword arguments (keywords win);
/// variables left out take the values of ``scenario.default_design()``. ``precision`` is
/// ``"f32"`` (production) or ``"f64"``. Raises ``cropdust.Error`` on an invalid design.
#[pyfunction]
#[pyo3(signature = (scenario, design = None, /, *, precision = "f32", **variables))]
fn evaluate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, Scenario>,
    design: Option<&Bound<'py, PyAny>>,
    precision: &str,
    variables: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    one_design::<OutcomeJob>(py, scenario.get(), design, precision, variables)
}

/// Evaluates one design and returns one row per computational parcel, in index order, as a
/// dict of NumPy arrays keyed by ``cropdust.LANDING_COLUMNS``: the values of
/// ``cropdust simulate --landings`` (host/FORMATS.md), each parcel's radius ``radius_m``
/// included. ``structured=True`` returns the same columns as one NumPy structured array (field
/// names ``LANDING_COLUMNS``, the same dtypes). Other arguments as for ``evaluate``.
#[pyfunction]
#[pyo3(signature = (scenario, design = None, /, *, precision = "f32", structured = false, **variables))]
fn landings<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, Scenario>,
    design: Option<&Bound<'py, PyAny>>,
    precision: &str,
    structured: bool,
    variables: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyAny>> {
    let cols = one_design::<LandingsJob>(py, scenario.get(), design, precision, variables)?;
    if structured {
        structured_array(py, &cols)
    } else {
        Ok(cols.into_any())
    }
}

/// Columns of equal length as one NumPy structured array, a field per column (name and dtype
/// kept, in the dict's order).
fn structured_array<'py>(
    py: Python<'py>,
    cols: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyAny>> {
    let np = py.import("numpy")?;
    let mut fields = Vec::with_capacity(cols.len());
    let mut n = 0usize;
    for (k, v) in cols.iter() {
        n = v.len()?;
        fields.push(PyTuple::new(py, [k, v.getattr("dtype")?])?);
    }
    let dtype = np.getattr("dtype")?.call1((PyList::new(py, fields)?,))?;
    let out = np.getattr("empty")?.call1((n, dtype))?;
    for (k, v) in cols.iter() {
        out.set_item(k, v)?;
    }
    Ok(out)
}

/// Evaluates many designs in parallel (``cropdust batch``'s code path, the interpreter
/// detached) and returns a dict of arrays keyed by ``cropdust.OUTCOME_FIELDS`` and then
/// ``cropdust.SPRAY_FIELDS``, element ``i`` for design ``i``: ``evaluate``'s values. The same
/// bits as ``cropdust batch`` (which prints the outcome fields) for any ``threads``.
///
/// ``designs`` is an ``(n, 13)`` array (columns in the order of ``cropdust.VAR_NAMES``) or a
/// sequence of design mappings (variables left out take ``scenario.default_design()``'s
/// values). ``threads``: worker threads (default: one per core). ``progress``: a progress bar
/// on standard error when it is a terminal.
#[pyfunction]
#[pyo3(signature = (scenario, designs, /, *, precision = "f32", threads = None, progress = false))]
fn evaluate_many<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, Scenario>,
    designs: &Bound<'py, PyAny>,
    precision: &str,
    threads: Option<usize>,
    progress: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let s = scenario.get();
    let prec = self::precision(precision)?;
    let list = read_designs(s, designs)?;
    let pb = if progress {
        batch::progress(list.len() as u64, "evaluate_many")
    } else {
        indicatif::ProgressBar::hidden()
    };
    let d = match prec {
        Precision::F32 => {
            let outs = py
                .detach(|| batch::evaluate_all_with::<f32>(&s.h, &list, threads, &pb))
                .map_err(py_err)?;
            outcome_columns(py, &outs)
        }
        Precision::F64 => {
            let outs = py
                .detach(|| batch::evaluate_all_with::<f64>(&s.h, &list, threads, &pb))
                .map_err(py_err)?;
            outcome_columns(py, &outs)
        }
    };
    pb.finish_and_clear();
    d
}

/// `--bound` specifications from a mapping name -> (lower, upper), each number written as the
/// shortest text that reads back to it (what a user types on the command line).
fn bound_specs(bounds: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<String>> {
    let Some(b) = bounds else {
        return Ok(Vec::new());
    };
    let m = b
        .cast::<PyMapping>()
        .map_err(|_| input_err("bounds: expected a mapping such as {\"R\": (0.1, 0.2)}"))?;
    let mut specs = Vec::new();
    for item in m.items()?.iter() {
        let (k, v): (String, Bound<'_, PyAny>) = item
            .extract()
            .map_err(|_| input_err("bounds: variable names are strings"))?;
        let (lo, hi): (f64, f64) = v.extract().map_err(|_| {
            input_err(format!(
                "bounds[{k:?}]: expected (lower, upper), two numbers"
            ))
        })?;
        specs.push(format!("{k}={lo:?}:{hi:?}"));
    }
    Ok(specs)
}

fn vector_isa(name: &str) -> PyResult<VectorIsa> {
    VectorIsa::ALL
        .into_iter()
        .find(|i| i.name() == name)
        .ok_or_else(|| {
            input_err(format!(
                "batch_loop {name:?}: expected one of auto, baseline, avx2, avx512"
            ))
        })
}

/// The per-generation record handed to an `optimize` callback.
fn record_dict<'py>(
    py: Python<'py>,
    r: &HostRecord,
    generations: u32,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("generation", r.generation)?;
    d.set_item("generations", generations)?;
    d.set_item("evaluations", r.evaluations)?;
    d.set_item("best", r.best_cost)?;
    d.set_item("mean", r.mean_cost)?;
    d.set_item("best_design", design_dict(py, &r.best.map(f64::from))?)?;
    Ok(d)
}

/// The history as arrays keyed by the columns of `history.csv` (`host_optimize::history_header`).
fn history_columns<'py>(py: Python<'py>, recs: &[HostRecord]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let header = host_optimize::history_header();
    let mut names = header.iter();
    let mut put = |a: Bound<'py, PyAny>| -> PyResult<()> {
        let name = names
            .next()
            .ok_or_else(|| PyRuntimeError::new_err("history has more arrays than columns"))?;
        d.set_item(name, a)
    };
    put(column(py, recs, |r| r.generation))?;
    put(column(py, recs, |r| r.evaluations))?;
    put(column(py, recs, |r| f64::from(r.best_cost)))?;
    put(column(py, recs, |r| f64::from(r.mean_cost)))?;
    for i in 0..NVARS {
        put(column(py, recs, |r| f64::from(r.best[i])))?;
    }
    for i in 0..NVARS {
        put(column(py, recs, |r| f64::from(r.interval[i].0)))?;
        put(column(py, recs, |r| f64::from(r.interval[i].1)))?;
    }
    if d.len() != header.len() {
        return Err(PyRuntimeError::new_err(
            "history has fewer arrays than columns (a bug in the bindings)",
        ));
    }
    Ok(d)
}

/// Runs the genetic algorithm of MODEL.md 6 on ``scenario`` (``cropdust optimize``'s driver,
/// the interpreter detached while generations are evaluated) and returns a dict:
///
/// * ``history``: arrays per generation keyed by the columns of ``history.csv``
///   (``generation``, ``evaluations``, ``best``, ``mean``, ``best_<var>``, ``lower_<var>``,
///   ``upper_<var>``);
/// * ``best``: the best design (a dict by variable), ``cost``: its ``Pi``, ``outcome``: its
///   outcome (as ``evaluate`` gives it);
/// * ``settings``: the GA settings and bounds (``best.json``'s ``ga``), ``evaluations``,
///   ``threads``, and ``stopped_early`` (a callback raised ``cropdust.StopOptimization``).
///
/// The settings are the options of ``cropdust optimize`` (``new_genes`` is ``--new-genes``,
/// ``bounds={"R": (0.1, 0.2)}`` is ``--bound R=0.1:0.2``); the same settings give the same
/// bits, for any ``threads`` (0: one per core). ``callback(record)``, if given, is called after
/// each generation with a dict (``generation``, ``generations``, ``evaluations``, ``best``,
/// ``mean``, ``best_design``); an exception it raises stops the run after that generation and
/// propagates, except ``cropdust.StopOptimization``, which returns the result so far. Ctrl-C
/// stops the same way (``KeyboardInterrupt``).
#[pyfunction]
#[pyo3(signature = (
    scenario, /, *, generations = 400, population = 50, parents = 10, children = 10,
    new_genes = 30, readapt_every = 20, bounds = None, seed = 1, t_total = None, w1 = None,
    w2 = None, parcel_budget = None, threads = 0, batch_loop = "auto", callback = None
))]
#[allow(clippy::too_many_arguments)]
fn optimize<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, Scenario>,
    generations: u32,
    population: usize,
    parents: usize,
    children: usize,
    new_genes: usize,
    readapt_every: u32,
    bounds: Option<&Bound<'py, PyAny>>,
    seed: u64,
    t_total: Option<f64>,
    w1: Option<f64>,
    w2: Option<f64>,
    parcel_budget: Option<u32>,
    threads: usize,
    batch_loop: &str,
    callback: Option<Py<PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let s = scenario.get();
    let ga_args = host_optimize::GaArgs {
        population,
        parents,
        children,
        new_genes,
        readapt_every,
        bounds: bound_specs(bounds)?,
    };
    let cost = host_optimize::CostArgs {
        t_total,
        w1,
        w2,
        parcel_budget,
        threads,
    };
    let isa = vector_isa(batch_loop)?;
    // The set-up of `cropdust optimize`, step by step.
    let mut host = s.h.clone();
    host.scenario = host_optimize::scenario(&host.scenario, &cost).map_err(py_err)?;
    // The search bounds as `cropdust optimize` takes them: the drone's own for `drone`, the
    // seed bounds for the scenario's `T` otherwise, with the `--bound` overrides.
    let bounds = if host.base == "drone" {
        ga_args.bounds_from(io::scenario_bounds(&host).map(|(lo, hi)| (lo as f32, hi as f32)))
    } else {
        ga_args.bounds(host.scenario.cast::<f32>().t_total)
    }
    .map_err(py_err)?;
    let settings = ga_args.settings(generations, seed);
    let mut ga = host_optimize::HostGa::new_named(&bounds, &VAR_NAMES, &settings)
        .map_err(|e| py_err(host_optimize::ga_error(e)))?;
    host_optimize::check_designs(&bounds).map_err(py_err)?;
    let mut proto = evaluation::evaluator::<f32>(&host).map_err(py_err)?;
    proto.set_vector_isa(isa);
    let pool = host_optimize::pool(threads).map_err(py_err)?;

    let mut records: Vec<HostRecord> = Vec::new();
    let mut raised: Option<PyErr> = None;
    let scenario32 = host.scenario.cast::<f32>();
    let run = py.detach(|| {
        let init = || proto.clone();
        host_optimize::drive(
            &mut ga,
            &pool,
            &scenario32,
            &init,
            &host_optimize::evaluate_gene,
            |r, _, _| {
                records.push(*r);
                let res = Python::attach(|py| -> PyResult<()> {
                    if let Some(cb) = &callback {
                        cb.bind(py).call1((record_dict(py, r, generations)?,))?;
                    }
                    py.check_signals()
                });
                res.map_err(|e| {
                    raised = Some(e);
                    CliError::failed("stopped")
                })
            },
        )
    });
    let stopped_early = match (run, raised) {
        (_, Some(e)) if e.is_instance_of::<StopOptimization>(py) => true,
        (_, Some(e)) => return Err(e),
        (Err(e), None) => return Err(py_err(e)),
        (Ok(_), None) => false,
    };
    let (best, best_cost) = ga
        .best()
        .ok_or_else(|| py_err(CliError::failed("the GA ran no generation")))?;
    // As the CLI does: re-evaluating the best with a fresh evaluator gives the recorded cost.
    let outcome = py
        .detach(|| host_optimize::evaluate_gene(&mut proto.clone(), &best))
        .map_err(py_err)?
        .outcome;
    if outcome.pi.to_bits() != best_cost.to_bits() {
        return Err(py_err(CliError::failed(format!(
            "re-evaluating the best design gave Pi = {} instead of the recorded {best_cost}",
            outcome.pi
        ))));
    }
    let d = PyDict::new(py);
    d.set_item("history", history_columns(py, &records)?)?;
    d.set_item("best", design_dict(py, &best.map(f64::from))?)?;
    d.set_item("cost", best_cost)?;
    d.set_item("outcome", outcome_dict(py, &outcome)?)?;
    d.set_item(
        "settings",
        py_json(py, &host_optimize::settings_json(&settings, &bounds))?,
    )?;
    d.set_item("evaluations", ga.evaluations())?;
    d.set_item("threads", pool.current_num_threads())?;
    d.set_item("stopped_early", stopped_early)?;
    Ok(d)
}

/// cropdust: plans aerial releases of water and agricultural chemicals (MODEL.md).
///
/// Scenarios (``Scenario``), one evaluation (``evaluate``, ``landings``), many in parallel
/// (``evaluate_many``), the genetic algorithm (``optimize``) and the on-board planner of
/// MODEL.md 11 (``release_timing``, ``replay``, ``Planner``), with the bits of the ``cropdust``
/// command. Invalid input raises ``cropdust.Error`` with the CLI's message.
#[pymodule]
fn cropdust(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("Error", py.get_type::<Error>())?;
    m.add("StopOptimization", py.get_type::<StopOptimization>())?;
    m.add("VAR_NAMES", PyTuple::new(py, VAR_NAMES)?)?;
    m.add("OUTCOME_FIELDS", PyTuple::new(py, OUTCOME_FIELDS)?)?;
    m.add("SPRAY_FIELDS", PyTuple::new(py, SPRAY_FIELDS)?)?;
    m.add("LANDING_COLUMNS", PyTuple::new(py, LANDING_COLUMNS)?)?;
    m.add("FATES", PyTuple::new(py, FATES.map(evaluation::fate_name))?)?;
    m.add_class::<Scenario>()?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(landings, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate_many, m)?)?;
    m.add_function(wrap_pyfunction!(optimize, m)?)?;
    timing::register(m)?;
    Ok(())
}
