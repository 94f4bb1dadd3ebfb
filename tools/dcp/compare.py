#!/usr/bin/env python3
"""Compares the outputs of evtms's DCP slave run by the DCPLib master (NRT) with
`evtms run --inputs` on the same table: every temperature column (`*_c`) at the reference's
sample times, and the pump energy at the end. Prints one JSON object; exit code 1 when a
limit is exceeded.

    compare.py DCP_CSV REF_TIMESERIES_CSV REF_SUMMARY_JSON [--max-temp-k 0.05] [--max-energy-pct 0.1]
"""
import argparse
import csv
import json
import sys


def read(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        head = next(r)
        rows = [[float(x) for x in row] for row in r if row]
    return head, rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dcp_csv")
    ap.add_argument("ref_csv")
    ap.add_argument("ref_summary")
    ap.add_argument("--max-temp-k", type=float, default=0.05)
    ap.add_argument("--max-energy-pct", type=float, default=0.1)
    a = ap.parse_args()
    dh, drows = read(a.dcp_csv)
    rh, rrows = read(a.ref_csv)
    with open(a.ref_summary) as f:
        ref = json.load(f)
    by_t = {round(row[0], 6): row for row in drows}
    cols = [c for c in rh if c.endswith("_c") and c in dh and c != "ambient_c"]
    worst, worst_col, worst_t, compared = 0.0, "", 0.0, 0
    for row in rrows:
        d = by_t.get(round(row[0], 6))
        if d is None:
            continue
        compared += 1
        for c in cols:
            e = abs(d[dh.index(c)] - row[rh.index(c)])
            if e > worst:
                worst, worst_col, worst_t = e, c, row[0]
    t_end = drows[-1][0]
    e_dcp = drows[-1][dh.index("pump_energy_kj")]
    e_ref = ref["pump_energy_kj"]
    e_pct = abs(e_dcp - e_ref) / abs(e_ref) * 100.0
    ok = compared > 0 and len(cols) > 0 and worst <= a.max_temp_k and e_pct <= a.max_energy_pct
    print(json.dumps({
        "ok": ok,
        "sample_times_compared": compared,
        "temperature_columns": len(cols),
        "max_temp_diff_k": worst,
        "worst_column": worst_col,
        "worst_time_s": worst_t,
        "limit_temp_k": a.max_temp_k,
        "t_end_s": t_end,
        "pump_energy_dcp_kj": e_dcp,
        "pump_energy_ref_kj": e_ref,
        "pump_energy_diff_pct": e_pct,
        "limit_energy_pct": a.max_energy_pct,
    }, indent=1))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
