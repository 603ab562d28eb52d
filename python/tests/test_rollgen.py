"""The Python package against the real command line (`rollgen analyze`, `eval`, `simulate`).

The binary is $ROLLGEN_BIN, else target/release/rollgen of this repository (the README's test
command builds it).
"""

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import rollgen

ROOT = Path(__file__).resolve().parents[2]
SPECS = sorted((ROOT / "model-specs").glob("*.toml"))
BIN = os.environ.get("ROLLGEN_BIN", str(ROOT / "target" / "release" / "rollgen"))


def cli(*args):
    r = subprocess.run([BIN, *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r.stdout


_models = {}
WORST = {}  # the largest normwise differences seen, printed by the last test


def model(spec):
    if spec not in _models:
        _models[spec] = rollgen.load(spec)
    return _models[spec]


def test_the_shipped_specs_are_there():
    assert len(SPECS) >= 20


@pytest.mark.parametrize("spec", SPECS, ids=lambda p: p.stem)
def test_to_control_eigenvalues_are_analyzes(spec):
    control = pytest.importorskip("control")
    m = model(spec)
    report = json.loads(cli("analyze", spec, "--json"))
    assert [x["name"] for x in report["models"]] == m.linear_models
    for rep in report["models"]:
        lin = m.linearize(rep["name"])
        if lin.D.shape == (1, 0):
            with pytest.warns(UserWarning, match="python-control cannot represent"):
                sys = lin.to_control()
        else:
            sys = lin.to_control()
            assert sys.output_labels == rep.get("outputs", sys.output_labels)
            assert sys.input_labels == lin.inputs
        assert isinstance(sys, control.StateSpace)
        ours = list(np.linalg.eigvals(sys.A)) if sys.nstates else []
        theirs = [complex(re, im) for re, im in rep["numeric"]["eigenvalues"]]
        assert len(ours) == len(theirs)
        # Each of analyze's eigenvalues has its own within 1e-12 (relative to its size).
        for z in theirs:
            k = int(np.argmin([abs(z - w) for w in ours]))
            assert abs(z - ours[k]) <= 1e-12 * max(1.0, abs(z)), (rep["name"], z, ours)
            ours.pop(k)
        assert sys.state_labels == rep["state"]


def random_point(m, rng):
    """(state vector, eval's JSON) at a random state that satisfies the configuration
    constraints: the independent coordinates and the rates are drawn, eval solves the rest."""
    first = json.loads(cli("eval", m.path, "--json"))
    independent = first["independent"]
    given = {}
    for s in m.states:
        base = s[:-1] if s.endswith("d") and s[:-1] in first["q"] else None
        if s in independent:
            given[s] = rng.uniform(-0.3, 0.3) + (1.4 if s in ("beta", "theta") else 0.0)
        elif base is not None and base in independent:
            given[s] = rng.uniform(-1.0, 1.0)
    for u in m.inputs:
        given[u] = rng.uniform(-0.5, 0.5)
    arg = ",".join(f"{k}={v!r}" for k, v in given.items())
    ev = json.loads(cli("eval", m.path, "--state", arg, "--json"))
    x = np.array([ev["q"][s] if s in ev["q"] else ev["qd"][s[:-1]] for s in m.states])
    u = np.array([given[k] for k in m.inputs])
    return x, u, ev


@pytest.mark.parametrize("spec", SPECS, ids=lambda p: p.stem)
def test_rhs_is_evals(spec):
    m = model(spec)
    rng = np.random.default_rng(7)
    for _ in range(3):
        try:
            x, u, ev = random_point(m, rng)
        except AssertionError as e:
            if "singular" in str(e) or "violates" in str(e) or "no value" in str(e):
                continue
            raise
        dx = m.rhs(0.0, x, u)
        want = np.array([ev["qd"][s] if s in ev["q"] else ev["qdd"][s[:-1]] for s in m.states])
        # Normwise: the compiled code and eval's evaluator sum in different orders, and where
        # large gyroscopic terms cancel (Gyrover's flywheel at 1676 rad/s gives terms of 1e3
        # in an acceleration of 3) the rounding is eps times the terms, not the result.
        scale = max(1.0, float(np.max(np.abs(want))))
        worst = float(np.max(np.abs(dx - want))) / scale
        WORST["rhs"] = max(WORST.get("rhs", 0.0), worst)
        assert worst <= 1e-14, (m.states, dx, want)
        # A batch is row by row the same numbers.
        batch = m.rhs(0.0, np.vstack([x, x]), np.vstack([u, u]) if len(u) else None)
        assert np.array_equal(batch[0], dx) and np.array_equal(batch[1], dx)


def test_solve_ivp_follows_simulate():
    integrate = pytest.importorskip("scipy.integrate")
    sc = ROOT / "model-specs" / "scenarios" / "disk_wobble.toml"
    run = rollgen.simulate(sc)
    cols = run if isinstance(run, dict) else {c: run[c].to_numpy() for c in run.columns}
    t = run["t"] if isinstance(run, dict) else run.index.to_numpy()
    m = model(ROOT / "model-specs" / "disk_ground.toml")
    x0 = np.array([cols[s][0] for s in m.states])
    sol = integrate.solve_ivp(m.ode(), (t[0], t[-1]), x0, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=t)
    assert sol.success
    for i, s in enumerate(m.states):
        err = np.max(np.abs(sol.y[i] - cols[s]))
        assert err <= 1e-7, (s, err)


@pytest.mark.parametrize("name", ["disk_ground", "gyrover_ground", "twip", "sphere_robot", "coin_incline"])
def test_equations_evaluated_by_sympy_are_evals(name):
    sympy = pytest.importorskip("sympy")
    spec = ROOT / "model-specs" / f"{name}.toml"
    if not spec.exists():
        pytest.skip(f"{name} is not shipped")
    m = model(spec)
    eq = m.equations()
    rng = np.random.default_rng(11)
    x, u, ev = random_point(m, rng)
    values = dict(m.params)
    values.update({k: v for k, v in ev["q"].items()})
    values.update({f"{k}d": v for k, v in ev["qd"].items()})
    values.update(dict(zip(m.inputs, u)))
    subs = {sym: values[n] for n, sym in eq["symbols"].items() if n in values}
    for key, want in [("Mbar", ev["Mbar"]), ("Nbar", [[v] for v in ev["Nbar"]])]:
        got = np.array(eq[key].subs(subs).evalf(30).tolist(), dtype=float)
        want = np.array(want, dtype=float)
        assert got.shape == want.shape
        assert np.all(np.abs(got - want) <= 1e-12 * np.maximum(1.0, np.abs(want))), (key, got, want)
    if m.inputs:
        got = np.array(eq["Bbar"].subs(subs).evalf(30).tolist(), dtype=float)
        assert np.allclose(got, np.array(ev["Bbar"], dtype=float), rtol=1e-12, atol=1e-12)


def test_errors_are_located_exceptions(tmp_path):
    spec = tmp_path / "typo.toml"
    text = (ROOT / "model-specs" / "disk_ground.toml").read_text()
    spec.write_text(text.replace('unit = "kg"', 'unit = "banana"', 1))
    with pytest.raises(rollgen.SpecError) as e:
        rollgen.load(spec)
    assert "typo.toml:" in str(e.value) and "banana" in str(e.value)
    m = model(ROOT / "model-specs" / "disk_ground.toml")
    with pytest.raises(KeyError):
        m.rhs(0.0, np.zeros(len(m.states)), params={"not_a_param": 1.0})
    with pytest.raises(ValueError):
        m.rhs(0.0, np.zeros(len(m.states) + 1))
    with pytest.raises(ValueError):
        m.rhs(0.0, np.full(len(m.states), np.nan))


def test_a_spec_outside_the_repository_loads(tmp_path):
    text = (ROOT / "tests" / "stranger" / "unicycle_robot.toml").read_text()
    spec = tmp_path / "my_robot.toml"
    spec.write_text(text)
    m = rollgen.load(spec)
    assert m.backend in ("jit", "tape")
    x, u, ev = random_point(m, np.random.default_rng(3))
    dx = m.rhs(0.0, x, u)
    want = np.array([ev["qd"][s] if s in ev["q"] else ev["qdd"][s[:-1]] for s in m.states])
    assert np.max(np.abs(dx - want)) <= 1e-14 * max(1.0, float(np.max(np.abs(want))))
    # A singular configuration is an error naming it, not a number.
    with pytest.raises(ValueError, match="singular"):
        m.rhs(0.0, np.zeros(len(m.states)))


def test_zz_report_the_worst_differences(capsys):
    with capsys.disabled():
        print("\nworst normwise differences:", {k: f"{v:.2e}" for k, v in sorted(WORST.items())})


def test_derive_format_sympy_runs_as_a_script(tmp_path):
    sympy = pytest.importorskip("sympy")
    spec = ROOT / "model-specs" / "gyrover_ground.toml"
    f = tmp_path / "gyrover_ground_eqs.py"
    f.write_text(cli("derive", spec, "--format", "sympy"))
    r = subprocess.run([os.sys.executable, str(f)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    ns = {}
    exec(f.read_text(), ns)
    eq = model(spec).equations()
    for k in ["Mbar", "Nbar", "Bbar", "R", "A", "C", "d"]:
        assert sympy.simplify(ns[k] - eq[k]) == sympy.zeros(*eq[k].shape), k
    # Spec names that are SymPy or Python names stay plain symbols (beta, gamma, lambda).
    assert isinstance(ns["symbols"]["beta"], sympy.Symbol)


@pytest.mark.parametrize("name", ["radius_ratio", "bicycle_robustness"])
def test_a_study_on_a_dask_cluster_equals_the_single_process_run(name):
    # The thesis's radius study (listed cases) and the 200-case Latin hypercube of the bicycle.
    distributed = pytest.importorskip("distributed")
    path = ROOT / "model-specs" / "studies" / f"{name}.toml"
    alone = rollgen.study(path)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            spread = rollgen.study(path, client=client)
            three = rollgen.study(path, client=client, shards=3)
    as_rows = lambda r: (list(r.index), list(r.columns), r.to_numpy().tolist()) if hasattr(r, "to_numpy") else (r["cases"], r["columns"], r["rows"])
    a, b, c = as_rows(alone), as_rows(spread), as_rows(three)
    assert len(a[0]) >= 3 and a[0] == b[0] == c[0] and a[1] == b[1] == c[1]
    # Bit for bit (NaN where a case gives no value).
    same = lambda x, y: all(np.array_equal(np.array(p, dtype=float), np.array(q, dtype=float), equal_nan=True) for p, q in zip(x, y))
    assert same(a[2], b[2]) and same(a[2], c[2])
