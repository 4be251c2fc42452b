"""The Python front against the CLI: same metrics bit for bit, same messages, the GIL released while Rust runs."""
import json
import math
import os
import pathlib
import subprocess
import threading
import time

import numpy as np
import pytest

import tsbench

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = os.environ.get("TSBENCH_BIN", str(ROOT / "target" / "release" / "tsbench"))
FILE = ROOT / "experiments" / "planar4r_hierarchy.toml"
OVERRIDES = {"methods": ["ns", "ts_hd"], "sweeps": [], "variants": []}
CLI_SETS = ['methods=["ns", "ts_hd"]', "sweeps=[]", "variants=[]"]


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([BIN, *args], capture_output=True, text=True, cwd=ROOT)


def test_the_same_experiment_gives_the_cli_metrics_bit_for_bit(tmp_path):
    out = tmp_path / "cli"
    sets = [x for s in CLI_SETS for x in ("--set", s)]
    done = cli("run", str(FILE), *sets, "--out", str(out), "--quiet")
    assert done.returncode == 0, done.stderr
    from_cli = json.loads((out / "metrics.json").read_text())
    study = tsbench.Experiment.from_file(FILE, overrides=OVERRIDES).run(threads=1)
    from_python = {row.pop("case"): row for row in study.metrics()}
    assert from_python.keys() == from_cli.keys()
    for case, metrics in from_cli.items():
        assert from_python[case].keys() == metrics.keys(), case
        for k, v in metrics.items():
            mine = from_python[case][k]
            if v is None:
                assert math.isnan(mine), (case, k)
            else:
                assert mine == v, (case, k, mine, v)


def test_threads_do_not_change_a_bit():
    e = tsbench.Experiment.from_file(FILE, overrides=OVERRIDES)
    assert e.run(threads=1).metrics() == e.run(threads=2).metrics()


def test_bad_input_raises_with_the_cli_message():
    done = cli("cases", str(FILE), "--set", "dt=-1.0")
    assert done.returncode == 2
    with pytest.raises(ValueError) as err:
        tsbench.Experiment.from_file(FILE, overrides={"dt": -1.0})
    assert str(err.value) == done.stderr.strip().removeprefix("error: ")
    with pytest.raises(TypeError, match="allowed: bool, int, float, str, list, dict"):
        tsbench.Experiment.from_file(FILE, overrides={"dt": object()})
    with pytest.raises(ValueError, match="allowed: an int in 1"):
        tsbench.Experiment.from_file(FILE, overrides=OVERRIDES).run(threads=0)
    with pytest.raises(ValueError, match="unknown robot `nosuchbot`"):
        tsbench.Model("nosuchbot")


def test_traces_are_numpy_arrays_with_nan_where_a_column_does_not_apply():
    text = (ROOT / "examples" / "run_one_case.rs").read_text().split('r#"')[1].split('"#')[0]
    study = tsbench.Experiment.from_toml(text).run()
    trace = study.trace("one_case/ts_hd")
    assert isinstance(trace["alpha"], np.ndarray) and trace["alpha"].size > 100
    assert np.isnan(trace["h2"]).all() and np.isfinite(trace["h"]).all()
    assert trace["alpha"].min() >= 0.3 - 1e-12
    # one name per quantity: the CSV's columns, the law input `time`; joints by name
    assert trace["time"][0] == 0.0 and np.all(np.diff(trace["time"]) > 0)
    for j in ("joint1", "joint4"):
        for prefix in ("q", "qd", "tau"):
            assert trace[f"{prefix}_{j}"].size == trace["time"].size
    assert np.isfinite(trace["ee_x"]).all()
    with pytest.raises(KeyError):
        study.trace("no/such/case")


