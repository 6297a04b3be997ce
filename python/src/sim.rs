//! `seaice.Simulation` (an MPM scene stepped from Python) and `seaice.run` (`seaice run`).

use crate::convert::{DICT_NAME, Source, TEXT_NAME, overrides as overrides_of};
use crate::errors::{Interrupted, input, input_msg, message, run_msg};
use crate::material::PyMaterial;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use seaice::material::MAX_CRACKS;
use seaice::mpm::Mpm;
use seaice::mpm::checkpoint::{self, Checkpoint, SceneSource};
use seaice::mpm::run::{RunControl, RunError, RunOptions, SceneClock, build, run_with, wind_at};
use seaice::scene::{MAIN_SCENE, MAIN_SCENE_NAME, Scene, load_scene_text};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, MutexGuard};

/// The scene's source (text, name, overrides) from a Python argument; `None`: the embedded
/// calc 2, as `seaice run` with no scene.
fn scene_source(scene: Option<&Bound<'_, PyAny>>, overrides: Vec<String>) -> PyResult<SceneSource> {
    let (file, text) = match scene {
        None => (MAIN_SCENE_NAME.to_string(), MAIN_SCENE.to_string()),
        Some(s) if s.is_none() => (MAIN_SCENE_NAME.to_string(), MAIN_SCENE.to_string()),
        Some(s) => match Source::of(s, "scene")? {
            Source::File(p) => (
                p.display().to_string(),
                seaice::error::read_text(&p).map_err(input)?,
            ),
            Source::Text(t) => (TEXT_NAME.to_string(), t),
            // the text is what a checkpoint stores; the tree's keys keep their names in messages
            Source::Tree(v) => (
                DICT_NAME.to_string(),
                toml::to_string(&v).map_err(|e| input_msg(format!("{DICT_NAME}: {e}")))?,
            ),
        },
    };
    Ok(SceneSource {
        file,
        text,
        overrides,
    })
}

fn threads_arg(threads: Option<i64>) -> PyResult<Option<usize>> {
    match threads {
        None => Ok(None),
        Some(t) if (0..=1024).contains(&t) => Ok(Some(t as usize)),
        Some(t) => Err(input_msg(format!(
            "threads = {t}: a thread count from 0 (automatic) to 1024"
        ))),
    }
}

fn context(scene: &Scene) -> String {
    format!("run of scene {} ({})", scene.name, scene.file)
}

/// A read-only numpy array that owns `v`.
fn ro<'py, T: numpy::Element>(py: Python<'py>, v: Vec<T>) -> PyResult<Bound<'py, PyAny>> {
    let a = PyArray1::from_vec(py, v).into_any();
    freeze(&a)?;
    Ok(a)
}

fn freeze(a: &Bound<'_, PyAny>) -> PyResult<()> {
    let kw = PyDict::new(a.py());
    kw.set_item("write", false)?;
    a.call_method("setflags", (), Some(&kw))?;
    Ok(())
}

/// An MPM scene stepped from Python: the steps of `seaice run` (the CFL step, landing exactly on
/// the scene's output times, its end and the wind's changes), bit for bit.
///
/// `Simulation(scene=None, overrides=None, threads=None)`: `scene` is a scene TOML file, TOML
/// text, a dict with the keys of a scene file, or `None` for the embedded seed calculation 2;
/// `overrides` a dict `{"grid.cell": 2500.0}` or a list `["grid.cell=2500"]` as `--set`;
/// `threads` overrides `solver.threads` (0 automatic, 1 serial).
#[pyclass(name = "Simulation", module = "seaice")]
pub struct Simulation {
    scene: Scene,
    /// (A Python object may be shared by threads: the model, which steps on a team of threads
    /// of its own, is used by one at a time.)
    mpm: Mutex<Mpm>,
    clock: SceneClock,
    /// The points and grid fields of the current state, made when first read after a step.
    points: Option<Py<PyDict>>,
    grid: Option<Py<PyDict>>,
}

impl Simulation {
    /// The model (a step that panicked, which is a bug, leaves it usable for reading).
    fn mpm(&self) -> MutexGuard<'_, Mpm> {
        self.mpm.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The next time the scene's run lands on: its next output time, else its end, else none.
    fn next_target(&self) -> f64 {
        next_target(&self.scene, self.mpm().time)
    }

