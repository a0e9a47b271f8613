"""Fuzz suite: any input gives a named error or a verified success, never a
traceback, a hang or an unverified number.

Four fronts, each a hypothesis test: bytes of a vehicle file through the
CLI; command-line arguments of the fast commands; dispersion and
requirement files; the numerical core on matrices of any magnitude. "Named
error" means an lvhinf error (through the CLI: one line on stderr and exit 2
or 3, never the one-line "internal error" of a bug); "verified success" means
the number is re-checked here by an independent computation.

The default profile (CI) runs a few dozen examples per front, within a
minute; ``-m slow`` runs the same fronts deeper.
"""

from __future__ import annotations

import inspect
import json
import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lvhinf import LvhinfError, hinf_norm_peak, hinf_state_feedback
from lvhinf.cli.main import main

QUICK = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
DEEP = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

HEADER = "time [s],Zv [1/s],Zq [m/s],Ztheta [m/s^2],Zdelta [m/s^2],Mv [1/(m s)],Mq [1/s],Mdelta [1/s^2]\n"
ROW = "{t},-0.0165,608.84,-6.4939,-19.6,0.0001,-0.0061,-6.37\n"

# Numbers a hostile user types: huge, tiny, signed, not numbers.
NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, -1e-9, 1e300, -1e300, 1e154, 150.0, 150.0000001, -1.0]),
    st.integers(min_value=-10**30, max_value=10**30),
)
TEXTS = st.one_of(NUMBERS.map(repr), st.text(max_size=12), st.sampled_from(["nan", "-inf", "1e999", "0x10", "", "--"]))