def test_the_model_matches_tsbench_model():
    q = [0.1, -0.4, 0.3, 1.2, -0.2, 0.5, 0.1]
    done = cli("model", "--robot", "lwr4", "--q", ",".join(map(str, q)), "--json")
    assert done.returncode == 0, done.stderr
    ref = json.loads(done.stdout)
    model = tsbench.Model("lwr4")
    assert model.nv == 7 and len(model.joint_names) == 7
    assert np.array_equal(model.mass_matrix(q), np.asarray(ref["mass_matrix"]))
    assert np.array_equal(model.jacobian(q, "ee"), np.asarray(ref["jacobian"]))
    m, grad = model.reflected_mass(q, [1.0, 0.0, 0.0], "ee")
    assert m == ref["reflected_mass"]
    h = 1e-6
    for k in range(7):
        qp, qm = list(q), list(q)
        qp[k] += h
        qm[k] -= h
        fd = (model.reflected_mass(qp, [1, 0, 0], "ee")[0] - model.reflected_mass(qm, [1, 0, 0], "ee")[0]) / (2 * h)
        assert abs(fd - grad[k]) < 1e-6 * max(1.0, abs(grad[k])), k
    panda = tsbench.Model("panda", locked={"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02})
    assert panda.nv == 7


def test_a_second_thread_runs_while_a_study_runs():
    ticks = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.001)

    t = threading.Thread(target=tick)
    t.start()
    try:
        before = len(ticks)
        tsbench.Experiment.from_file(FILE, overrides=OVERRIDES).run(threads=1)
        during = len(ticks) - before
    finally:
        stop.set()
        t.join()
    assert during > 10, f"the other thread ticked {during} times while the study ran"


def test_methods_and_reports(tmp_path):
    names = [m["name"] for m in tsbench.methods()]
    assert "ts_hd" in names and "qp_scaling" in names
    study = tsbench.Experiment.from_file(FILE, overrides=OVERRIDES).run()
    study.write_reports(tmp_path / "out")
    assert (tmp_path / "out" / "metrics.json").is_file()
    other = tsbench.Experiment.from_file(FILE, overrides={"methods": ["ns"], "sweeps": [], "variants": []}).run()
    with pytest.raises(ValueError, match="--force"):
        other.write_reports(tmp_path / "out")
    other.write_reports(tmp_path / "out", force=True)


def _one_case_text() -> str:
    return (ROOT / "examples" / "run_one_case.rs").read_text().split('r#"')[1].split('"#')[0]


@tsbench.register_law("py_ts_hd")
def py_ts_hd(x, p):
    """TS_Hd (eq. 17) in Python, operation for operation as the built-in law."""
    e_h = max(x["h"] - x["h_d"], 0.0) if math.isfinite(x["h_d"]) else 0.0
    return 1.0 - (x["k_h"] * e_h + x["k_hdot"] * x["e_hdot"])


@tsbench.register_law("py_ts_g")
def py_ts_g(x, p):
    """TS_G (e_H = |h_n|) in Python."""
    return 1.0 - (x["k_h"] * x["minimal_gradient_norm"] + x["k_hdot"] * x["e_hdot"])


def test_laws_written_in_python_reproduce_the_built_in_ones_bit_for_bit():
    sets = {
        "methods": ["ts_hd", "py_ts_hd", "ts_g", "py_ts_g"],
        "scaling.laws.py_ts_hd": {"k_h": 10.0, "k_hdot": 5.0},
        "scaling.laws.ts_g": {"k_h": 0.5, "k_hdot": 0.5},
        "scaling.laws.py_ts_g": {"k_h": 0.5, "k_hdot": 0.5},
    }
    e = tsbench.Experiment.from_toml(_one_case_text(), overrides=sets)
    runs = {row.pop("case"): row for row in e.run(threads=2).metrics()}
    for builtin in ["ts_hd", "ts_g"]:
        ours, theirs = runs[f"one_case/{builtin}"], runs[f"one_case/py_{builtin}"]
        assert ours.keys() == theirs.keys()
        for k in ours:
            assert ours[k] == theirs[k] or (math.isnan(ours[k]) and math.isnan(theirs[k])), (builtin, k)
    names = [m["name"] for m in tsbench.methods()]
    assert "py_ts_hd" in names
    # a sweep over the Python law's own parameter, and thread counts that do not change a bit
    swept = dict(sets, methods=["py_ts_hd"], sweeps=[{"method": "py_ts_hd", "axes": {"scaling.laws.py_ts_hd.k_h": [1.0, 50.0]}}])
    e = tsbench.Experiment.from_toml(_one_case_text(), overrides=swept)
    assert e.cases() == ["one_case/py_ts_hd", "one_case/py_ts_hd/k_h=1.0", "one_case/py_ts_hd/k_h=50.0"]
    assert e.run(threads=1).metrics() == e.run(threads=2).metrics()


def test_an_exception_in_a_python_law_ends_the_case_naming_it():
    @tsbench.register_law("py_broken", params={"k_h": 1.0, "k_hdot": 0.0})
    def broken(x, p):
        if x["time"] > 0.1:
            raise RuntimeError("boom")
        return 1.0

    e = tsbench.Experiment.from_toml(_one_case_text(), overrides={"methods": ["py_broken"]})
    with pytest.raises(ValueError) as err:
        e.run()
    msg = str(err.value)
    assert "one_case/py_broken" in msg and "RuntimeError: boom" in msg, msg
    with pytest.raises(ValueError, match="not a built-in method"):
        tsbench.register_law("ts_hd", broken)
    with pytest.raises(TypeError, match="allowed: a callable"):
        tsbench.register_law("py_x", 3)
    with pytest.raises(ValueError, match="`k_h` is required"):
        tsbench.register_law("py_nogain", lambda x, p: 1.0)
        tsbench.Experiment.from_toml(_one_case_text(), overrides={"methods": ["py_nogain"]})


def test_ctrl_c_stops_a_study_with_keyboard_interrupt():
    import signal
    import time

    long_study = tsbench.Experiment.from_file(ROOT / "experiments" / "lwr_scenarios.toml")
    # a process started in the background by a non-interactive shell inherits SIGINT ignored, and Python then
    # installs no handler: put Python's own back for this test
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(1.0, lambda: signal.raise_signal(signal.SIGINT))
    started = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            long_study.run(threads=1)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    elapsed = time.perf_counter() - started
    assert elapsed < 20.0, f"the interrupt took {elapsed:.1f} s to stop the study"
    # the interpreter is usable afterwards, and a new run completes
    assert tsbench.Experiment.from_file(FILE, overrides=OVERRIDES).run().metrics()


def _in_thread(fn, timeout: float):
    """Run `fn` in a thread; return (finished, what it returned or raised)."""
    out = {}

    def body():
        try:
            out["value"] = fn()
        except BaseException as e:  # noqa: BLE001 - the test inspects whatever it raised
            out["value"] = e

    t = threading.Thread(target=body, daemon=True)
    t.start()
    t.join(timeout)
    return not t.is_alive(), out.get("value")


def test_a_study_started_from_inside_a_law_fails_clearly_instead_of_waiting_for_itself():
    seen = []

    @tsbench.register_law("py_nested", params={"k_h": 1.0, "k_hdot": 0.0})
    def nested(x, p):
        if not seen:
            try:
                tsbench.Experiment.from_toml(_one_case_text(), overrides={"methods": ["ns"]}).run(threads=1)
                seen.append("ran")
            except RuntimeError as e:
                seen.append(str(e))
        return 1.0

    e = tsbench.Experiment.from_toml(_one_case_text(), overrides={"methods": ["py_nested"]})
    finished, value = _in_thread(lambda: e.run(threads=1), 120.0)
    assert finished, "the nested run waited for itself"
    assert not isinstance(value, BaseException), value
    assert seen and "inside a running study" in seen[0], seen


def test_ctrl_c_stops_a_slow_python_law_within_a_step():
    import signal
    import time

    @tsbench.register_law("py_slow", params={"k_h": 1.0, "k_hdot": 0.0})
    def slow(x, p):
        time.sleep(0.005)
        return 1.0

    # one case of about 1000 control steps: 5 s of law calls at 5 ms each
    e = tsbench.Experiment.from_toml(_one_case_text(), overrides={"methods": ["py_slow"]})
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.5, lambda: signal.raise_signal(signal.SIGINT))
    started = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            e.run(threads=1)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    elapsed = time.perf_counter() - started
    assert elapsed < 2.0, f"the interrupt took {elapsed:.1f} s to stop a case of 5 ms steps"


