"""The README's tour in Python: derive, linearise, analyse, simulate.

    pip install ./python numpy scipy sympy control
    python python/examples/tour.py
"""

from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import rollgen

ROOT = Path(__file__).resolve().parents[2]

# 1. Derive a spec (any folder) and look at it.
m = rollgen.load(ROOT / "model-specs" / "disk_ground.toml")
print(m, "\nparameters:", m.params, "\nstates:", m.states)

# 2. The derived equations as SymPy matrices.
eq = m.equations()
print("M̄ =", eq["Mbar"])

# 3. A linear model in python-control: the two-wheeled inverted pendulum, with its inputs.
twip = rollgen.load(ROOT / "model-specs" / "twip.toml")
lin = twip.linearize()
print("A =\n", lin.A, "\neigenvalues:", lin.eigenvalues())
try:
    sys = lin.to_control()
    print(sys)
except ImportError:
    print("(python-control is not installed)")

# 4. Simulate: SciPy on the compiled right-hand side, and rollgen's own scenario.
x0 = np.zeros(len(m.states))
x0[m.states.index("beta")] = 80 * np.pi / 180
x0[m.states.index("gammad")] = 15.0
sol = solve_ivp(m.ode(), (0, 10), x0, method="DOP853", rtol=1e-10, atol=1e-12)
print("β after 10 s (SciPy):", sol.y[m.states.index("beta"), -1])
run = rollgen.simulate(ROOT / "model-specs" / "scenarios" / "disk_wobble.toml")
beta = run["beta"]
print("β after 10 s (rollgen simulate):", np.asarray(beta)[-1])

# 5. A batch of states in one call (no Python loop).
batch = np.tile(x0, (1000, 1))
print("ẋ of 1000 states:", m.rhs(0.0, batch).shape)
