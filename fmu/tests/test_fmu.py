"""rollgen's FMUs in FMPy, the importer: `rollgen fmu` of three models, validated by FMPy and
simulated by it (Co-Simulation on rollgen's integrator, Model Exchange on FMPy's CVode), against
`rollgen simulate` of the same scenario.

The binary is $ROLLGEN_BIN, else target/release/rollgen of this repository; the FMU runtime
library beside it (`cargo build --release -p rollgen-fmu`), or $ROLLGEN_FMU_LIBRARY.
"""

import os
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SPECS = ROOT / "model-specs"
BIN = os.environ.get("ROLLGEN_BIN", str(ROOT / "target" / "release" / "rollgen"))

# (spec, scenario): the disk, Gyrover System[2] on the 20° incline under LQR (the thesis's
# §4.1.1; the spec of that scenario is gyrover_system2, which extends gyrover_incline), and
# the Whipple bicycle.
CASES = [
    ("disk_ground", "disk_wobble"),
    ("gyrover_system2", "incline_state_feedback"),
    ("bicycle_whipple", "bicycle_5ms"),
]
TOL = 1e-6


def cli(*args):
    r = subprocess.run([BIN, *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r.stdout


def cli_fails(*args):
    r = subprocess.run([BIN, *map(str, args)], capture_output=True, text=True)
    assert r.returncode != 0, r.stdout
    return r.stderr


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    return tmp_path_factory.mktemp("fmus")


def export(out, spec, scenario=None, version=3):
    d = out / f"{scenario or spec}_fmi{version}"
    args = ["fmu", SPECS / f"{spec}.toml", "--out", d, "--fmi-version", version]
    if scenario:
        args += ["--scenario", SPECS / "scenarios" / f"{scenario}.toml"]
    cli(*args)
    return d / f"{spec}.fmu"


def reference(out, scenario):
    """`rollgen simulate`'s run: (times, {column: values})."""
    d = out / f"sim_{scenario}"
    cli("simulate", SPECS / "scenarios" / f"{scenario}.toml", "--out", d)
    lines = (d / f"{scenario}.csv").read_text().splitlines()
    assert lines[0].startswith("# units:")
    names = lines[1].split(",")
    data = np.array([[float(x) for x in line.split(",")] for line in lines[2:]])
    return data[:, 0], {n: data[:, k] for k, n in enumerate(names)}


def states(fmu):
    md = fmpy.read_model_description(str(fmu))
    return md, [v.name for v in md.modelVariables if v.causality == "local" and v.initial == "exact"]


def worst(result, times, ref, names):
    """The largest |FMU − rollgen simulate| / max(1, |x|) over the states named in both."""
    assert np.allclose(result["time"], times, rtol=0, atol=1e-9)
    w = 0.0
    for n in names:
        if n in ref:
            d = np.abs(result[n] - ref[n]) / np.maximum(1.0, np.abs(ref[n]))
            w = max(w, float(d.max()))
    return w


@pytest.mark.parametrize("version", [3, 2])
@pytest.mark.parametrize("spec,scenario", CASES)
def test_fmu_validates(out, spec, scenario, version):
    for fmu in [export(out, spec, version=version), export(out, spec, scenario, version)]:
        assert validate_fmu(str(fmu)) == []
        md = fmpy.read_model_description(str(fmu))
        assert md.fmiVersion == f"{version}.0"
        assert md.modelExchange is not None and md.coSimulation is not None
        params = [v for v in md.modelVariables if v.causality == "parameter"]
        assert params and all(v.variability == "tunable" for v in params)
        assert all(v.description for v in params)


@pytest.mark.parametrize("version", [3, 2])
@pytest.mark.parametrize("spec,scenario", CASES)
@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
def test_fmu_follows_simulate(out, spec, scenario, kind, version):
    fmu = export(out, spec, scenario, version)
    md, names = states(fmu)
    times, ref = reference(out, scenario)
    exp = md.defaultExperiment
    r = fmpy.simulate_fmu(
        str(fmu),
        fmi_type=kind,
        output=names,
        stop_time=float(exp.stopTime),
        output_interval=float(times[1] - times[0]),
        relative_tolerance=1e-11 if kind == "ModelExchange" else None,
    )
    w = worst(r, times, ref, names)
    print(f"{spec} + {scenario}, FMI {version}.0 {kind}: worst |FMU - simulate| / max(1, |x|) = {w:.2e}")
    assert w <= TOL, w


def test_fmu_without_scenario_is_the_open_loop_model(out):
    """The disk's own FMU started as disk_wobble starts (β = 80°, γ̇ = 15 rad/s) is disk_wobble,
    which has no controller."""
    fmu = export(out, "disk_ground")
    md, names = states(fmu)
    times, ref = reference(out, "disk_wobble")
    for kind in ["CoSimulation", "ModelExchange"]:
        r = fmpy.simulate_fmu(
            str(fmu),
            fmi_type=kind,
            start_values={"beta": 1.3962634015954636, "gammad": 15.0},
            output=names,
            stop_time=10.0,
            output_interval=float(times[1] - times[0]),
            relative_tolerance=1e-12,
        )
        assert worst(r, times, ref, names) <= TOL


def test_a_changed_parameter_is_the_scenario_with_it(out):
    """A parameter set through FMI (the incline's spin Ω₀) designs the LQR again at it, as
    `rollgen simulate` of the scenario with that [params] value does."""
    fmu = export(out, "gyrover_system2", "incline_state_feedback")
    md, names = states(fmu)
    src = (SPECS / "scenarios" / "incline_state_feedback.toml").read_text()
    assert "Omega0 = -15.0" in src
    d = out / "omega12"
    d.mkdir(exist_ok=True)
    (d / "sc.toml").write_text(
        src.replace("Omega0 = -15.0", "Omega0 = -12.0").replace(
            '"../gyrover_system2.toml"', '"' + str(SPECS / "gyrover_system2.toml") + '"'
        )
    )
    cli("simulate", d / "sc.toml", "--out", d / "run")
    lines = (d / "run" / "incline_state_feedback.csv").read_text().splitlines()
    cols = lines[1].split(",")
    data = np.array([[float(x) for x in line.split(",")] for line in lines[2:]])
    ref = {n: data[:, k] for k, n in enumerate(cols)}
    r = fmpy.simulate_fmu(
        str(fmu), start_values={"Omega0": -12.0}, output=names, output_interval=float(data[1, 0] - data[0, 0])
    )
    assert worst(r, data[:, 0], ref, names) <= TOL


def run_logged(fmu, version=3, **kw):
    """simulate_fmu with a logger: (the exception or None, the messages logged)."""
    seen = []

    def logger(*args):
        # FMI 3.0: (env, status, category, message); FMI 2.0: (env, instance, status,
        # category, message as a printf format, and its argument).
        if version == 3:
            _, status, _, message = args
        else:
            status, message = args[2], args[5] if len(args) > 5 else args[4]
        seen.append((status, message.decode() if isinstance(message, bytes) else str(message)))

    try:
        fmpy.simulate_fmu(str(fmu), logger=logger, **kw)
        return None, seen
    except Exception as e:  # FMPy raises FMICallException for fmi3Error
        return e, seen


@pytest.mark.parametrize(
    "values,says",
    [
        ({"m": float("nan")}, "`m` = NaN: not a finite number"),
        ({"m": float("inf")}, "`m` = inf: not a finite number"),
        ({"m": -1.0}, "the mass matrix is singular at this state"),
        ({"m": 0.0, "I_x": 0.0}, "with the parameters set (m = 0, I_x = 0), the model cannot be prepared"),
    ],
)
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # FMPy's CVode callback re-raises
@pytest.mark.parametrize("version", [3, 2])
def test_bad_parameters_are_errors_with_a_message(out, values, says, version):
    fmu = export(out, "disk_ground", version=version)
    for kind in ["CoSimulation", "ModelExchange"]:
        err, seen = run_logged(fmu, fmi_type=kind, start_values=values, stop_time=0.1, version=version)
        assert err is not None, values
        errors = [m for s, m in seen if s >= 3]
        assert any(says in m for m in errors), (values, seen)


def test_a_changed_resource_is_refused(out, tmp_path):
    fmu = export(out, "disk_ground")
    bad = tmp_path / "bad.fmu"
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename.endswith("spec/disk_ground.toml"):
                data = data.replace(b"value = 1.25", b"value = 2.5")
            zout.writestr(item, data)
    err, seen = run_logged(bad, stop_time=0.1)
    assert err is not None
    assert any("instantiation token" in m for _, m in seen), seen


def test_export_is_deterministic_and_refuses_garbage(out, tmp_path):
    a = export(out, "bicycle_whipple").read_bytes()
    cli("fmu", SPECS / "bicycle_whipple.toml", "--out", tmp_path / "again")
    assert (tmp_path / "again" / "bicycle_whipple.fmu").read_bytes() == a
    # A scenario of another spec.
    err = cli_fails(
        "fmu", SPECS / "disk_ground.toml", "--scenario", SPECS / "scenarios" / "bicycle_5ms.toml", "--out", tmp_path / "x"
    )
    assert "the scenario runs" in err
    # A spec with a typo: located.
    typo = tmp_path / "typo.toml"
    typo.write_text((SPECS / "disk_ground.toml").read_text().replace("[parameters]", "[parameterz]", 1))
    err = cli_fails("fmu", typo, "--out", tmp_path / "y")
    assert "typo.toml:" in err
    # A library that is not rollgen's.
    fake = tmp_path / "fake.so"
    fake.write_bytes(b"\x7fELF not really")
    r = subprocess.run(
        [BIN, "fmu", SPECS / "disk_ground.toml", "--out", tmp_path / "z"],
        capture_output=True,
        text=True,
        env={**os.environ, "ROLLGEN_FMU_LIBRARY": str(fake)},
    )
    assert r.returncode != 0 and "not the FMU runtime library" in r.stderr
