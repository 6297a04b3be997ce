"""seaice: sea-ice mechanics from Python.

The elastic-decohesive model of pack ice (Schreyer et al. 2006) at a material point, its failure
envelope beside Hibler's viscous-plastic ellipse, the calibration of its strengths, and 2D
material-point-method runs (the seed paper's Schulkes rectangle), all computed by the ``seaice``
Rust library. numpy in and out; SI units throughout (stress in Pa, lengths in m, times in s); the
names of the CLI and of the TOML files.

- :class:`Material` (``preset``, ``from_toml``, keyword keys), ``strengths()``, ``update()``;
  :class:`State`, the state of one point;
- :func:`point`: the single-point driver along a path (a pandas DataFrame or a dict of arrays);
- :func:`envelope`, :func:`ellipse`, :func:`calibrate`;
- :class:`Simulation` (an MPM scene stepped from Python, bit for bit the CLI's steps) and
  :func:`run` (``seaice run`` as a function);
- errors: :mod:`seaice.errors` (``InputError``, ``RunError``, ``Interrupted``).
"""

from __future__ import annotations

import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import errors
from ._seaice import Material, Simulation, State, __version__
from ._seaice import calibrate as _calibrate
from ._seaice import ellipse, envelope
from ._seaice import point as _point
from ._seaice import run as _run
from .errors import Error, InputError, Interrupted, RunError

__all__ = [
    "Material",
    "State",
    "Simulation",
    "RunResult",
    "point",
    "envelope",
    "ellipse",
    "calibrate",
    "run",
    "read_csv",
    "errors",
    "Error",
    "InputError",
    "RunError",
    "Interrupted",
    "__version__",
]


def _pandas():
    try:
        import pandas  # noqa: F401

        return pandas
    except ImportError:
        return None


def _frame(columns: dict, as_frame: bool | None, attrs: dict | None = None):
    pd = _pandas() if as_frame is not False else None
    if as_frame and pd is None:
        raise ImportError("as_frame=True needs pandas (pip install pandas)")
    if pd is None:
        return columns
    df = pd.DataFrame(columns)
    if attrs:
        df.attrs.update(attrs)
    return df


def point(path, *, out: str | os.PathLike | None = None, as_frame: bool | None = None):
    """Drives one material point along a path of legs with mixed strain/stress control.

    ``path`` is a path file (TOML, keys in ``material-tests/README.md``), TOML text (a ``str``
    with a newline or ``=``) or a dict with the same keys (``material`` may be a
    :class:`Material`). Returns the history, one row per increment after the initial state, with
    the columns of the CLI's ``history.csv`` (``time`` s, ``exx``, ``eyy``, ``exy``, ``sxx``,
    ``syy``, ``sxy``, ``s1``, ``s2`` Pa, ``F``, ``cracks``, ``crack{1,2}_{angle_deg, un, ut, fn,
    tn, tt, open}``, ``dissipation`` J/m3): a pandas DataFrame if pandas is installed (its
    ``attrs`` hold ``name``, ``material``, ``length``, ``compactness``, ``thickness``), else a
    dict of numpy arrays; ``as_frame`` forces either. With ``out``, also writes ``history.csv``
    and the figures there, as ``seaice point --out``.
    """
    cols, meta = _point(path, out)
    return _frame(cols, as_frame, meta)


def calibrate(target, *, fit=None, material=None, ellipse=None, arc=(180.0, 270.0),
              samples=46, uniaxial_tension=None, uniaxial_compression=None, pure_shear=None,
              equibiaxial_tension=None) -> dict:
    """Fits the strengths ``fit`` (default ``tau_nf, tau_sf, fc``; also ``sm``) of a decohesive
    ``material`` (default ``table3``; a :class:`Material`, preset name or file) to a target
    failure surface by Levenberg-Marquardt on the relative radial misfit, as ``seaice calibrate``.

    ``target``: ``"ellipse"`` (Hibler's ellipse, its keys in the dict ``ellipse``: ``p_star``,
    ``k``, ``a``, ``h``, ``e``, ``keep_a``; sampled at ``samples`` loading directions over
    ``arc`` = (from, to) deg), ``"strengths"`` (the keyword strengths, Pa), the path of a CSV with
    columns ``sigma1,sigma2[,weight]`` (Pa), or an array of shape (N, 2) or (N, 3) with the same
    columns.

    Returns a dict: ``material`` (the fitted :class:`Material`), ``params`` and ``start`` (dicts
    of ``tau_nf``, ``tau_sf``, ``fc`` Pa, ``s_m``, ``kappa``, ``u0`` m, ``flow``), ``fitted``, the
    targets ``beta_deg``, ``sigma1``, ``sigma2``, ``radius`` (Pa), ``weight``, ``model_radius`` (Pa, NaN
    where the model surface is not reached) and ``residual`` arrays, ``total``, ``rms``,
    ``converged``, ``termination``, ``evaluations``. A fit that did not converge is returned with
    a ``RuntimeWarning`` (the CLI exits with an error after writing it).
    """
    res = _calibrate(target, fit, material, ellipse, tuple(arc), samples, uniaxial_tension,
                     uniaxial_compression, pure_shear, equibiaxial_tension)
    if not res["converged"]:
        warnings.warn(f"the optimiser did not converge ({res['termination']}); "
                      "the best parameters found are returned", RuntimeWarning, stacklevel=2)
    return res


