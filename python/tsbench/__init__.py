"""tsbench from Python: time scaling versus task relaxation for auxiliary null-space objectives of redundant robots.

A thin, typed front over the Rust core (`tsbench._tsbench`): load experiments, run them with the GIL released, read
metrics and traces, write the reports, inspect the method table and a robot's dynamics.

    import tsbench
    study = tsbench.Experiment.from_file("experiments/planar4r_hierarchy.toml",
                                         overrides={"methods": ["ns", "ts_hd"], "sweeps": [], "variants": []}).run()
    for row in study.metrics():
        print(row["case"], row["cycle_time"], row["h_mean_sigma"])
"""
from __future__ import annotations

import json
import math
import os
import re
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence

from . import _tsbench

__version__: str = _tsbench.__version__
__all__ = ["Experiment", "Study", "Model", "methods", "register_law", "catalogue", "inspect_model", "merge",
           "init", "__version__"]


def _toml_value(value: Any, key: str) -> str:
    """`value` in TOML syntax, as `--set key=value` takes it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"overrides[{key!r}]: {value}: allowed: finite numbers")
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {_toml_value(v, f'{key}.{k}')}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v, key) for v in value) + "]"
    raise TypeError(f"overrides[{key!r}]: {type(value).__name__}: allowed: bool, int, float, str, list, dict")


_DOTTED_KEY = re.compile(r"[A-Za-z0-9_-]+(\.[A-Za-z0-9_-]+)*")


def _overrides(overrides: Optional[Mapping[str, Any]]) -> List[str]:
    if overrides is None:
        return []
    if not isinstance(overrides, Mapping):
        raise TypeError(f"overrides: {type(overrides).__name__}: allowed: a dict of dotted.key -> value")
    for k in overrides:
        if not isinstance(k, str) or not _DOTTED_KEY.fullmatch(k):
            raise ValueError(f"overrides: key {k!r}: allowed: a dotted key of letters, digits, `_` and `-` "
                             "joined by `.` (the value goes in the dict's value)")
    return [f"{k}={_toml_value(v, k)}" for k, v in overrides.items()]


def _path(value: Any, name: str) -> str:
    """`value` as a path string, or a TypeError naming the argument."""
    if not isinstance(value, (str, os.PathLike)):
        raise TypeError(f"{name}: {type(value).__name__}: allowed: a path (str or os.PathLike)")
    return os.fspath(value)


def _numbers(values: Any, name: str, count: Optional[int] = None) -> List[float]:
    """`values` as a list of floats, or an error naming the argument and what it allows."""
    allowed = f"a sequence of {count} numbers" if count is not None else "a sequence of numbers"
    if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
        raise TypeError(f"{name}: {type(values).__name__}: allowed: {allowed}")
    try:
        out = [float(x) for x in values]
    except (TypeError, ValueError):
        raise TypeError(f"{name}: {values!r}: allowed: {allowed}") from None
    if count is not None and len(out) != count:
        raise ValueError(f"{name}: {len(out)} values: allowed: {allowed}")
    return out


class Study:
    """The finished cases of a run, in case order."""

    def __init__(self, inner: "_tsbench.Study") -> None:
        self._inner = inner

    def metrics(self) -> List[Dict[str, Any]]:
        """One dict per case: `case` (its id) and every metric (NaN where a metric failed)."""
        return self._inner.metrics()

    def to_pandas(self) -> "Any":
        """The metrics as a pandas DataFrame indexed by case id (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self.metrics()).set_index("case")

    def trace(self, case_id: str) -> Dict[str, "Any"]:
        """The trace of one case: column name -> NumPy array, one value per control step (NaN: does not apply)."""
        import numpy as np

        return {k: np.asarray(v, dtype=float) for k, v in self._inner.trace(case_id).items()}

    def write_reports(self, directory: "os.PathLike[str] | str", force: bool = False) -> None:
        """Write every report into `directory`; a directory holding another study's results needs `force`."""
        self._inner.write_reports(_path(directory, "write_reports: directory"), bool(force))


class Experiment:
    """Experiment files (or TOML text), validated and expanded into cases; nothing has run yet."""

    def __init__(self, inner: "_tsbench.Experiment") -> None:
        self._inner = inner

    @staticmethod
    def from_file(path: "os.PathLike[str] | str | Sequence[os.PathLike[str] | str]",
                  overrides: Optional[Mapping[str, Any]] = None) -> "Experiment":
        """Load one file (or several); `overrides` maps dotted keys to values, like `--set`."""
        if isinstance(path, (str, os.PathLike)):
            paths = [path]
        elif isinstance(path, (list, tuple)) and path:
            paths = list(path)
        else:
            raise TypeError(f"from_file: path: {type(path).__name__}: allowed: a path or a non-empty list of paths")
        return Experiment(_tsbench.Experiment.from_files([_path(p, "from_file: path") for p in paths],
                                                         _overrides(overrides)))

    @staticmethod
    def from_toml(text: str, overrides: Optional[Mapping[str, Any]] = None) -> "Experiment":
        """Load an experiment from TOML text."""
        if not isinstance(text, str):
            raise TypeError(f"text: {type(text).__name__}: allowed: str")
        return Experiment(_tsbench.Experiment.from_toml(text, _overrides(overrides)))

    def cases(self) -> List[str]:
        """The case ids in run order."""
        return self._inner.cases()

    def run(self, only: Optional[Iterable[str]] = None, threads: Optional[int] = None,
            progress: bool = False) -> Study:
        """Run the cases (ids or globs in `only`) with the GIL released; results do not depend on `threads`."""
        if isinstance(only, str):
            only = [only]
        return Study(self._inner.run(list(only) if only is not None else None, threads, bool(progress)))


