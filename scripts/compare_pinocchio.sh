#!/usr/bin/env bash
# Per-function timing against Pinocchio (C++, -O3), interleaved, as ratios tsbench / Pinocchio.
#
# Installs Pinocchio from PyPI (the `pin` wheel carries its headers and libraries) with the Eigen and
# urdfdom headers into a virtual environment, builds scripts/pinocchio_bench/bench.cpp against it, then runs it and
# examples/dynamics_timing.rs alternately, ROUNDS times, on lwr4.urdf and on planar chains of 4–64 DOF (the same
# generated URDF on both sides), and prints the median over rounds of each function's ratio. Ratios, not times:
# the machine's load moves both sides alike within a round.
#
#   scripts/compare_pinocchio.sh [ROUNDS]        (default 5; VENV=… picks the environment, default .venv-pinocchio)
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-5}
venv=${VENV:-.venv-pinocchio}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if [ ! -x "$venv/bin/python" ]; then python3 -m venv "$venv"; fi
"$venv/bin/pip" install --quiet "pin==4.1.0" cmeel-eigen cmeel-urdfdom-headers
prefix=$("$venv/bin/python" -c 'import cmeel, os; print(os.path.join(os.path.dirname(cmeel.__path__[0]), "cmeel.prefix"))')
bench=$venv/pinocchio_bench
if [ ! -x "$bench" ] || [ scripts/pinocchio_bench/bench.cpp -nt "$bench" ]; then
  echo "building the Pinocchio bench (about 1.5 min)…" >&2
  # the definitions Pinocchio's CMake config exports (pinocchio/lib/cmake), header-only templates at -O3
  g++ -O3 -DNDEBUG -std=c++17 \
    -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS \
    -DBOOST_FUSION_INVOKE_MAX_ARITY=12 -DPINOCCHIO_WITH_URDFDOM \
    -I"$prefix/include" -I"$prefix/include/eigen3" -I"$prefix/include/urdfdom_headers" \
    scripts/pinocchio_bench/bench.cpp -o "$bench" \
    -L"$prefix/lib" -lpinocchio_parsers -lpinocchio_default -lurdfdom_model -Wl,-rpath,"$prefix/lib"
fi
cargo build --release --quiet --example dynamics_timing
rust=target/release/examples/dynamics_timing
robots="lwr4 planar:4 planar:8 planar:16 planar:32 planar:64"
for r in $robots; do
  case $r in
    lwr4) urdf=experiments/robots/lwr4.urdf; task=pose ;;
    planar:*) urdf=$work/${r/:/}.urdf; task=planar; "$rust" --write "$r" "$urdf" ;;
  esac
  for k in $(seq "$rounds"); do
    "$rust" "$r" ee "$task" 3 | sed "s/^/$k rust /" >> "$work/$r.txt"
    "$bench" "$urdf" ee "$task" 3 | sed "s/^/$k pin /" >> "$work/$r.txt"
  done
done
echo "# tsbench / Pinocchio 4.1 (C++ -O3), median over $rounds interleaved rounds; $(nproc) cores, $(date -u +%F)"
python3 - "$work" $robots <<'PY'
import sys, statistics, collections
work, robots = sys.argv[1], sys.argv[2:]
funcs = ["crba", "rnea", "jacobian", "jdot_qdot", "cholesky", "set", "terms"]
print("| robot | " + " | ".join(funcs) + " |")
print("|---|" + "---|" * len(funcs))
for r in robots:
    t = collections.defaultdict(dict)
    for line in open(f"{work}/{r}.txt"):
        k, side, name, ns = line.split()
        t[(k, name)][side] = float(ns)
    cells = []
    for f in funcs:
        ratios = [v["rust"] / v["pin"] for (k, name), v in t.items() if name == f]
        pin_ns = statistics.median(v["pin"] for (k, name), v in t.items() if name == f)
        cells.append(f"{statistics.median(ratios):.2f} ({pin_ns / 1000:.2f} µs)")
    print(f"| {r} | " + " | ".join(cells) + " |")
print("\nset = CRBA + RNEA + Jacobian + Cholesky; terms = the TaskTerms::update equivalent (M, factor, C q̇ + g, g, J, "
      "J̇q̇, M⁻¹Jᵀ, Λ); in parentheses Pinocchio's time per call.")
PY