def _run_cli(argv, capsys) -> int:
    """The command's exit code; a clean failure is an lvhinf line, not a bug."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own usage error
        code = exc.code
    err = capsys.readouterr().err
    assert "internal error" not in err and "Traceback" not in err, (argv, err)
    assert code in (0, 1, 2, 3), (argv, code, err)
    if code == 1:  # a NumericalError: still one named line
        assert err.startswith(f"lvhinf {argv[0]}: error: "), (argv, err)
    return code


def _valid_csv(n: int = 4) -> str:
    return HEADER + "".join(ROW.format(t=t) for t in np.linspace(0.0, 150.0, n))


def _mutated_table(data) -> bytes:
    """A vehicle table a user might have broken: random bytes, a valid table
    with a cell, a line or the encoding damaged, or JSON of any shape."""
    kind = data.draw(st.sampled_from(["bytes", "cell", "line", "encoding", "json"]))
    if kind == "bytes":
        return data.draw(st.binary(max_size=300))
    text = _valid_csv(data.draw(st.integers(1, 6)))
    lines = text.splitlines(keepends=True)
    if kind == "cell":
        i = data.draw(st.integers(0, len(lines) - 1))
        cells = lines[i].rstrip("\n").split(",")
        j = data.draw(st.integers(0, len(cells) - 1))
        cells[j] = data.draw(TEXTS).replace("\n", " ")
        lines[i] = ",".join(cells) + "\n"
        return "".join(lines).encode()
    if kind == "line":
        i = data.draw(st.integers(0, len(lines)))
        lines.insert(i, data.draw(st.text(max_size=40)) + "\n")
        return "".join(lines).encode("utf-8", "surrogatepass")
    if kind == "encoding":
        return data.draw(st.sampled_from([b"\xef\xbb\xbf", b"", b"\xff\xfe"])) + text.encode(
            data.draw(st.sampled_from(["utf-8", "latin-1", "utf-16"])))
    doc = data.draw(st.recursive(
        st.none() | st.booleans() | NUMBERS | st.text(max_size=8),
        lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.sampled_from(
            ["time", "columns", "units", "Zv", "source", "interpolation"]), inner, max_size=4), max_leaves=20))
    return json.dumps(doc, allow_nan=True).encode()


def _fronts(check):
    """The quick test (every run) and the deep one (-m slow) of one fuzz
    front; ``check`` takes the drawn data and whichever of tmp_path and capsys
    it names."""
    wanted = inspect.signature(check).parameters

    def call(data, tmp_path, capsys):
        fixtures = {"tmp_path": tmp_path, "capsys": capsys}
        check(data, **{k: v for k, v in fixtures.items() if k in wanted})

    @QUICK
    @given(data=st.data())
    def quick(data, tmp_path, capsys):
        call(data, tmp_path, capsys)

    @pytest.mark.slow
    @DEEP
    @given(data=st.data())
    def deep(data, tmp_path, capsys):
        call(data, tmp_path, capsys)

    return quick, deep


def _check_vehicle_bytes(data, tmp_path, capsys):
    raw = _mutated_table(data)
    suffix = data.draw(st.sampled_from([".csv", ".json"]))
    path = tmp_path / f"vehicle{suffix}"
    path.write_bytes(raw)
    _run_cli(["design", "--time", "60", "--gamma", "20", "--vehicle", str(path), "--json"], capsys)


test_any_vehicle_file_gives_a_named_error_or_a_design, test_any_vehicle_file_deep = _fronts(_check_vehicle_bytes)


def _check_arguments(data, tmp_path, capsys):
    command = data.draw(st.sampled_from(["design", "margins", "margins-sweep"]))
    value = data.draw(TEXTS)
    if command == "design":
        options = {"--time": "60", "--gamma": "20"}
        options[data.draw(st.sampled_from(["--time", "--gamma"]))] = value
        argv = ["design", *(x for pair in options.items() for x in pair)]
    elif command == "margins":
        option = data.draw(st.sampled_from(["--time", "--skew", "--aero-gm-db", "--rigid-pm-deg"]))
        argv = ["margins", "--controller", "lti", "--time", "60", "--out", str(tmp_path)]
        if option == "--time":
            argv[argv.index("--time") + 1] = value
        else:
            argv += [option, value]
    else:
        start, stop, step = (data.draw(TEXTS) for _ in range(3))
        argv = ["margins", "--controller", "lti", "--times", f"{start}:{stop}:{step}", "--out", str(tmp_path)]
        if not _small_sweep(start, stop, step):
            argv[argv.index("--times") + 1] = f"{start}:{stop}:1e-9"  # keep the run short: refused for size
    _run_cli(argv + ["--json"], capsys)


def _small_sweep(start, stop, step) -> bool:
    """A sweep that, if accepted, runs in well under a second."""
    try:
        a, b, c = float(start), float(stop), float(step)
    except ValueError:
        return True
    return not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c) and c > 0 and b >= a) \
        or (b - a) / c < 5


test_any_argument_gives_a_named_error_or_a_result, test_any_argument_deep = _fronts(_check_arguments)


TOML_VALUES = st.recursive(
    st.booleans() | st.integers(-10**6, 10**6) | st.floats(allow_nan=True) | st.text(max_size=6)
    | st.sampled_from(["Zv", "normal", "uniform", "lognormal", "CNalpha", "mass", "turbulence_sigma_m_s"]),
    lambda inner: st.lists(inner, max_size=3), max_leaves=8)


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return {math.inf: "inf", -math.inf: "-inf"}.get(value, "nan" if math.isnan(value) else repr(value))
    if isinstance(value, (int,)):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value)
    return "[" + ", ".join(_toml(v) for v in value) + "]"


def _check_dispersion_file(data, tmp_path):
    from lvhinf.studies.dispersions import DispersionSet, read_dispersions, sample
    from lvhinf.studies.requirements import read_requirements

    keys = ["name", "distribution", "sigma", "truncate_sigma", "low", "high", "median", "between", "rho", "junk"]
    lines = []
    for _ in range(data.draw(st.integers(0, 3))):
        lines.append(data.draw(st.sampled_from(["[[parameter]]", "[[correlation]]", "[x]"])))
        for key in data.draw(st.lists(st.sampled_from(keys), max_size=5, unique=True)):
            lines.append(f"{key} = {_toml(data.draw(TOML_VALUES))}")
    text = "\n".join(lines) + "\n"
    path = tmp_path / "d.toml"
    path.write_text(text, encoding="utf-8")
    try:
        d = read_dispersions(path)
    except LvhinfError:
        pass
    else:
        assert isinstance(d, DispersionSet)
        x = sample(d, n=4, seed=0)
        assert x.shape == (4, len(d.parameters)) and np.all(np.isfinite(x))
    try:
        read_requirements(path)
    except LvhinfError:
        pass


(test_any_dispersion_or_requirement_file_is_read_or_named,
 test_any_dispersion_or_requirement_file_deep) = _fronts(_check_dispersion_file)


def _check_margin_table(data, tmp_path):
    """A requirements file's [margins] table and windows: read (and then a
    schedule that answers at any time) or a named error."""
    from lvhinf.studies.requirements import MarginSchedule, read_margin_requirements

    keys = ["aero_gm_db", "rigid_gm_db", "rigid_pm_deg", "delay_margin_s", "from_s", "to_s", "junk"]
    lines = ["[margins]"]
    for key in data.draw(st.lists(st.sampled_from(keys), max_size=3, unique=True)):
        lines.append(f"{key} = {_toml(data.draw(TOML_VALUES))}")
    for _ in range(data.draw(st.integers(0, 3))):
        lines.append("[[margins.window]]")
        for key in data.draw(st.lists(st.sampled_from(keys), max_size=4, unique=True)):
            lines.append(f"{key} = {_toml(data.draw(TOML_VALUES))}")
    path = tmp_path / "m.toml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    try:
        schedule = read_margin_requirements(path)
    except LvhinfError:
        return
    assert isinstance(schedule, MarginSchedule)
    for t in (0.0, 60.0, 1e9):
        r = schedule.at(t)
        assert all(v is None or (math.isfinite(v) and v >= 0) for v in
                   (r.aero_gm_db, r.rigid_gm_db, r.rigid_pm_deg, r.delay_margin_s))


JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(max_size=6) | st.sampled_from(["e_m", "vz", "int_e_m", "q_m"]),
    lambda inner: st.lists(inner, max_size=3), max_leaves=12)


def _check_margin_table_and_controller_file(data, tmp_path):
    _check_margin_table(data, tmp_path)
    _check_controller_file(data, tmp_path)


def _check_controller_file(data, tmp_path):
    """Any controller document: a named error, or a controller whose matrices
    are finite at any time and that a loop can be built around."""
    from lvhinf.control.controller_file import parse_controller

    keys = ["lvhinf_controller", "name", "measurements", "times", "Ak", "Bk", "Ck", "Dk", "gamma", "junk"]
    doc = {k: data.draw(JSON_VALUES) for k in data.draw(st.lists(st.sampled_from(keys), max_size=9, unique=True))}
    if data.draw(st.booleans()):
        doc.update({"lvhinf_controller": 1, "measurements": data.draw(st.sampled_from([["e_m"], ["int_e_m", "e_m", "vz"]]))})
    if data.draw(st.booleans()):  # a well-formed schedule of static gains with any numbers in it
        n = data.draw(st.integers(1, 3))
        ny = len(doc.get("measurements", ["e_m"])) if isinstance(doc.get("measurements"), list) else 1
        number = st.floats(-1e12, 1e12, allow_nan=False)
        doc.update({"lvhinf_controller": 1, "Ak": [[] for _ in range(n)], "Bk": [[] for _ in range(n)],
                    "Ck": [[[]] for _ in range(n)],
                    "Dk": [[[data.draw(number) for _ in range(ny)]] for _ in range(n)],
                    "times": None if n == 1 else sorted(data.draw(st.lists(number, min_size=n, max_size=n)))})
    try:
        f = parse_controller(json.dumps(doc), "fuzz")
    except LvhinfError:
        return
    for t in (0.0, 60.0, 150.0):
        assert all(np.all(np.isfinite(m)) for m in f.controller.matrices(t))


(test_any_margin_table_or_controller_file_is_read_or_named,
 test_any_margin_table_or_controller_file_deep) = _fronts(_check_margin_table_and_controller_file)


MAGNITUDE = st.sampled_from([1e-200, 1e-70, 1e-8, 1.0, 1e8, 1e70, 1e200])


def _sweep_peak(A, B, C, D) -> float:
    """max σ̄ over a dense grid around the poles (a lower bound of the norm)."""
    mags = np.abs(np.linalg.eigvals(A))
    w = np.geomspace(max(mags.min(), 1e-300) * 1e-2, mags.max() * 1e2, 2000) if mags.max() > 0 else np.array([0.0])
    n = A.shape[0]
    return max(np.linalg.norm(C @ np.linalg.solve(1j * x * np.eye(n) - A, B) + D, 2) for x in np.concatenate([[0], w]))


def _check_core(data):
    seed = data.draw(st.integers(0, 2**32 - 1))
    n = data.draw(st.integers(1, 4))
    rng = np.random.default_rng(seed)
    time_scale, b_scale, c_scale = data.draw(MAGNITUDE), data.draw(MAGNITUDE), data.draw(MAGNITUDE)
    A = (rng.standard_normal((n, n)) - 2.0 * np.eye(n)) * time_scale
    B = rng.standard_normal((n, 2)) * b_scale * time_scale
    C = rng.standard_normal((2, n)) * c_scale
    D = rng.standard_normal((2, 2)) * data.draw(st.sampled_from([0.0, b_scale * c_scale]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            r = hinf_norm_peak(A, B, C, D)
        except LvhinfError:
            r = None
        if r is not None and math.isfinite(r.upper) and np.all(np.linalg.eigvals(A).real < 0):
            assert r.value <= r.upper
            assert _sweep_peak(A, B, C, D) <= r.upper * (1 + 1e-6)  # the certified bound is above every sample
        # A state-feedback design on the same data: a named error, or a
        # controller whose closed loop is re-checked here.
        B2 = rng.standard_normal((n, 1)) * b_scale * time_scale
        C1 = np.vstack([C, np.zeros((1, n))])
        D12 = np.vstack([np.zeros((2, 1)), [[c_scale]]])
        try:
            s = hinf_state_feedback(A, B, B2, C1, D12)
        except LvhinfError:
            return
        Acl = A - B2 @ s.K
        assert np.all(np.linalg.eigvals(Acl).real < 0)
        assert hinf_norm_peak(Acl, B, C1 - D12 @ s.K).value <= s.gamma * (1 + 1e-9)
        assert s.gamma_lower <= s.gamma_opt <= s.gamma


(test_the_core_on_any_magnitude_names_its_error_or_is_verified,
 test_the_core_on_any_magnitude_deep) = _fronts(_check_core)
