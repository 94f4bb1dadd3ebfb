"""The paper's Table 3 from Python: the five layouts over WLTC and ARTEMIS at 45 °C ambient,
as a DataFrame, and a plot of pump power and warmest motor over WLTC.

    pip install ./crates/evtms-py pandas matplotlib
    python examples/python/table3.py [--out DIR]

Without matplotlib the plot is skipped with a message.
"""

import argparse
from pathlib import Path

import evtms

LAYOUTS = ["A1", "A2", "B1", "B2", "B3"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("."), help="folder for table3_python.png (default: here)")
    a = ap.parse_args()

    # 1. every layout over both cycles, in parallel in Rust: the summary of each run and Table 3
    c = evtms.compare(layouts=LAYOUTS, cycles=["wltc", "artemis"], ambient_c=45.0)
    table = c.table()
    cols = ["layout", "cycle", "feasible", "pump_power_mean_w", "paper_pump_power_w", "motor_temp_max_c",
            "inverter_temp_max_c"]
    print(table[[k for k in cols if k in table.columns]].to_string(index=False))
    print()
    print(c.recommendation["text"])

    # 2. the time series of each layout over WLTC, as DataFrames
    series = {
        name: evtms.run(layout=name, cycle="wltc", columns=["time_s", "pump_power_w", "motor_body_max_c"])
        .timeseries.to_pandas()
        for name in LAYOUTS
    }

    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot (pip install matplotlib)")
        return
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    for name, df in series.items():
        ax1.plot(df["time_s"], df["pump_power_w"], label=name)
        ax2.plot(df["time_s"], df["motor_body_max_c"], label=name)
    ax1.set_ylabel("pump power (W)")
    ax2.set_ylabel("warmest motor (°C)")
    ax2.set_xlabel("time (s)")
    ax1.legend(ncol=5)
    ax1.set_title("evtms: the five layouts over WLTC at 45 °C")
    a.out.mkdir(parents=True, exist_ok=True)
    path = a.out / "table3_python.png"
    fig.savefig(path, dpi=120, bbox_inches="tight")
    print(f"plot: {path}")


if __name__ == "__main__":
    main()
