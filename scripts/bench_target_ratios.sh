#!/usr/bin/env bash
# The step ratios with a target (r4_hierarchy_step / lwr_terms ≤ 8, lwr_oracle_eval_step / lwr_terms ≤ 3) and
# lwr_ts_hd_step / lwr_terms (its 2.5 target is retired) from interleaved rounds: each round runs the benches alone, one after the other, and takes their
# ratios; the script prints every round and the median over rounds. A single `cargo bench --bench step` measures
# the benches minutes apart, so a drift of the machine's speed within the run moves one side and not the other.
#
#   scripts/bench_target_ratios.sh [ROUNDS]        (default 3)
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-3}
if ! [[ $rounds =~ ^[1-9][0-9]*$ ]]; then
  echo "ROUNDS = '$rounds': allowed: a whole number ≥ 1" >&2
  exit 2
fi
benches="lwr_terms lwr_ts_hd_step r4_hierarchy_step lwr_oracle_eval_step"
log=$(mktemp)
out=$(mktemp)
trap 'rm -f "$log" "$out"' EXIT
for k in $(seq "$rounds"); do
  for b in $benches; do
    # criterion's progress goes to stderr; show it only if the bench fails
    if ! cargo bench --bench step --quiet -- "^${b}\$" > "$out" 2>&1; then
      cat "$out" >&2
      exit 1
    fi
    python3 -c "
import json
print('$k $b', json.load(open('target/criterion/$b/new/estimates.json'))['median']['point_estimate'] / 1000.0)
" >> "$log"
  done
done
python3 - "$log" <<'PY'
import statistics, sys
rounds = {}
for line in open(sys.argv[1]):
    k, name, us = line.split()
    rounds.setdefault(k, {})[name] = float(us)
print("| round | lwr_terms [µs] | lwr_ts_hd_step [µs] | ratio | r4_hierarchy_step [µs] | ratio (≤ 8) "
      "| lwr_oracle_eval_step [µs] | ratio (≤ 3) |")
print("|---|---|---|---|---|---|---|---|")
ts, r4, oracle = [], [], []
for k, r in rounds.items():
    ts.append(r["lwr_ts_hd_step"] / r["lwr_terms"])
    r4.append(r["r4_hierarchy_step"] / r["lwr_terms"])
    oracle.append(r["lwr_oracle_eval_step"] / r["lwr_terms"])
    print(f"| {k} | {r['lwr_terms']:.2f} | {r['lwr_ts_hd_step']:.2f} | {ts[-1]:.2f} | "
          f"{r['r4_hierarchy_step']:.2f} | {r4[-1]:.2f} | {r['lwr_oracle_eval_step']:.2f} | {oracle[-1]:.2f} |")
print(f"| median | | | {statistics.median(ts):.2f} | | {statistics.median(r4):.2f} | | "
      f"{statistics.median(oracle):.2f} |")
PY
