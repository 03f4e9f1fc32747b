#!/usr/bin/env bash
# The C2 benchmark: 5000 3D closed-loop drops (examples/WaitCycle3D.mo, seeds 100001..)
# through the FMI master, with 1 job and with 2 jobs, alternated ROUNDS times (default
# 2); prints each wall time, the medians, the speed-up and the parallel efficiency
# T1 / (2 T2). Needs `cargo xtask fmu` and `cargo build --release -p composer` first.
# Timings are noisy on a shared machine: this is a benchmark, not a test.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
composer="$root/target/release/composer"
rounds=${1:-2}
drops=${DROPS:-5000}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
one=() two=()
run() {
    local jobs=$1 out="$tmp/j$1-$2"
    local t0 t1
    t0=$(date +%s.%N)
    "$composer" ensemble "$root/examples/WaitCycle3D.mo" --drops "$drops" --seed 100001 \
        --jobs "$jobs" --out "$out" >/dev/null 2>&1
    t1=$(date +%s.%N)
    awk -v a="$t0" -v b="$t1" 'BEGIN {print b - a}'
}
for r in $(seq "$rounds"); do
    a=$(run 1 "$r"); b=$(run 2 "$r")
    one+=("$a"); two+=("$b")
    printf 'round %d: 1 job %.2f s, 2 jobs %.2f s\n' "$r" "$a" "$b"
    cmp -s "$tmp/j1-$r/drops.csv" "$tmp/j2-$r/drops.csv" || { echo "drops.csv differs between 1 and 2 jobs" >&2; exit 1; }
done
median() { printf '%s\n' "$@" | sort -g | awk '{v[NR]=$1} END {print (NR%2) ? v[(NR+1)/2] : (v[NR/2]+v[NR/2+1])/2}'; }
m1=$(median "${one[@]}"); m2=$(median "${two[@]}")
printf '%d drops: median 1 job %.2f s, 2 jobs %.2f s; speed-up %.2f, parallel efficiency %.0f %%\n' \
    "$drops" "$m1" "$m2" "$(awk -v a="$m1" -v b="$m2" 'BEGIN {print a / b}')" \
    "$(awk -v a="$m1" -v b="$m2" 'BEGIN {print 100 * a / (2 * b)}')"