    /// Steps until `n` steps are taken or the time reaches `until`; Ctrl-C stops between steps.
    fn advance(&mut self, py: Python<'_>, n: Option<u64>, until: Option<f64>) -> PyResult<()> {
        self.points = None;
        self.grid = None;
        let Simulation {
            scene, mpm, clock, ..
        } = self;
        let scene: &Scene = scene;
        let res: Result<(), PyErr> = py.detach(|| {
            let mpm = mpm.get_mut().unwrap_or_else(|e| e.into_inner());
            let mut st = mpm.stepper();
            let mut k = 0u64;
            loop {
                if n.is_some_and(|n| k >= n) || until.is_some_and(|t| st.time >= t) {
                    return Ok(());
                }
                let mut target = next_target(scene, st.time);
                if let Some(t) = until {
                    target = target.min(t);
                }
                clock
                    .step(scene, &mut st, target)
                    .map_err(|e| run_msg(format!("{}: {}", context(scene), message(&e))))?;
                k += 1;
                Python::attach(|py| py.check_signals())?;
            }
        });
        res
    }

    fn build_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mpm = self.mpm();
        let p = mpm.particles();
        let mut order: Vec<usize> = (0..p.len()).collect();
        order.sort_by_key(|&k| p.id[k]);
        let d = PyDict::new(py);
        let f = |v: &[f64]| order.iter().map(|&k| v[k]).collect::<Vec<f64>>();
        d.set_item(
            "id",
            ro(py, order.iter().map(|&k| p.id[k] as i64).collect())?,
        )?;
        d.set_item("x", ro(py, f(&p.x))?)?;
        d.set_item("y", ro(py, f(&p.y))?)?;
        d.set_item("vx", ro(py, f(&p.vx))?)?;
        d.set_item("vy", ro(py, f(&p.vy))?)?;
        d.set_item(
            "sxx",
            ro(py, order.iter().map(|&k| p.stress[k].xx).collect())?,
        )?;
        d.set_item(
            "syy",
            ro(py, order.iter().map(|&k| p.stress[k].yy).collect())?,
        )?;
        d.set_item(
            "sxy",
            ro(py, order.iter().map(|&k| p.stress[k].xy).collect())?,
        )?;
        d.set_item("mass", ro(py, f(&p.mass))?)?;
        d.set_item("area", ro(py, f(&p.area))?)?;
        d.set_item("thickness", ro(py, f(&p.thick))?)?;
        d.set_item("compactness", ro(py, f(&p.conc))?)?;
        d.set_item(
            "n_cracks",
            ro(py, order.iter().map(|&k| p.n_cracks[k] as i64).collect())?,
        )?;
        for c in 0..MAX_CRACKS {
            let get = |g: fn(&seaice::material::Crack) -> f64| -> Vec<f64> {
                order
                    .iter()
                    .map(|&k| {
                        if c < p.n_cracks[k] as usize {
                            g(&p.cracks[k][c])
                        } else {
                            0.0
                        }
                    })
                    .collect()
            };
            d.set_item(
                format!("crack{}_angle_deg", c + 1),
                ro(py, get(|cr| cr.angle.to_degrees()))?,
            )?;
            d.set_item(format!("crack{}_un", c + 1), ro(py, get(|cr| cr.un))?)?;
            d.set_item(format!("crack{}_ut", c + 1), ro(py, get(|cr| cr.ut))?)?;
        }
        d.set_item("length", ro(py, f(&p.len))?)?;
        d.set_item(
            "material",
            ro(py, order.iter().map(|&k| p.mat[k] as i64).collect())?,
        )?;
        Ok(d)
    }

    fn build_grid<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let mpm = self.mpm();
        let g = mpm.grid();
        let nodes = mpm.nodes();
        let (nx, ny) = (g.nx + 1, g.ny + 1);
        let d = PyDict::new(py);
        d.set_item(
            "x",
            ro(py, (0..nx).map(|i| g.x0 + i as f64 * g.dx).collect())?,
        )?;
        d.set_item(
            "y",
            ro(py, (0..ny).map(|j| g.y0 + j as f64 * g.dx).collect())?,
        )?;
        let field = |f: fn(&seaice::mpm::Node) -> f64| -> PyResult<Bound<'py, PyAny>> {
            let mut v = Vec::with_capacity(nx * ny);
            for j in 0..ny {
                for i in 0..nx {
                    v.push(f(&nodes[g.index(i as i32, j as i32)]));
                }
            }
            let a = PyArray1::from_vec(py, v).reshape([ny, nx])?.into_any();
            freeze(&a)?;
            Ok(a)
        };
        d.set_item("mass", field(|n| n.m)?)?;
        d.set_item("area", field(|n| n.a)?)?;
        d.set_item("vx", field(|n| n.px)?)?;
        d.set_item("vy", field(|n| n.py)?)?;
        d.set_item("dvx", field(|n| n.fx)?)?;
        d.set_item("dvy", field(|n| n.fy)?)?;
        Ok(d)
    }
}

/// The next time a scene's run lands on after `t`: the next output time, else its end, else none.
fn next_target(scene: &Scene, t: f64) -> f64 {
    match scene.output.times.iter().find(|&&x| x > t) {
        Some(&x) => x,
        None if scene.end > t => scene.end,
        None => f64::INFINITY,
    }
}

