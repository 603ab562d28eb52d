"""The MATLAB formats in GNU Octave: `linearize --format matlab` (ss objects; eigenvalues
against `rollgen analyze`) and `derive --format matlab` (symbolic matrices; values against
`rollgen eval`). Skipped, with the reason, where Octave or its packages are not installed
(.ci/run installs octave, octave-control and octave-symbolic from the distribution).
"""

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from test_rollgen import BIN, ROOT, SPECS, cli, random_point, model

OCTAVE = shutil.which("octave")


def octave(script, cwd, packages):
    if OCTAVE is None:
        pytest.skip("GNU Octave is not installed (apt-get install octave octave-control octave-symbolic)")
    loads = "".join(f"pkg load {p}; " for p in packages)
    env = dict(os.environ)
    # Octave's symbolic package runs SymPy in this Python (the test's own, which has it).
    env.setdefault("PYTHON", sys.executable)
    r = subprocess.run(
        [OCTAVE, "--no-gui", "--quiet", "--no-window-system", "--eval", f"{loads}warning('off', 'all'); {script}"],
        capture_output=True, text=True, cwd=cwd, env=env,
    )
    if r.returncode != 0 and "package" in r.stderr and "not installed" in r.stderr:
        pytest.skip(f"an Octave package is missing: {r.stderr.strip()[:200]}")
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_linearize_matlab_runs_in_octave_with_analyzes_eigenvalues(tmp_path):
    checked = 0
    for spec in SPECS:
        report = json.loads(cli("analyze", spec, "--json"))
        if not report["models"]:
            continue
        f = tmp_path / f"{spec.stem}_linear.m"
        f.write_text(cli("linearize", spec, "--format", "matlab"))
        prints = " ".join(
            f"e = eig(A_{m['name']}); printf('{m['name']} %d\\n', numel(e)); printf('%.17g %.17g\\n', [real(e) imag(e)]'); "
            f"assert(isequal(sys_{m['name']}.StateName(:)', {{{', '.join(repr(s) for s in m['state'])}}}));"
            for m in report["models"]
        )
        out = octave(f"run('{f.name}'); {prints}", tmp_path, ["control"]).split("\n")
        k = 0
        for m in report["models"]:
            name, n = out[k].split()
            assert name == m["name"]
            ours = [complex(*map(float, out[k + 1 + i].split())) for i in range(int(n))]
            k += 1 + int(n)
            theirs = [complex(re, im) for re, im in m["numeric"]["eigenvalues"]]
            assert len(ours) == len(theirs), (spec.stem, m["name"])
            for z in theirs:
                j = int(np.argmin([abs(z - w) for w in ours]))
                assert abs(z - ours[j]) <= 1e-12 * max(1.0, abs(z)), (spec.stem, m["name"], z, ours)
                ours.pop(j)
            checked += 1
    assert checked >= 20


@pytest.mark.parametrize("name", ["disk_ground", "twip"])
def test_derive_matlab_evaluated_by_octave_is_evals(tmp_path, name):
    spec = ROOT / "model-specs" / f"{name}.toml"
    f = tmp_path / f"{name}_eqs.m"
    f.write_text(cli("derive", spec, "--format", "matlab"))
    m = model(spec)
    x, u, ev = random_point(m, np.random.default_rng(5))
    values = dict(m.params)
    values.update(ev["q"])
    values.update({f"{k}d": v for k, v in ev["qd"].items()})
    values.update(dict(zip(m.inputs, u)))
    names = sorted(values)
    syms = "{" + ", ".join(f"s_{n}" for n in names) + "}"
    # sym(x, 'f'): the double's exact value (a plain double would go through the symbolic
    # package's rational guess, off by 1e-9).
    vals = "{" + ", ".join(f"sym({float(values[n])!r}, 'f')" for n in names) + "}"
    script = (
        f"run('{f.name}'); vars = {syms}; vals = {vals}; "
        "M = double(subs(Mbar, vars, vals)); N = double(subs(Nbar, vars, vals)); "
        "printf('ROLLGEN\\n'); printf('%d %d\\n', size(M)); printf('%.17g\\n', M'); printf('%.17g\\n', N);"
    )
    # The symbolic package prints a banner first.
    out = octave(script, tmp_path, ["symbolic"]).split("ROLLGEN\n", 1)[1].split()
    r, c = int(out[0]), int(out[1])
    got_m = np.array(list(map(float, out[2 : 2 + r * c]))).reshape(r, c)
    got_n = np.array(list(map(float, out[2 + r * c : 2 + r * c + r])))
    want_m, want_n = np.array(ev["Mbar"]), np.array(ev["Nbar"])
    assert np.max(np.abs(got_m - want_m)) <= 1e-12 * max(1.0, np.max(np.abs(want_m)))
    assert np.max(np.abs(got_n - want_n)) <= 1e-12 * max(1.0, np.max(np.abs(want_n)))