def _os_threads() -> int:
    return len(os.listdir("/proc/self/task"))


def test_worker_threads_stay_bounded_and_thread_counts_are_checked():
    e = tsbench.Experiment.from_file(FILE, overrides={"methods": ["ns"], "sweeps": [], "variants": []})
    top = tsbench._tsbench.max_threads()
    before = _os_threads()
    for k in range(1, top + 1):
        e.run(threads=k)
    time.sleep(0.5)  # dropped pools' threads end once idle
    # at most three pools are kept, the largest being `top` threads each
    assert _os_threads() - before <= 3 * top, (_os_threads(), before, top)
    for bad in [0, -1, top + 1, 10**20, True, "2"]:
        with pytest.raises(ValueError, match=r"threads = .*allowed: an int in 1"):
            e.run(threads=bad)


def test_inputs_that_were_accepted_silently_are_refused():
    with pytest.raises(ValueError, match="dotted key"):
        tsbench.Experiment.from_file(FILE, overrides={'methods=["ns"] #': "x"})
    e = tsbench.Experiment.from_file(FILE, overrides={"methods": ["ns"], "sweeps": [], "variants": []})
    with pytest.raises(ValueError, match="selects no case"):
        e.run(only=[])
    with pytest.raises(ValueError, match="at most 1048576 bytes"):
        tsbench.Experiment.from_toml("# padding\n" * 200_000)
    tsbench.register_law("py_once", lambda x, p: 1.0)
    with pytest.raises(ValueError, match="already registered"):
        tsbench.register_law("py_once", lambda x, p: 0.5)
    tsbench.register_law("py_once", lambda x, p: 0.5, replace=True)
    with pytest.raises(TypeError, match=r"params\['k_h'\] = 'fast': allowed: a finite number"):
        tsbench.register_law("py_typed", lambda x, p: 1.0, params={"k_h": "fast"})


