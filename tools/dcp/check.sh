#!/usr/bin/env bash
# `evtms dcp serve` against DCPLib, the reference implementation of DCP 1.0 (issue 13).
#
# Builds DCPLib from ../shared/peers/dcplib (beside the repository) and our own master on its
# master API (tools/dcp/master) in a temporary folder, writes slave.dcpx with `evtms dcp
# describe` and reads it with DCPLib's slave-description reader (schema-validated), runs the
# slave NRT over 600 s of WLTC-derived inputs (heat powers, speed, ambient from `evtms run
# --out`'s tms_inputs.csv) and compares its outputs with `evtms run --inputs` on the same table
# (every temperature within 0.05 K, pump energy within 0.1 %), then runs it SRT for 10 s at
# 1 ms and reports step timing, missed steps and lost PDUs (reported, not judged: timing is
# the host's).
#
#   bash tools/dcp/check.sh
# Environment:
#   CARGO_TARGET_DIR  cargo's target directory (default: target)
#   DCPLIB_DIR        DCPLib's sources (default: <repository>/../shared/peers/dcplib)
#   DCP_REQUIRED=1    fail (instead of skipping) when DCPLib or its build tools are missing
# Writes CARGO_TARGET_DIR/dcp-check/ (slave.dcpx, runs, dcp_check.json).
set -euo pipefail
root="$(git -C "$(dirname "$0")" rev-parse --show-toplevel 2>/dev/null || (cd "$(dirname "$0")/../.." && pwd))"
cd "$root"
target="${CARGO_TARGET_DIR:-target}"
case "$target" in /*) ;; *) target="$root/$target" ;; esac
dcplib="${DCPLIB_DIR:-$root/../shared/peers/dcplib}"

skip() {
    echo "dcp_check: $1" >&2
    if [ "${DCP_REQUIRED:-0}" = 1 ]; then exit 1; fi
    echo "dcp_check: skipped (set DCP_REQUIRED=1 to make this an error)" >&2
    exit 0
}
[ -f "$dcplib/CMakeLists.txt" ] || skip "DCPLib not found at $dcplib (expected the peers folder beside the repository: ../shared/peers/dcplib)"
for tool in cmake g++ python3; do
    command -v "$tool" >/dev/null 2>&1 || skip "$tool not found (Debian: apt-get install cmake g++ libasio-dev libxerces-c-dev libzip-dev)"
done
for h in /usr/include/asio.hpp /usr/include/xercesc/util/PlatformUtils.hpp /usr/include/zip.h; do
    [ -f "$h" ] || skip "$h not found (Debian: apt-get install libasio-dev libxerces-c-dev libzip-dev)"
done

work="$target/dcp-check"
rm -rf "$work"
mkdir -p "$work"
tmp="$(mktemp -d)"
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    rm -rf "$tmp"
}
trap cleanup EXIT

echo "== dcp_check: cargo build --release -p evtms-cli"
cargo build --release --quiet -p evtms-cli
evtms="$target/release/evtms"

t0=$(date +%s)
echo "== dcp_check: DCPLib from $dcplib (in $tmp)"
# DCPLib is header-only: configuring and installing it is enough (building its target `all`
# would compile DCPLib's own test program, not needed here); our master compiles its code
cmake -S "$dcplib" -B "$tmp/dcplib-build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$tmp/dcplib" >"$tmp/dcplib.log" 2>&1 \
    && cmake --install "$tmp/dcplib-build" >>"$tmp/dcplib.log" 2>&1 \
    || { tail -20 "$tmp/dcplib.log" >&2; echo "dcp_check: DCPLib did not build (log above)" >&2; exit 1; }
echo "== dcp_check: our master on DCPLib's master API (tools/dcp/master)"
cmake -S tools/dcp/master -B "$tmp/master-build" -DCMAKE_PREFIX_PATH="$tmp/dcplib" -DDCPLIB_SOURCE_DIR="$dcplib" >"$tmp/master.log" 2>&1 \
    && cmake --build "$tmp/master-build" -j2 >>"$tmp/master.log" 2>&1 \
    || { tail -20 "$tmp/master.log" >&2; echo "dcp_check: the master did not build (log above)" >&2; exit 1; }
master="$tmp/master-build/evtms_dcp_master"
echo "   DCPLib and the master ready in $(( $(date +%s) - t0 )) s"

free_port() { python3 -c 'import socket; s=socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
sport=$(free_port)
mport=$(free_port)
slave=(--layout B3 --bind "127.0.0.1:$sport")

echo "== dcp_check: slave description, read by DCPLib's reader"
"$evtms" dcp describe "${slave[@]}" -o "$work/slave.dcpx"
"$master" --mode check --dcpx "$work/slave.dcpx" | tee "$work/describe_check.json"

echo "== dcp_check: WLTC-derived inputs and the reference run (evtms run --inputs)"
"$evtms" run --layout B3 --cycle wltc --out "$work/wltc" >/dev/null
awk -F, 'NR == 1 || $1 <= 600' "$work/wltc/tms_inputs.csv" >"$work/inputs_600s.csv"
# the reference at a tight tolerance: at the default 1e-4 the fast air nodes wobble by tenths of a
# kelvin between samples (tools/fmu_check.py), while the slave's fixed 1 ms steps are smooth
"$evtms" run --layout B3 --inputs "$work/inputs_600s.csv" --rtol 1e-6 --out "$work/reference" >/dev/null

# starts the slave for one session; its summary goes to $1
start_slave() {
    "$evtms" dcp serve "${slave[@]}" --once --json >"$1" 2>"$1.log" &
    pids+=($!)
    slave_pid=$!
    for _ in $(seq 100); do
        grep -q "bound to" "$1.log" 2>/dev/null && return 0
        sleep 0.05
    done
    cat "$1.log" >&2
    echo "dcp_check: the slave did not start" >&2
    exit 1
}
wait_slave() {
    for _ in $(seq 100); do
        kill -0 "$slave_pid" 2>/dev/null || { wait "$slave_pid"; return $?; }
        sleep 0.05
    done
    echo "dcp_check: the slave did not end after the master deregistered" >&2
    exit 1
}

t1=$(date +%s)
echo "== dcp_check: NRT, 600 s in communication steps of 0.1 s (STC_do_step)"
start_slave "$work/nrt_slave.json"
"$master" --mode nrt --dcpx "$work/slave.dcpx" --inputs "$work/inputs_600s.csv" --out "$work/nrt_outputs.csv" \
    --master-port "$mport" --duration-s 600 --comm-step-s 0.1 --timeout-s 300 | tee "$work/nrt_master.json"
wait_slave
python3 tools/dcp/compare.py "$work/nrt_outputs.csv" "$work/reference/timeseries.csv" "$work/reference/summary.json" \
    --max-temp-k 0.05 --max-energy-pct 0.1 | tee "$work/nrt_compare.json" || nrt_failed=1

echo "   NRT run and comparison in $(( $(date +%s) - t1 )) s"
echo "== dcp_check: SRT, 10 s at 1 ms (the slave paces itself from the start time)"
start_slave "$work/srt_slave.json"
"$master" --mode srt --dcpx "$work/slave.dcpx" --inputs "$work/inputs_600s.csv" \
    --master-port "$mport" --duration-s 10 --res-ms 1 --timeout-s 60 | tee "$work/srt_master.json"
wait_slave

python3 - "$work" <<'PY'
import json, sys, pathlib
w = pathlib.Path(sys.argv[1])
j = lambda n: json.loads((w / n).read_text())
nrt, cmp_, srt_s, srt_m = j("nrt_slave.json"), j("nrt_compare.json"), j("srt_slave.json"), j("srt_master.json")
s = srt_s["srt"] or {}
out = {
    "description": j("describe_check.json"),
    "nrt": {"master": j("nrt_master.json"), "comparison": cmp_, "slave_protocol": nrt["protocol"],
            "do_step_compute_us": nrt["do_step_compute"]},
    "srt": {"master": srt_m, "slave": s, "slave_protocol": srt_s["protocol"], "safe_state_entries": srt_s["safe_state_entries"]},
}
(w / "dcp_check.json").write_text(json.dumps(out, indent=1))
p = srt_s["protocol"]
print(f"dcp_check: NRT 600 s vs evtms run --inputs: max |dT| {cmp_['max_temp_diff_k']:.4f} K ({cmp_['worst_column']} at "
      f"t = {cmp_['worst_time_s']:g} s), pump energy {cmp_['pump_energy_diff_pct']:.5f} %: {'ok' if cmp_['ok'] else 'FAILED'}")
print(f"dcp_check: SRT {s.get('steps', 0)} steps of {1e3 * s.get('period_s', 0):g} ms in {s.get('wall_s', 0):.3f} s: "
      f"missed {s.get('missed_steps', 0)}, lateness p50 {s['lateness']['p50_us']:.1f} µs p99 {s['lateness']['p99_us']:.1f} µs "
      f"max {s['lateness']['max_us']:.0f} µs, compute p50 {s['compute']['p50_us']:.1f} µs p99 {s['compute']['p99_us']:.1f} µs "
      f"max {s['compute']['max_us']:.0f} µs; input PDUs lost {p['data_lost']} (out of order {p['data_out_of_order']}), "
      f"output PDUs lost {srt_s['data_sent'] - srt_m['data_received']} of {srt_s['data_sent']}")
out["srt"]["output_pdus_lost"] = srt_s["data_sent"] - srt_m["data_received"]
(w / "dcp_check.json").write_text(json.dumps(out, indent=1))
ok = cmp_["ok"] and srt_m["ok"] and s.get("steps", 0) > 0 and j("nrt_master.json")["ok"]
sys.exit(0 if ok else 1)
PY
[ -z "${nrt_failed:-}" ] || { echo "dcp_check: the NRT run differs from evtms run --inputs beyond the limits" >&2; exit 1; }
echo "dcp_check: results in $work ($(( $(date +%s) - t0 )) s after the cargo build)"
