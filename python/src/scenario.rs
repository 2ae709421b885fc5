//! `talus.Scenario`: a scenario file read, its values got and set by the field paths of
//! `talus sweep` (`set`), checked as `talus check` checks it, and saved as RON text with
//! everything not edited (comments included) kept byte for byte.

use crate::errors::scenario_error;
use pyo3::exceptions::{PyKeyError, PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};
use talus_scenario::ronedit::{self, Edits, Kind, Node};
use talus_scenario::{ronpath, Loaded};

/// A scenario (RON text) with the file it came from.
///
/// Values are read and set by path, the paths of `talus sweep`'s `set`
/// (`dt`, `shapes.brick.radius`, `supports[name=gate].removed_at`, `bodies[0].counts`,
/// `contacts[materials=brick,forex].params.mu`, `bodies[Lattice].spacing`); every value is in
/// the scenario's SI units (s, m, kg/m^3, N/m, deg where the field says so). Each edit is parsed
/// at once: a value the schema refuses raises `talus.ScenarioError` naming the file, line and
/// column, as the command line does, and leaves the scenario as it was.
#[pyclass(name = "Scenario", module = "talus")]
pub struct PyScenario {
    /// The parsed scenario, its text and its file.
    pub loaded: Loaded,
}

impl PyScenario {
    /// The scenario of a Python argument: a `Scenario` or a path to a scenario file.
    pub fn loaded_of(arg: &Bound<'_, PyAny>) -> PyResult<Loaded> {
        if let Ok(s) = arg.cast::<PyScenario>() {
            return Ok(s.borrow().loaded.clone());
        }
        let path: PathBuf = arg.extract().map_err(|_| {
            PyTypeError::new_err("expected a talus.Scenario or the path of a scenario file")
        })?;
        talus_scenario::load(&path).map_err(|e| scenario_error(arg.py(), &e))
    }
}

#[pymethods]
impl PyScenario {
    /// Reads and parses the scenario file at `path` (raises `talus.ScenarioError` with the
    /// file, line and column on a syntax or schema error).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let loaded = talus_scenario::load(&path).map_err(|e| scenario_error(py, &e))?;
        Ok(PyScenario { loaded })
    }

    /// Parses scenario `text`; `path` names it in errors, and mesh files are found relative to
    /// its folder (default: the working directory).
    #[staticmethod]
    #[pyo3(signature = (text, path = None))]
    fn parse(py: Python<'_>, text: &str, path: Option<PathBuf>) -> PyResult<Self> {
        let path = path.unwrap_or_else(|| PathBuf::from("<text>"));
        let loaded = talus_scenario::parse(text, &path).map_err(|e| scenario_error(py, &e))?;
        Ok(PyScenario { loaded })
    }

    /// The scenario's name (`name` field), the default run folder `runs/<name>`.
    #[getter]
    fn name(&self) -> String {
        self.loaded.scenario.name.clone()
    }

    /// The file the scenario was read from or last saved to.
    #[getter]
    fn path(&self) -> PathBuf {
        self.loaded.file.clone()
    }

    /// The RON text, with every edit made.
    #[getter]
    fn text(&self) -> String {
        self.loaded.text.clone()
    }

    /// The value at `path` as Python values: numbers as float or int (SI units), strings as
    /// str, `true`/`false` as bool, lists as list, tuples as tuple, structs and maps as dict,
    /// a named variant `Name(...)` as `{"Name": fields}`, a bare identifier as its str.
    fn __getitem__(&self, py: Python<'_>, path: &str) -> PyResult<Py<PyAny>> {
        let root = self.tree()?;
        match ronpath::resolve(&root, path).map_err(PyKeyError::new_err)? {
            ronpath::Target::Value(n) => to_python(py, n),
            _ => Err(PyKeyError::new_err(format!(
                "`{path}`: not in the scenario (setting it adds it)"
            ))),
        }
    }

    /// Sets the value at `path` to the Python value `value` (float, int, bool, str, tuple,
    /// list, dict as a struct `(key: value, ...)`); a missing struct field or map key is added,
    /// `list[+]` appends. Raises `talus.ScenarioError` if the result does not parse.
    fn __setitem__(
        &mut self,
        py: Python<'_>,
        path: &str,
        value: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let text = to_ron(value)?;
        self.set_ron(py, path, &text)
    }

    /// Whether `path` leads to a value of the scenario.
    fn __contains__(&self, path: &str) -> PyResult<bool> {
        let root = self.tree()?;
        Ok(matches!(
            ronpath::resolve(&root, path),
            Ok(ronpath::Target::Value(_))
        ))
    }

    /// Sets the value at `path` to RON text `text` as written in a scenario file
    /// (`Sphere(radius: 0.01)`, `AxisAngle(axis: (0.0, 0.0, 1.0), degrees: 30.0)`).
    fn set_ron(&mut self, py: Python<'_>, path: &str, text: &str) -> PyResult<()> {
        let src = &self.loaded.text;
        let root = self.tree()?;
        let mut edits = Edits::default();
        ronpath::set(src, &root, &mut edits, path, text).map_err(PyKeyError::new_err)?;
        let edited = edits.apply(src).map_err(PyValueError::new_err)?;
        self.loaded = talus_scenario::parse(&edited, &self.loaded.file)
            .map_err(|e| scenario_error(py, &e))?;
        Ok(())
    }

    /// The RON text of the value at `path`, as written in the file.
    fn ron(&self, path: &str) -> PyResult<String> {
        let root = self.tree()?;
        match ronpath::resolve(&root, path).map_err(PyKeyError::new_err)? {
            ronpath::Target::Value(n) => Ok(self.loaded.text[n.start..n.end].to_string()),
            _ => Err(PyKeyError::new_err(format!(
                "`{path}`: not in the scenario"
            ))),
        }
    }

    /// Checks the scenario as `talus check` does (every name, value, domain, the time step
    /// against the critical one) by building it; raises `talus.ScenarioError` with the file,
    /// line and column otherwise. Returns the number of free bodies and the critical time step
    /// (s, None without a free body and a law).
    fn check(&self, py: Python<'_>) -> PyResult<(usize, Option<f64>)> {
        let loaded = &self.loaded;
        let built = py
            .detach(|| loaded.build())
            .map_err(|e| scenario_error(py, &e))?;
        let bodies = built.sim.free_body_count();
        Ok((bodies, built.critical_dt))
    }

    /// Writes the RON text to `path` (default: the scenario's own file), which becomes the
    /// scenario's file (errors name it, mesh files are found beside it).
    #[pyo3(signature = (path = None))]
    fn save(&mut self, path: Option<PathBuf>) -> PyResult<()> {
        let path = path.unwrap_or_else(|| self.loaded.file.clone());
        write_text(&path, &self.loaded.text)?;
        self.loaded.file = path;
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!(
            "talus.Scenario({:?}, path={:?})",
            self.loaded.scenario.name,
            self.loaded.file.display().to_string()
        )
    }
}

