"""Timings of the Python package against Rust (a benchmark, not a test).

    python crates/evtms-py/bench/bench_python.py [--repeat N]

1. `evtms.run("B3", "wltc")` from Python, against the same run timed inside Rust (the
   summary's `wall_time_s`, measured around `run_scenario`) and against
   `cargo bench -p evtms-study --bench coupled -- run_B3_wltc`.
2. `Model.run_steps` over 600 000 steps of 1 ms (B3, part tms, the inputs set before every
   step, three outputs recorded), against
   `cargo bench -p evtms-py --bench run_steps` (the same loop and table in Rust).
"""

import argparse
import statistics
import time

import numpy as np

import evtms

ROWS = 600_000


def table(m):
    """The table of benches/run_steps.rs: every heat input 500 + 400 sin(2π t / 60 s) W, the
    speed 60 + 30 sin(2π t / 120 s) km/h."""
    t = np.arange(ROWS) * 1e-3
    cols = {n: 500.0 + 400.0 * np.sin(2 * np.pi * t / 60.0) for n in m.input_names if n.endswith("_heat_w")}
    cols["speed_kmh"] = 60.0 + 30.0 * np.sin(2 * np.pi * t / 120.0)
    return cols


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=10, help="repetitions of the run (default 10)")
    ap.add_argument("--steps-repeat", type=int, default=3, help="repetitions of run_steps (default 3)")
    a = ap.parse_args()

    # the criterion bench runs with a NullSink: columns=[] is the same run; the default keeps
    # the whole time series (about 100 columns at 1 Hz)
    for label, cols in (("summary only (columns=[])", []), ("with the time series", None)):
        evtms.run("B3", "wltc", columns=cols)  # warm-up
        py, rust = [], []
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            r = evtms.run("B3", "wltc", columns=cols)
            py.append(time.perf_counter() - t0)
            rust.append(r.summary["wall_time_s"])
        mp, mr = statistics.median(py), statistics.median(rust)
        print(f"run B3 wltc, {label}: Python {mp * 1e3:.2f} ms median (min {min(py) * 1e3:.2f}); "
              f"run_scenario's own wall_time_s inside it {mr * 1e3:.2f} ms median (min {min(rust) * 1e3:.2f}); "
              "compare with `cargo bench -p evtms-study --bench coupled -- run_B3_wltc`")

    steps = []
    for _ in range(a.steps_repeat):
        m = evtms.Model("B3", "tms", step_ms=1)
        cols = table(m)
        t0 = time.perf_counter()
        ts = m.run_steps(cols, outputs=["time_s", "pump_power_w", "motor_body_max_c"])
        steps.append(time.perf_counter() - t0)
        assert len(ts) == ROWS
    if not steps:
        return
    print(f"run_steps B3 tms {ROWS} steps of 1 ms: {statistics.median(steps):.3f} s median "
          f"(min {min(steps):.3f} s), {min(steps) / ROWS * 1e6:.2f} µs a step; "
          "compare with `cargo bench -p evtms-py --bench run_steps`")


if __name__ == "__main__":
    main()
