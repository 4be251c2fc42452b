"""The cost of a law written in Python: one lwr_pick_place case with TS_Hd in Python against the same case with
the built-in law, interleaved rounds, median ratio (a benchmark, not a test: `python python/benches/law_overhead.py`)."""
import math
import pathlib
import statistics
import sys
import time

import tsbench

ROOT = pathlib.Path(__file__).resolve().parents[2]


@tsbench.register_law("py_ts_hd")
def py_ts_hd(x, p):
    e_h = max(x["h"] - x["h_d"], 0.0) if math.isfinite(x["h_d"]) else 0.0
    return 1.0 - (x["k_h"] * e_h + x["k_hdot"] * x["e_hdot"])


def case(method: str) -> "tsbench.Experiment":
    sets = {"methods": [method], "sweeps": [], "variants": [],
            "scaling.laws.py_ts_hd": {"k_h": 2.0, "k_hdot": 0.5}}
    return tsbench.Experiment.from_file(ROOT / "experiments" / "lwr_pick_place.toml", overrides=sets)


rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 5
builtin, python = case("ts_hd"), case("py_ts_hd")
ratios = []
for _ in range(rounds):
    t0 = time.perf_counter()
    builtin.run(threads=1)
    t1 = time.perf_counter()
    python.run(threads=1)
    t2 = time.perf_counter()
    ratios.append((t2 - t1) / (t1 - t0))
    print(f"built-in {t1 - t0:.3f} s, Python law {t2 - t1:.3f} s, ratio {ratios[-1]:.3f}")
print(f"median ratio over {rounds} interleaved rounds: {statistics.median(ratios):.3f} (target <= 1.3)")
