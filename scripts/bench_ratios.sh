#!/usr/bin/env bash
# After `cargo bench --bench step`: the fixed-name benches, their ratios against the targets of the speed issue,
# the dense-Cholesky crossover (ours vs faer) and the KKT backends (QDLDL vs faer), from criterion's medians in
# target/criterion. These ratios come from one bench run, whose benches run minutes apart: for the two target
# ratios, scripts/bench_target_ratios.sh takes interleaved rounds instead.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 - <<'PY'
import json, os
root = "target/criterion"
def us(name):
    p = os.path.join(root, name, "new", "estimates.json")
    if not os.path.exists(p):
        return float("nan")
    return json.load(open(p))["median"]["point_estimate"] / 1000.0
terms = us("lwr_terms")
print("| bench | median [µs] | ratio | target |")
print("|---|---|---|---|")
for name, target in [("lwr_terms", None), ("lwr_ts_hd_step", 2.5), ("lwr_qp_scaling_step", None),
                     ("r4_hierarchy_step", 8.0), ("planar64_terms", None), ("lwr_oracle_eval_step", 3.0)]:
    t = us(name)
    ratio = f"{t / terms:.1f}× lwr_terms" if name != "lwr_terms" else "1"
    goal = f"≤ {target}× lwr_terms" if target else "–"
    print(f"| `{name}` | {t:.2f} | {ratio} | {goal} |")
print("\n| dense Cholesky of M, n | tsbench [µs] | faer, copied back [µs] | faer / tsbench |")
print("|---|---|---|---|")
for n in [4, 8, 16, 32, 64, 96, 128]:
    a, b = us(f"cholesky/tsbench_{n}"), us(f"cholesky/faer_{n}")
    print(f"| {n} | {a:.3f} | {b:.3f} | {b / a:.2f} |")
print("\n| QP scaling solve | QDLDL [µs] | faer [µs] | faer / QDLDL |")
print("|---|---|---|---|")
for robot in ["lwr", "planar64"]:
    a, b = us(f"qp_scaling_kkt/qdldl_{robot}"), us(f"qp_scaling_kkt/faer_{robot}")
    print(f"| {robot} | {a:.1f} | {b:.1f} | {b / a:.2f} |")
PY
