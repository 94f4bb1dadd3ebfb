#!/usr/bin/env bash
# CI check of the Slurm scale-out: a single-node Slurm on 127.0.0.1 (tools/slurm_local.sh),
# a real 4-task job array of an 8-run sweep (B3 over the first 200 s of WLTC), the merge job
# after it, and the merged table compared byte for byte with the unsharded sweep.
# Usage: tools/sweep_slurm_check.sh [path/to/evtms]   (default: target/release/evtms)
set -euo pipefail
cd "$(dirname "$0")/.."
evtms=$(realpath "${1:-${CARGO_TARGET_DIR:-target}/release/evtms}")
work=$(mktemp -d /tmp/evtms-slurm-check.XXXXXX)
chmod 755 "$work" # munged runs as user munge and keeps its socket and log below
cleanup() { bash tools/slurm_local.sh stop "$work/slurm" || true; }
trap cleanup EXIT

head -n 202 resources/cycles/wltc_class3b.csv > "$work/wltc200.csv"
cat > "$work/plan.toml" <<PLAN
[base]
layout = "B3"
cycle = "wltc200.csv"
[[vary]]
key = "components.pump.ecp65.max_power_w"
values = [40.0, 65.0]
[[vary]]
key = "layout.h_f_supply.diameter_mm"
values = [25.0, 32.0]
[[vary]]
key = "conditions.ambient_c"
values = [35.0, 45.0]
PLAN

conf=$(bash tools/slurm_local.sh start "$work/slurm")
eval "$conf"
"$evtms" sweep slurm "$work/plan.toml" --out "$work/cluster" --tasks 4 --time 00:05:00
bash "$work/cluster/submit.sh"
for _ in $(seq 600); do
    [ -z "$(squeue -h 2>/dev/null)" ] && break
    sleep 0.2
done
if [ -n "$(squeue -h)" ]; then
    echo "sweep_slurm_check: jobs still queued after 120 s" >&2
    squeue >&2
    exit 1
fi
[ -f "$work/cluster/merged/results.parquet" ] || {
    echo "sweep_slurm_check: the merge job left no table" >&2
    tail -n 20 "$work"/cluster/logs/* >&2 || true
    exit 1
}
"$evtms" sweep "$work/plan.toml" --out "$work/whole"
cmp "$work/whole/results.csv" "$work/cluster/merged/results.csv"
cmp "$work/whole/results.parquet" "$work/cluster/merged/results.parquet"
rows=$(($(wc -l < "$work/whole/results.csv") - 1))
[ "$rows" = 8 ] || { echo "sweep_slurm_check: $rows rows, expected 8" >&2; exit 1; }
echo "sweep on Slurm: 4 array tasks + merge = the unsharded table (8 runs, CSV and Parquet identical)"