impl PyScenario {
    fn tree(&self) -> PyResult<Node> {
        ronedit::parse(&self.loaded.text).map_err(PyValueError::new_err)
    }
}

fn write_text(path: &Path, text: &str) -> PyResult<()> {
    std::fs::write(path, text)
        .map_err(|e| PyOSError::new_err(format!("cannot write {}: {e}", path.display())))
}

/// A parsed RON value as Python values (see `Scenario.__getitem__`).
fn to_python(py: Python<'_>, n: &Node) -> PyResult<Py<PyAny>> {
    let list = |items: &[Node]| -> PyResult<Vec<Py<PyAny>>> {
        items.iter().map(|i| to_python(py, i)).collect()
    };
    let fields = |f: &[(String, Node)]| -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in f {
            d.set_item(k, to_python(py, v)?)?;
        }
        Ok(d)
    };
    let named = |name: &Option<String>, value: Py<PyAny>| -> PyResult<Py<PyAny>> {
        Ok(match name {
            Some(name) => {
                let d = PyDict::new(py);
                d.set_item(name, value)?;
                d.into_any().unbind()
            }
            None => value,
        })
    };
    Ok(match &n.kind {
        Kind::Str(s) => PyString::new(py, s).into_any().unbind(),
        Kind::Atom(a) => atom(py, a),
        Kind::List(items) => PyList::new(py, list(items)?)?.into_any().unbind(),
        Kind::Tuple(name, items) => {
            named(name, PyTuple::new(py, list(items)?)?.into_any().unbind())?
        }
        Kind::Struct(name, f) => named(name, fields(f)?.into_any().unbind())?,
        Kind::Map(m) => {
            let d = PyDict::new(py);
            for (k, v) in m {
                d.set_item(to_python(py, k)?, to_python(py, v)?)?;
            }
            d.into_any().unbind()
        }
    })
}

/// A bare RON word: a bool, an integer, a float, or an identifier (kept as str).
fn atom(py: Python<'_>, a: &str) -> Py<PyAny> {
    match a {
        "true" => return PyBool::new(py, true).to_owned().into_any().unbind(),
        "false" => return PyBool::new(py, false).to_owned().into_any().unbind(),
        _ => {}
    }
    if let Ok(i) = a.parse::<i64>() {
        return i
            .into_pyobject(py)
            .map_or_else(|_| py.None(), |v| v.into_any().unbind());
    }
    if let Ok(x) = a.parse::<f64>() {
        return PyFloat::new(py, x).into_any().unbind();
    }
    PyString::new(py, a).into_any().unbind()
}

/// RON text of a Python value (see `Scenario.__setitem__`).
fn to_ron(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if v.is_instance_of::<PyBool>() {
        return Ok(if v.extract::<bool>()? {
            "true"
        } else {
            "false"
        }
        .into());
    }
    if v.is_instance_of::<PyInt>() {
        return Ok(v.extract::<i64>()?.to_string());
    }
    if let Ok(x) = v.extract::<f64>() {
        if !x.is_finite() {
            return Err(PyValueError::new_err(format!(
                "{x} is not a finite number: scenario values are finite"
            )));
        }
        // `{:?}` writes the shortest text that reads back as the same f64 (2e-5, 0.1, 1.0).
        return Ok(format!("{x:?}"));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(format!("{:?}", s.to_str()?));
    }
    let items = |it: Vec<Bound<'_, PyAny>>| -> PyResult<String> {
        Ok(it
            .iter()
            .map(to_ron)
            .collect::<PyResult<Vec<_>>>()?
            .join(", "))
    };
    if let Ok(t) = v.cast::<PyTuple>() {
        return Ok(format!("({})", items(t.iter().collect())?));
    }
    if let Ok(l) = v.cast::<PyList>() {
        return Ok(format!("[{}]", items(l.iter().collect())?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut parts = Vec::new();
        for (k, x) in d.iter() {
            let k: String = k.extract().map_err(|_| {
                PyTypeError::new_err("a dict stands for a struct: its keys are field names (str)")
            })?;
            parts.push(format!("{k}: {}", to_ron(&x)?));
        }
        return Ok(format!("({})", parts.join(", ")));
    }
    Err(PyTypeError::new_err(format!(
        "cannot write a {} as RON: give a number, bool, str, tuple, list or dict, or use set_ron",
        v.get_type().name()?
    )))
}
