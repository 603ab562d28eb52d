"""rollgen from Python: equations of motion of rolling robots, derived from model specs.

    import rollgen
    m = rollgen.load("model-specs/disk_ground.toml")
    lin = m.linearize()                 # numpy A, B, C, D and the names
    sys = lin.to_control()              # a python-control StateSpace
    xdot = m.rhs(0.0, x)                # one state, or a batch (one state a row)
    sol = scipy.integrate.solve_ivp(m.ode(), (0, 5), x0, method="DOP853")

Every spec, wherever it lives, is derived when loaded and runs on compiled code: the module
compiled into rollgen when its fingerprint matches the spec, else code compiled at load time.
Errors are `rollgen.SpecError`, carrying the located diagnostic the command line prints.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

import numpy as np

from . import _rollgen
from ._rollgen import SpecError

__all__ = ["load", "simulate", "study", "Model", "LinearModel", "SpecError"]


@dataclass
class LinearModel:
    """A linear model ẋ = A x + B u, y = C x + D u at the parameter values.

    `A, B, C, D` are a proper realization: where the spec keeps an input-rate term E u̇
    (`input_rate = "keep"`), it is folded in (state x - E u), which leaves the eigenvalues and
    transfer functions unchanged; `E` is the spec's own.
    """

    name: str
    title: str
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    E: np.ndarray
    states: List[str]
    inputs: List[str]
    outputs: List[str]

    def to_control(self):
        """A `control.StateSpace` (python-control) with named states, inputs and outputs."""
        import control

        C, D, outputs = self.C, self.D, list(self.outputs)
        if D.shape == (1, 0):
            # python-control (0.10) reads a 1 x 0 D matrix as empty (0 x 0) and refuses the
            # system: one output and no input cannot be built. The dynamics are kept and the
            # output left out, with a warning.
            import warnings

            warnings.warn(
                f"linear model `{self.name}` has one output ({outputs[0]}) and no input, which "
                "python-control cannot represent (its 1 x 0 D matrix is read as empty); "
                "the StateSpace has the states and no output",
                stacklevel=2,
            )
            C, D, outputs = np.zeros((0, self.A.shape[0])), np.zeros((0, 0)), []
        return control.ss(
            self.A,
            self.B,
            C,
            D,
            states=list(self.states),
            inputs=list(self.inputs),
            outputs=outputs,
            name=self.name,
        )

    def eigenvalues(self) -> np.ndarray:
        """The eigenvalues of A (numpy)."""
        return np.linalg.eigvals(self.A)


class Model:
    """A derived spec and its compiled model (`rollgen.load`).

    `rhs`, `mass_matrix`, `forcing` and `energy` run in Rust; `rhs` takes one state (1-D) or a
    batch (2-D, one state a row) in one call.
    """

    def __init__(self, inner: "_rollgen.Model"):
        self._m = inner
        # The fast paths are the Rust methods themselves: no Python frame in between.
        self.rhs = inner.rhs
        self.ode = inner.ode
        self.mass_matrix = inner.mass_matrix
        self.forcing = inner.forcing
        self.energy = inner.energy

    name = property(lambda self: self._m.name, doc="The spec's model name.")
    path = property(lambda self: self._m.path, doc="The spec file.")
    backend = property(lambda self: self._m.backend, doc="compiled (into rollgen), jit (Cranelift, at load) or tape.")
    params = property(lambda self: self._m.params, doc="Parameter name -> spec value.")
    states = property(lambda self: self._m.states, doc="State names, the order of x.")
    inputs = property(lambda self: self._m.inputs, doc="Input names, the order of u.")
    linear_models = property(lambda self: self._m.linear_models, doc="The spec's [linear.NAME] names.")

    def linearize(self, name: Optional[str] = None, params: Optional[Dict[str, float]] = None) -> LinearModel:
        """The linear model `name` (the spec's first when omitted) at the parameter values."""
        d = self._m._linearize(name, params)
        return LinearModel(**{k: d[k] for k in LinearModel.__dataclass_fields__})

    def equations(self) -> Dict[str, Any]:
        """The derived equations as SymPy objects, M̄ q̈₂ + N̄ = B̄ u + R and q̇ = C q̇₂ + d:
        `Mbar`, `Nbar`, `Bbar`, `R`, `A` (the constraint rows A(q) q̇ = 0), `C`, `d` (matrices),
        `T`, `V`, `E` (1 × 1 matrices), `symbols` (spec name -> SymPy symbol), and the names
        `coordinates`, `independent` and `inputs`.

        The source is `rollgen derive --format sympy`; SymPy must be installed.
        """
        ns: Dict[str, Any] = {}
        src = self._m._sympy_source()
        exec(compile(src, f"<rollgen derive --format sympy {self.name}>", "exec"), ns)
        keys = ["Mbar", "Nbar", "Bbar", "R", "A", "C", "d", "T", "V", "E", "symbols", "coordinates", "independent", "inputs"]
        return {k: ns[k] for k in keys}

    def __repr__(self) -> str:
        return repr(self._m)


def load(path) -> Model:
    """Derive the spec at `path` (any folder) and compile its model."""
    return Model(_rollgen.load(str(path)))


def simulate(scenario_path, params: Optional[Dict[str, float]] = None):
    """Run a scenario file as `rollgen simulate` does, with `params` over its parameters.

    Returns a pandas DataFrame indexed by time when pandas is installed (events in
    `df.attrs["events"]`), else a dict of numpy arrays with `t` and every column, and `events`.
    """
    d = _rollgen.simulate(str(scenario_path), params)
    try:
        import pandas as pd
    except ImportError:
        return d
    events = d.pop("events")
    t = d.pop("t")
    df = pd.DataFrame(d, index=pd.Index(t, name="t"))
    df.attrs["events"] = events
    return df


def _study_part(path: str, indices: List[int]) -> Dict[str, Any]:
    """One shard of a study (run on a Dask worker)."""
    return _rollgen._study_run(path, indices)


def study(study_path, client=None, shards: Optional[int] = None):
    """Run a study file: one row per case, one column per output.

    Without `client` the cases run in this process, across its cores. With a Dask
    `distributed.Client`, the cases are split into `shards` interleaved slices (case k in
    slice k mod N; by default one per worker), each slice runs on a worker, and the rows are
    merged back in the file's order: the same numbers as the single-process run.

    Returns a pandas DataFrame indexed by case name when pandas is installed, else a dict with
    `columns`, `cases` and `rows`.
    """
    import os

    path = os.path.abspath(str(study_path))
    if client is None:
        d = _rollgen._study_run(path, None)
    else:
        names = _rollgen._study_cases(path)
        n = shards or max(1, len(client.scheduler_info().get("workers", {})))
        n = max(1, min(n, len(names)))
        slices = [list(range(k, len(names), n)) for k in range(n)]
        parts = client.gather(client.map(_study_part, [path] * n, slices, pure=False))
        rows: List[Any] = [None] * len(names)
        for idx, part in zip(slices, parts):
            for k, row in zip(idx, part["rows"]):
                rows[k] = row
        d = {"columns": parts[0]["columns"] if parts else [], "cases": names, "rows": rows}
    try:
        import pandas as pd
    except ImportError:
        return d
    return pd.DataFrame(d["rows"], index=pd.Index(d["cases"], name="case"), columns=d["columns"])