def read_csv(path: str | os.PathLike, as_frame: bool | None = None):
    """A CSV the CLI wrote (``history.csv``, ``particles_*.csv``, ``envelope.csv``, ...) as a
    DataFrame (pandas installed) or a dict of float arrays; empty fields are NaN."""
    import numpy as np

    pd = _pandas() if as_frame is not False else None
    if pd is not None:
        return pd.read_csv(path)
    with open(path) as f:
        header = f.readline().strip().split(",")
        rows = [[float(x) if x else float("nan") for x in line.strip().split(",")]
                for line in f if line.strip()]
    a = np.array(rows, dtype=float).reshape(len(rows), len(header))
    return {h: a[:, k].copy() for k, h in enumerate(header)}


@dataclass
class RunResult:
    """What :func:`run` returns: the output directory ``out``, the ``summary`` (the run's
    ``summary.json``: steps, time steps, wall times, energies, snapshot names) and the
    ``snapshots``, the paths of the point snapshots (``particles_t*.csv``) in time order."""

    out: Path
    summary: dict[str, Any]
    snapshots: list[Path] = field(default_factory=list)

    def points(self, k: int = -1, as_frame: bool | None = None):
        """The points of snapshot ``k`` (default the last): the columns of ``particles_*.csv``."""
        return read_csv(self.snapshots[k], as_frame)

    def to_xarray(self, kind: str = "fields"):
        """The run as an ``xarray.Dataset`` (xarray installed; the run wrote netCDF:
        ``output.netcdf = true``). ``kind``: ``"fields"`` opens ``fields.nc`` (``u, v, h, A, div,
        shear, sxx, syy, sxy, open_water_fraction`` on ``(time, y, x)``, cell centres in m),
        ``"particles"`` opens ``particles.nc`` (a CF trajectory per point on the snapshot times).
        Fill values are NaN; ``time`` is decoded from ``seconds since <time.start>``. The file is
        read into memory and closed."""
        if kind not in ("fields", "particles"):
            raise ValueError(f"kind = {kind!r}: one of 'fields', 'particles'")
        path = self.out / f"{kind}.nc"
        if not path.exists():
            raise FileNotFoundError(
                f"{path}: not written; run the scene with output.netcdf = true "
                f"(overrides={{'output.netcdf': True}})")
        try:
            import xarray as xr
        except ImportError as e:
            raise ImportError("RunResult.to_xarray needs xarray (pip install xarray scipy)") from e
        with xr.open_dataset(path) as ds:
            return ds.load()


def run(scene=None, *, out: str | os.PathLike | None = None, overrides=None,
        threads: int | None = None, progress: bool = True, checkpoint_every: int | None = None,
        resume: str | os.PathLike | None = None) -> RunResult:
    """``seaice run`` as a function: runs an MPM scene to its ``time.end`` and writes its outputs
    (point snapshots as CSV and VTK, ``leads.csv``, ``summary.json``, figures) into ``out``
    (default ``out/<scene name>``).

    ``scene``: a scene file, TOML text, a dict with the keys of a scene file, or ``None`` for the
    main job (calc 2 with L = 5 km, as `seaice run`). ``overrides``: ``{"grid.cell": 2500.0, ...}`` or
    ``["grid.cell=2500", ...]`` as ``--set``. ``threads`` overrides ``solver.threads`` (0
    automatic). ``progress``: a progress bar on a terminal. ``checkpoint_every``: write
    ``checkpoint.bin`` every N steps; ``resume``: continue the run whose checkpoint is in that
    directory. Ctrl-C writes a checkpoint and raises :class:`seaice.Interrupted`.
    """
    summary, out_dir = _run(scene, out, overrides, threads, progress, checkpoint_every,
                            None if resume is None else os.fspath(resume))
    out_dir = Path(out_dir)
    snaps = [out_dir / f"particles_{t}.csv" for t in summary.get("snapshots", [])]
    return RunResult(out=out_dir, summary=summary, snapshots=[p for p in snaps if p.exists()])
