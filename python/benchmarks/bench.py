"""Benchmarks of the Python package (a script, not a timed test): python python/benchmarks/bench.py

1. one `rhs` call from Python on gyrover_ground;
2. a 10^5-row batch, per state, against the same compiled code called from Rust in a loop;
3. solve_ivp with `ode()` against solve_ivp with a SymPy-lambdified right-hand side (M̄ and
   N̄ lambdified, q̈₂ = −M̄⁻¹ N̄ by numpy.linalg.solve), same model, method and tolerances.

Each figure is the best and the worst of several repetitions, interleaved where two are compared.
"""

import sys
import time
from pathlib import Path

import numpy as np

import rollgen

ROOT = Path(__file__).resolve().parents[2]


def per_call(f, n):
    t0 = time.perf_counter()
    for _ in range(n):
        f()
    return (time.perf_counter() - t0) / n


def lambdified_rhs(m):
    """A right-hand side from the SymPy equations, as a SymPy user would write it."""
    import sympy

    eq = m.equations()
    syms = eq["symbols"]
    coords, indep = eq["coordinates"], eq["independent"]
    qs = [syms[c] for c in coords]
    rates = [syms[f"{c}d"] for c in indep]
    params = [syms[p] for p in m.params]
    inputs = [syms[u] for u in eq["inputs"] if u in syms]
    args = qs + rates + params + inputs
    mass = sympy.lambdify(args, eq["Mbar"], "numpy")
    force = sympy.lambdify(args, eq["Nbar"], "numpy")
    cmat = sympy.lambdify(args, eq["C"], "numpy")
    dvec = sympy.lambdify(args, eq["d"], "numpy")
    pvals = list(m.params.values())
    index = {s: i for i, s in enumerate(m.states)}

    def f(t, x):
        q = [x[index[c]] if c in index else 0.0 for c in coords]
        r = [x[index[f"{c}d"]] for c in indep]
        a = q + r + pvals + [0.0] * len(inputs)
        qdd = np.linalg.solve(np.array(mass(*a), dtype=float), -np.array(force(*a), dtype=float).ravel())
        qd = np.array(cmat(*a), dtype=float) @ np.array(r) + np.array(dvec(*a), dtype=float).ravel()
        out = np.zeros(len(x))
        for k, c in enumerate(coords):
            if c in index:
                out[index[c]] = qd[k]
        for k, c in enumerate(indep):
            out[index[f"{c}d"]] = qdd[k]
        return out

    return f


def main():
    from scipy.integrate import solve_ivp

    m = rollgen.load(ROOT / "model-specs" / "gyrover_ground.toml")
    print(f"model {m.name}: {len(m.states)} states, backend {m.backend}")
    x = np.zeros(len(m.states))
    x[m.states.index("beta")] = 1.4
    x[m.states.index("gammad")] = 5.0
    rhs = m.rhs
    single = [per_call(lambda: rhs(0.0, x), 20000) for _ in range(5)]
    print(f"1. one rhs call: {min(single) * 1e6:.2f} to {max(single) * 1e6:.2f} µs")
    f = m.ode()
    single_ode = [per_call(lambda: f(0.0, x), 20000) for _ in range(5)]
    print(f"   one ode() call: {min(single_ode) * 1e6:.2f} to {max(single_ode) * 1e6:.2f} µs")

    rng = np.random.default_rng(1)
    batch = np.tile(x, (100_000, 1)) + rng.uniform(-0.1, 0.1, (100_000, len(x)))
    py, rs = [], []
    for _ in range(5):
        t0 = time.perf_counter()
        rhs(0.0, batch)
        py.append((time.perf_counter() - t0) / len(batch))
        rs.append(m._m._bench_rust_batch(batch) / len(batch))
    ratio = [a / b for a, b in zip(py, rs)]
    print(
        f"2. 1e5-row batch: {min(py) * 1e9:.0f} to {max(py) * 1e9:.0f} ns per state from Python, "
        f"{min(rs) * 1e9:.0f} to {max(rs) * 1e9:.0f} ns from Rust; ratio {min(ratio):.2f} to {max(ratio):.2f}"
    )

    lam = lambdified_rhs(m)
    assert np.allclose(lam(0.0, x), rhs(0.0, x), rtol=1e-9, atol=1e-12), (lam(0.0, x), rhs(0.0, x))
    lam_call = [per_call(lambda: lam(0.0, x), 2000) for _ in range(3)]
    print(f"   lambdify + numpy rhs: {min(lam_call) * 1e6:.1f} to {max(lam_call) * 1e6:.1f} µs a call")
    # gyrover_ground open loop falls flat (a singular M̄) within a second: its integration is
    # 0.4 s from β = π/2 − 0.01, γ̇ = 15 rad/s (5,342 evaluations); then the simplified Gyrover
    # (System[2], gyrover_system2, 10 states) for 5 s and the rolling disk's wobble
    # (disk_wobble.toml) for 10 s, from β = 80°, γ̇ = 15 rad/s.
    for spec, T, beta in [
        ("gyrover_ground", 0.4, np.pi / 2 - 0.01),
        ("gyrover_system2", 5.0, 1.3962634015954636),
        ("disk_ground", 10.0, 1.3962634015954636),
    ]:
        solve(rollgen.load(ROOT / "model-specs" / f"{spec}.toml"), T, beta)
    return 0


def solve(m, T, beta):
    from scipy.integrate import solve_ivp

    f, lam = m.ode(), lambdified_rhs(m)
    x = np.zeros(len(m.states))
    x[m.states.index("beta")] = beta
    x[m.states.index("gammad")] = 15.0
    print(f"model {m.name}: {len(m.states)} states, backend {m.backend}")
    a_t, b_t = [], []
    for _ in range(3):
        t0 = time.perf_counter()
        s1 = solve_ivp(f, (0, T), x, method="DOP853", rtol=1e-9, atol=1e-12)
        a_t.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        s2 = solve_ivp(lam, (0, T), x, method="DOP853", rtol=1e-9, atol=1e-12)
        b_t.append(time.perf_counter() - t0)
    speed = [b / a for a, b in zip(a_t, b_t)]
    print(
        f"3. solve_ivp {T} s DOP853: ode() {min(a_t) * 1e3:.1f} to {max(a_t) * 1e3:.1f} ms ({s1.nfev} evaluations), "
        f"lambdified {min(b_t) * 1e3:.0f} to {max(b_t) * 1e3:.0f} ms ({s2.nfev}); ode() {min(speed):.0f} to {max(speed):.0f}x faster"
    )


if __name__ == "__main__":
    sys.exit(main())