def register_law(name: str, fn: "Any" = None, params: Optional[Mapping[str, float]] = None,
                 replace: bool = False) -> "Any":
    """Register `fn(inputs, params) -> alpha` as the time-scaling law `name`.

    `inputs` has the same inputs as a Rust law: `h`, `h_d` (NaN when its search failed), `minimal_gradient_norm`
    (|h_n|), `e_hdot`, `curvature` (h'_n, 0 unless computed), `time`, `clock_remaining`, and the gains in force for
    this level, `k_h`, `k_hdot`, `alpha_min`. `params` holds the law's parameters: `params` given here as
    defaults, overridden by the experiment's `[scaling.laws.<name>]` (`k_h` and `k_hdot` are required from one of
    them). The returned alpha is clipped to [alpha_min, 1] and filtered like every law's. An exception ends the case
    with an error naming its id and the exception. A name already registered needs `replace=True`. Usable as a
    decorator: `@register_law("mine")`.
    """
    if fn is None:
        return lambda f: register_law(name, f, params, replace)
    if not isinstance(name, str):
        raise TypeError(f"register_law: name: {type(name).__name__}: allowed: str")
    if not callable(fn):
        raise TypeError(f"register_law: fn: {type(fn).__name__}: allowed: a callable fn(inputs, params) -> float")
    values = None
    if params is not None:
        if not isinstance(params, Mapping):
            raise TypeError(f"register_law: params: {type(params).__name__}: allowed: a dict of name -> number")
        values = {}
        for k, v in params.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
                raise TypeError(f"register_law: params[{k!r}] = {v!r}: allowed: a finite number")
            values[str(k)] = float(v)
    _tsbench.register_law(name, fn, values, bool(replace))
    return fn


def methods() -> List[Dict[str, Any]]:
    """The method table: name, family, doc, parameter table (`table`, None without one) and its defaults (text)."""
    return [
        {"name": n, "family": f, "doc": d, "table": t, "defaults": defaults}
        for n, f, d, t, defaults in _tsbench.methods()
    ]


def catalogue(experiments_dir: "os.PathLike[str] | str" = "experiments") -> Dict[str, Any]:
    """What `tsbench list` shows: robots, criteria, methods and the experiments of `experiments_dir`."""
    return json.loads(_tsbench.catalogue(_path(experiments_dir, "catalogue: experiments_dir")))


def inspect_model(robot: "os.PathLike[str] | str", ee: Optional[str] = None, q: Optional[Sequence[float]] = None,
                  qd: Optional[Sequence[float]] = None, joints: Optional[Sequence[str]] = None,
                  locked: Optional[Mapping[str, float]] = None,
                  direction: Optional[Sequence[float]] = None) -> Dict[str, Any]:
    """What `tsbench model` prints: the simulated and held joints and the dynamics terms at (q, q̇)."""
    text = _tsbench.inspect_model(
        _path(robot, "inspect_model: robot"), None if ee is None else str(ee),
        None if q is None else _numbers(q, "inspect_model: q"),
        None if qd is None else _numbers(qd, "inspect_model: qd"),
        None if joints is None else [str(j) for j in joints],
        None if locked is None else {str(k): float(v) for k, v in locked.items()},
        None if direction is None else _numbers(direction, "inspect_model: direction", 3))
    return json.loads(text)


def merge(dirs: Iterable["os.PathLike[str] | str"], out: "os.PathLike[str] | str", force: bool = False) -> None:
    """`tsbench merge`: combine the output directories of partial runs into what one run writes."""
    _tsbench.merge([_path(d, "merge: dirs") for d in dirs], _path(out, "merge: out"), bool(force))


def init(directory: "os.PathLike[str] | str", force: bool = False) -> List[str]:
    """`tsbench init`: write the example experiments into `directory`; returns the files written."""
    return [str(p) for p in _tsbench.init(_path(directory, "init: directory"), bool(force))]


class Model:
    """A robot model (built-in name or URDF path) with its workspace, for analysis next to other libraries."""

    def __init__(self, name_or_path: "os.PathLike[str] | str", locked: Optional[Mapping[str, float]] = None) -> None:
        self._inner = _tsbench.Model.load(_path(name_or_path, "Model: name_or_path"),
                                          dict(locked) if locked else None)

    @staticmethod
    def from_urdf(name_or_path: "os.PathLike[str] | str", locked: Optional[Mapping[str, float]] = None) -> "Model":
        return Model(name_or_path, locked)

    @property
    def nv(self) -> int:
        return self._inner.nv

    @property
    def name(self) -> str:
        return self._inner.name

    @property
    def joint_names(self) -> List[str]:
        return self._inner.joint_names

    def mass_matrix(self, q: Sequence[float]) -> "Any":
        """M(q) [kg m^2] as an n x n NumPy array."""
        import numpy as np

        return np.asarray(self._inner.mass_matrix(_numbers(q, "q", self.nv)))

    def jacobian(self, q: Sequence[float], frame: str) -> "Any":
        """The 6 x n Jacobian of `frame` (linear rows first, world-aligned axes at the frame origin)."""
        import numpy as np

        return np.asarray(self._inner.jacobian(_numbers(q, "q", self.nv), frame))

    def reflected_mass(self, q: Sequence[float], u: Sequence[float], frame: str) -> "tuple[float, Any]":
        """The reflected mass m_u [kg] of `frame` along `u` and its gradient dm_u/dq as a NumPy array."""
        import numpy as np

        m, grad = self._inner.reflected_mass(_numbers(q, "q", self.nv), _numbers(u, "u", 3), frame)
        return m, np.asarray(grad)
