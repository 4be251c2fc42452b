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
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence

from . import _tsbench

__version__: str = _tsbench.__version__
__all__ = ["Experiment", "Study", "Model", "methods", "register_law", "__version__"]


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


def _overrides(overrides: Optional[Mapping[str, Any]]) -> List[str]:
    if overrides is None:
        return []
    if not isinstance(overrides, Mapping):
        raise TypeError(f"overrides: {type(overrides).__name__}: allowed: a dict of dotted.key -> value")
    return [f"{k}={_toml_value(v, k)}" for k, v in overrides.items()]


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
        self._inner.write_reports(os.fspath(directory), force)


class Experiment:
    """Experiment files (or TOML text), validated and expanded into cases; nothing has run yet."""

    def __init__(self, inner: "_tsbench.Experiment") -> None:
        self._inner = inner

    @staticmethod
    def from_file(path: "os.PathLike[str] | str | Sequence[os.PathLike[str] | str]",
                  overrides: Optional[Mapping[str, Any]] = None) -> "Experiment":
        """Load one file (or several); `overrides` maps dotted keys to values, like `--set`."""
        paths = [path] if isinstance(path, (str, os.PathLike)) else list(path)
        return Experiment(_tsbench.Experiment.from_files([os.fspath(p) for p in paths], _overrides(overrides)))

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
        if threads is not None and (not isinstance(threads, int) or threads < 1):
            raise ValueError(f"threads: {threads!r}: allowed: an int >= 1 or None")
        return Study(self._inner.run(list(only) if only is not None else None, threads, progress))


def register_law(name: str, fn: "Any" = None, params: Optional[Mapping[str, float]] = None) -> "Any":
    """Register `fn(inputs, params) -> alpha` as the time-scaling law `name`.

    `inputs` has the same inputs as a Rust law: `h`, `h_d` (NaN when its search failed), `minimal_gradient_norm`
    (|h_n|), `e_hdot`, `curvature` (h'_n, 0 unless computed), `time`, `clock_remaining`, and the gains in force for
    this level, `k_h`, `k_hdot`, `alpha_min`. `params` holds the law's parameters: `params` given here as
    defaults, overridden by the experiment's `[scaling.laws.<name>]` (`k_h` and `k_hdot` are required from one of
    them). The returned alpha is clipped to [alpha_min, 1] and filtered like every law's. An exception ends the case
    with an error naming its id and the exception. Usable as a decorator: `@register_law("mine")`.
    """
    if fn is None:
        return lambda f: register_law(name, f, params)
    if not callable(fn):
        raise TypeError(f"register_law: fn: {type(fn).__name__}: allowed: a callable fn(inputs, params) -> float")
    _tsbench.register_law(name, fn, None if params is None else {k: float(v) for k, v in params.items()})
    return fn


def methods() -> List[Dict[str, Any]]:
    """The method table: name, family, doc, parameter table (`table`, None without one) and its defaults (text)."""
    return [
        {"name": n, "family": f, "doc": d, "table": t, "defaults": defaults}
        for n, f, d, t, defaults in _tsbench.methods()
    ]


class Model:
    """A robot model (built-in name or URDF path) with its workspace, for analysis next to other libraries."""

    def __init__(self, name_or_path: "os.PathLike[str] | str", locked: Optional[Mapping[str, float]] = None) -> None:
        self._inner = _tsbench.Model.load(os.fspath(name_or_path), dict(locked) if locked else None)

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

        return np.asarray(self._inner.mass_matrix([float(x) for x in q]))

    def jacobian(self, q: Sequence[float], frame: str) -> "Any":
        """The 6 x n Jacobian of `frame` (linear rows first, world-aligned axes at the frame origin)."""
        import numpy as np

        return np.asarray(self._inner.jacobian([float(x) for x in q], frame))

    def reflected_mass(self, q: Sequence[float], u: Sequence[float], frame: str) -> "tuple[float, Any]":
        """The reflected mass m_u [kg] of `frame` along `u` and its gradient dm_u/dq as a NumPy array."""
        import numpy as np

        m, grad = self._inner.reflected_mass([float(x) for x in q], [float(x) for x in u], frame)
        return m, np.asarray(grad)