def test_bad_arguments_name_the_argument_and_what_it_allows(tmp_path):
    with pytest.raises(TypeError, match="from_file: path: NoneType: allowed"):
        tsbench.Experiment.from_file(None)
    study = tsbench.Experiment.from_file(FILE, overrides={"methods": ["ns"], "sweeps": [], "variants": []}).run()
    with pytest.raises(TypeError, match="write_reports: directory: NoneType: allowed"):
        study.write_reports(None)
    urdf = (ROOT / "experiments" / "robots" / "planar4r.urdf").read_text()
    with pytest.raises(ValueError, match="looks like URDF text"):
        tsbench.Model(urdf)
    m = tsbench.Model("planar4r")
    with pytest.raises(TypeError, match="q: NoneType: allowed: a sequence of 4 numbers"):
        m.mass_matrix(None)
    with pytest.raises(ValueError, match="u: 2 values: allowed: a sequence of 3 numbers"):
        m.reflected_mass([0.1, 0.2, 0.3, 0.4], [1.0, 0.0], "ee")


def test_a_refined_sweep_of_a_python_law_resolves_its_refinement_points():
    sets = {
        "methods": ["py_ts_hd"],
        "scaling.laws.py_ts_hd": {"k_h": 10.0, "k_hdot": 5.0},
        "sweeps": [{"method": "py_ts_hd", "axes": {"scaling.laws.py_ts_hd.k_h": [1.0, 1000.0]}, "refine": True}],
        "refine": {"max_gap": 0.01, "rounds": 1},
    }
    e = tsbench.Experiment.from_toml(_one_case_text(), overrides=sets)
    rows = e.run(threads=2).metrics()
    assert len(rows) > len(e.cases()), [r["case"] for r in rows]


def test_the_readme_snippet_runs_as_written_from_any_directory(tmp_path, monkeypatch):
    readme = (ROOT / "README.md").read_text()
    snippet = readme.split("## From Python")[1].split("```python\n")[1].split("```")[0]
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(snippet, "README.md", "exec"), namespace)
    table = namespace["study"].to_pandas()
    assert "planar4r_hierarchy/my_law" in table.index
    assert table.loc["planar4r_hierarchy/my_law", "cycle_time"] > 0
    assert (tmp_path / "tsbench-examples" / "experiments" / "lwr_pick_place.toml").exists()


def test_the_cli_calls_are_python_calls(tmp_path):
    c = tsbench.catalogue(tmp_path)
    panda = next(r for r in c["robots"] if r["name"] == "panda")
    assert panda["joints"] == 7 and panda["error"] is None
    assert c["experiments"] == []
    info = tsbench.inspect_model("panda", "panda_hand_tcp")
    assert len(info["joints"]) == 7 and {h["why"] for h in info["held"]} == {"default"}
    assert len(info["report"]["mass_matrix"]) == 7
    with pytest.raises(ValueError, match="--q: expected 7 comma-separated values, got 2"):
        tsbench.inspect_model("panda", "panda_hand_tcp", q=[0.0, 0.0])
    written = tsbench.init(tmp_path / "ex")
    assert any(p.endswith("baxter.urdf") for p in written)
    assert len(tsbench.catalogue(tmp_path / "ex" / "experiments")["experiments"]) >= 10