#[pymethods]
impl Simulation {
    #[new]
    #[pyo3(signature = (scene=None, overrides=None, threads=None))]
    fn new(
        py: Python<'_>,
        scene: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyAny>>,
        threads: Option<i64>,
    ) -> PyResult<Self> {
        let threads = threads_arg(threads)?;
        let src = scene_source(scene, overrides_of(overrides)?)?;
        let scene =
            load_scene_text(&src.text, Path::new(&src.file), &src.overrides).map_err(input)?;
        let mut mpm = py
            .detach(|| build(&scene, threads))
            .map_err(|e| input_msg(format!("{}: {}", context(&scene), message(&e))))?;
        mpm.forcing.wind_stress = wind_at(&scene, mpm.time);
        let clock = SceneClock::new(&scene);
        Ok(Simulation {
            scene,
            mpm: Mutex::new(mpm),
            clock,
            points: None,
            grid: None,
        })
    }

    /// Takes `n` steps of the scene's run (default 1); past `time.end`, stable steps.
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: i64) -> PyResult<()> {
        if n < 0 {
            return Err(input_msg(format!("n = {n}: a number of steps >= 0")));
        }
        self.advance(py, Some(n as u64), None)
    }

    /// Steps until the simulated time is `t` (s), landing on it exactly (and on the output times
    /// and wind changes before it, as `seaice run`).
    fn run_to(&mut self, py: Python<'_>, t: f64) -> PyResult<()> {
        let now = self.mpm().time;
        if !(t.is_finite() && t >= now) {
            return Err(input_msg(format!(
                "t = {t}: a time (s) not before the current time {now} s"
            )));
        }
        self.advance(py, None, Some(t))
    }

    /// Simulated time (s).
    #[getter]
    fn time(&self) -> f64 {
        self.mpm().time
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.mpm().counters.steps
    }

    /// The CFL step the next step would take (s), before landing on a target.
    #[getter]
    fn dt(&self) -> f64 {
        self.mpm().stable_dt()
    }

    /// The next time the run lands on (s): the next output time, else `time.end`; `inf` after it.
    #[getter]
    fn next_time(&self) -> f64 {
        self.next_target()
    }

    /// The scene's `time.end` (s).
    #[getter]
    fn end(&self) -> f64 {
        self.scene.end
    }

    /// The scene's `output.times` (s).
    #[getter]
    fn output_times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        ro(py, self.scene.output.times.clone())
    }

    #[getter]
    fn name(&self) -> &str {
        &self.scene.name
    }

    /// Where the scene came from: its path, `<string>`, `<dict>` or the embedded scene's name.
    #[getter]
    fn file(&self) -> &str {
        &self.scene.file
    }

    /// The materials, by index (the points' `material`).
    #[getter]
    fn materials(&self) -> Vec<PyMaterial> {
        self.mpm()
            .materials()
            .iter()
            .map(|m| PyMaterial { m: *m })
            .collect()
    }

    /// The material points at the current time, in id order, as read-only float64 (int64 for
    /// `id`, `n_cracks`, `material`) arrays: the columns of the CLI's `particles_*.csv` (`id`,
    /// `x`, `y` m, `vx`, `vy` m/s, `sxx`, `syy`, `sxy` Pa, `mass` kg, `area` m2, `thickness` m,
    /// `compactness`, `n_cracks`, `crack{1,2}_{angle_deg,un,ut}`; 0 for absent cracks) and
    /// `length` (the regularisation length L, m) and `material` (index into `materials`). The
    /// arrays of one state are made once, when first read after a step, and shared by every
    /// read until the next step (no copy per read); arrays read earlier keep their own time.
    #[getter]
    fn points(&mut self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        if self.points.is_none() {
            self.points = Some(self.build_points(py)?.unbind());
        }
        let d = self.points.as_ref().expect("made above").bind(py);
        Ok(d.copy()?.unbind())
    }

    /// The grid's nodes after the last step, as read-only arrays: `x` (nx + 1), `y` (ny + 1)
    /// node coordinates (m), and of shape (ny + 1, nx + 1), indexed [j, i]: `mass` (kg), `area`
    /// (m2), `vx`, `vy` (the nodal velocity of the momentum solve, m/s) and `dvx`, `dvy` (its
    /// change over the step, m/s). Made once per state, as `points`.
    #[getter]
    fn grid(&mut self, py: Python<'_>) -> PyResult<Py<PyDict>> {
        if self.grid.is_none() {
            self.grid = Some(self.build_grid(py)?.unbind());
        }
        let d = self.grid.as_ref().expect("made above").bind(py);
        Ok(d.copy()?.unbind())
    }

    /// Kinetic energy of the points (J).
    #[getter]
    fn kinetic_energy(&self) -> f64 {
        self.mpm().kinetic_energy()
    }

    /// Elastic energy of the points (J).
    #[getter]
    fn elastic_energy(&self) -> f64 {
        self.mpm().elastic_energy()
    }

    /// Largest point speed (m/s).
    #[getter]
    fn max_speed(&self) -> f64 {
        self.mpm().max_speed()
    }

    /// Threads of the model's team (1: serial).
    #[getter]
    fn threads(&self) -> usize {
        self.mpm().threads()
    }

    fn __repr__(&self) -> String {
        let mpm = self.mpm();
        format!(
            "seaice.Simulation({:?} from {}: {} points, t = {} s after {} steps)",
            self.scene.name,
            self.scene.file,
            mpm.particles().len(),
            mpm.time,
            mpm.counters.steps
        )
    }
}

