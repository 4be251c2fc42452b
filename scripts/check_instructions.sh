#!/usr/bin/env bash
# Instruction-count regression check: each workload of examples/instruction_workloads.rs runs under
# `valgrind --tool=callgrind`; its total instruction count (Ir) must not exceed the committed baseline in
# benches/instructions.baseline by more than 10 %. Counts repeat exactly for the same binary and inputs, whatever
# else the machine does. `--update` rewrites the baseline (commit it with the reason).
set -euo pipefail
cd "$(dirname "$0")/.."
baseline=benches/instructions.baseline
cargo build --release --quiet --example instruction_workloads
bin=target/release/examples/instruction_workloads
status=0
declare -A measured
for w in lwr_terms lwr_ts_hd_step r4_hierarchy_step lwr_oracle_eval_step; do
  out=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$w" 2>&1 >/dev/null)
  ir=$(echo "$out" | sed -n 's/.*Collected : \([0-9]*\).*/\1/p' | tail -1)
  if [ -z "$ir" ]; then echo "instructions: no count for $w:"; echo "$out" | tail -5; exit 2; fi
  measured[$w]=$ir
  if [ "${1:-}" != "--update" ]; then
    base=$(awk -v w="$w" '$1 == w {print $2}' "$baseline")
    if [ -z "$base" ]; then echo "instructions: $w missing from $baseline"; exit 2; fi
    pct=$(awk -v a="$ir" -v b="$base" 'BEGIN {printf "%+.1f", 100 * (a / b - 1)}')
    echo "instructions: $w $ir (baseline $base, $pct %)"
    if awk -v a="$ir" -v b="$base" 'BEGIN {exit !(a > 1.10 * b)}'; then
      echo "instructions: $w grew by more than 10 % over the baseline"; status=1
    fi
  fi
done
if [ "${1:-}" = "--update" ]; then
  { echo "# workload instructions (valgrind callgrind Ir; scripts/check_instructions.sh --update)"
    for w in lwr_terms lwr_ts_hd_step r4_hierarchy_step lwr_oracle_eval_step; do echo "$w ${measured[$w]}"; done; } > "$baseline"
  cat "$baseline"
fi
exit $status