/// `seaice run` as a function: runs the scene to its end, writing its outputs (snapshots,
/// `leads.csv`, `summary.json`, figures) into `out` (default `out/<scene name>`); returns the
/// summary (`summary.json` as a dict) and the output directory. `checkpoint_every` writes
/// `checkpoint.bin` every N steps; `resume` continues the run whose checkpoint is in that
/// directory. Ctrl-C writes a checkpoint and raises `seaice.Interrupted`.
#[pyfunction]
#[pyo3(signature = (scene=None, out=None, overrides=None, threads=None, progress=true,
    checkpoint_every=None, resume=None))]
#[allow(clippy::too_many_arguments)]
pub fn run(
    py: Python<'_>,
    scene: Option<&Bound<'_, PyAny>>,
    out: Option<PathBuf>,
    overrides: Option<&Bound<'_, PyAny>>,
    threads: Option<i64>,
    progress: bool,
    checkpoint_every: Option<i64>,
    resume: Option<PathBuf>,
) -> PyResult<(Py<PyAny>, String)> {
    let threads = threads_arg(threads)?;
    let checkpoint_every = match checkpoint_every {
        Some(n) if n < 1 => {
            return Err(input_msg(format!(
                "checkpoint_every = {n}: must be >= 1 step"
            )));
        }
        n => n.map(|n| n as u64),
    };
    let overrides = overrides_of(overrides)?;
    let (source, resumed) = match &resume {
        Some(dir) => {
            if scene.is_some_and(|s| !s.is_none()) || !overrides.is_empty() {
                return Err(input_msg(
                    "resume: the scene and its overrides come from the checkpoint; give neither",
                ));
            }
            let ck = Checkpoint::read(&dir.join(checkpoint::FILE_NAME)).map_err(input)?;
            (ck.scene.clone(), Some(ck))
        }
        None => (scene_source(scene, overrides)?, None),
    };
    let scene =
        load_scene_text(&source.text, Path::new(&source.file), &source.overrides).map_err(input)?;
    let out_dir = out
        .or_else(|| resume.clone())
        .unwrap_or_else(|| scene.default_out_dir());
    seaice::output::ensure_writable_dir(&out_dir)
        .map_err(|e| input_msg(format!("key `out` = {}: {e}", out_dir.display())))?;
    let opts = RunOptions {
        out_dir: out_dir.clone(),
        progress,
        write: true,
        threads,
    };
    let stop = AtomicBool::new(false);
    let ctl = RunControl {
        source: Some(source),
        checkpoint_every,
        resume: resumed,
        stop: Some(&stop),
    };
    // the run on a thread of its own, so that this one sees Ctrl-C (Python handles signals on
    // the main thread, between its own steps) and asks the run to stop at its next step
    let (res, signal) = std::thread::scope(|s| {
        let h = s.spawn(|| run_with(&scene, &opts, &ctl).map(|(_, summary)| summary));
        let mut signal = None;
        while !h.is_finished() {
            py.detach(|| std::thread::sleep(std::time::Duration::from_millis(10)));
            if signal.is_none()
                && let Err(e) = py.check_signals()
            {
                stop.store(true, Ordering::SeqCst);
                signal = Some(e);
            }
        }
        (h.join(), signal)
    });
    let res = res.map_err(|_| run_msg(format!("{}: the run panicked (a bug)", context(&scene))))?;
    match res {
        Ok(summary) => {
            if let Some(e) = signal {
                return Err(e);
            }
            let js = serde_json::to_string(&summary).map_err(|e| run_msg(e.to_string()))?;
            let obj = py.import("json")?.call_method1("loads", (js,))?;
            Ok((obj.unbind(), out_dir.display().to_string()))
        }
        Err(e @ RunError::Interrupted { .. }) => Err(Interrupted::new_err(format!(
            "run of scene {} ({}) {}",
            scene.name,
            scene.file,
            message(&e)
        ))),
        Err(e) => Err(run_msg(format!("{}: {}", context(&scene), message(&e)))),
    }
}
