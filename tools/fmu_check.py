#!/usr/bin/env python3
"""Independent-importer check of the evtms FMUs with FMPy.

Usage: tools/fmu_check.py EVTMS_BINARY WORKDIR [--layout B3] [--cycle artemis] [--fmi 2,3]
(normally through tools/fmu_check.sh, which makes the venv with FMPy and builds evtms).

The evtms binary produces everything: the coupled run over the cycle (its tms_inputs.csv is the
input table of the tms FMU), the TMS-only run on that table (the reference of the tms FMU) and
the FMUs (parts tms and full, FMI 2.0 and 3.0). FMPy then checks:

 (a) fmpy.validation.validate_fmu finds no problem; the interface has the documented names
 (c) the tms FMU, simulated by fmpy.simulate_fmu on the input table, matches `evtms run
     --inputs` on the same table: every `*_c` output within 0.2 K, pump energy within 1 %
 (d) two instances in one process (FMPy's low-level FMU2Slave / FMU3Slave), stepped
     interleaved: instance 1 equals the single-instance run of (c) to 1e-9, instance 2 (ambient
     +5 K) is warmer, so instances share no state
 (e) the full FMU driven by the cycle's speed set point against `evtms run --cycle`: 0.2 K, 1 %
 (f) getReal/getFloat64 with an unknown value reference and doStep before initialisation fail

Both reference runs use `--rtol 1e-6` (--ref-rtol): at evtms's default 1e-4 the fast radiator
air node wobbles by up to ~0.8 K from one 0.1 s sample to the next, while the FMU (fixed 1 ms
steps) is smooth; the states agree either way.

Prints a table of the measured numbers and writes WORKDIR/fmu_check.json. Exit status 1 with a
one-line reason when a check fails.

How FMPy drives a co-simulation FMU (fmpy 0.3.32, simulation.simulateCS): the communication
step is `output_interval`; at each communication point the inputs are interpolated linearly in
the table (held at the first/last row outside it) and set once, held over the step; inputs
absent from the table are not set at all (FMPy prints a warning), so they keep their start
values: the `pump_cmd_*` overrides stay at -1 (flow control).
"""
import argparse
import faulthandler
import json
import math
import shutil
import subprocess
import sys
import time
import traceback
import zipfile
from pathlib import Path

import numpy as np

import fmpy
from fmpy import extract, read_model_description, simulate_fmu, supported_platforms
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.simulation import Input
from fmpy.validation import validate_fmu

REPO = Path(__file__).resolve().parents[1]
CYCLES = REPO / "resources" / "cycles"
# built-in cycles of evtms-io (crates/evtms-io/src/cycles.rs); "artemis" = urban, then rural
CYCLE_FILES = {
    "wltc": ["wltc_class3b.csv"],
    "artemis": ["artemis_urban.csv", "artemis_rural.csv"],
    "artemis-urban": ["artemis_urban.csv"],
    "artemis-rural": ["artemis_rural.csv"],
    "artemis-motorway130": ["artemis_motorway130.csv"],
    "artemis-motorway150": ["artemis_motorway150.csv"],
}

TMS_TEMP_LIMIT_K = 0.2
TMS_ENERGY_LIMIT = 0.01
FULL_TEMP_LIMIT_K = 0.2
FULL_ENERGY_LIMIT = 0.01
TWIN_EQUAL_LIMIT = 1e-9
TWIN_AMBIENT_OFFSET_K = 5.0
TWIN_WARMER_MIN_K = 0.1

T_START = time.monotonic()


def log(msg):
    print(f"[{time.monotonic() - T_START:6.1f} s] {msg}", flush=True)


class CheckFailed(Exception):
    """A step failed; the message is the one-line reason."""


# ---------------------------------------------------------------------------------------------
# results


class Results:
    def __init__(self, path):
        self.path = path
        self.checks = []
        self.data = {"fmpy_version": fmpy.__version__, "python": sys.version.split()[0]}

    def add(self, cid, name, fmi, measured, limit, passed, reason=None, **numbers):
        c = {
            "id": cid,
            "name": name,
            "fmi": fmi,
            "measured": measured,
            "limit": limit,
            "passed": bool(passed),
        }
        if not passed:
            c["reason"] = reason or f"{name}: {measured} (limit {limit})"
        if numbers:
            c["numbers"] = numbers
        self.checks.append(c)
        log(f"{'PASS' if passed else 'FAIL'} ({cid}) {name} [FMI {fmi}]: {measured}"
            + ("" if passed else f"  <- {c['reason']}"))
        self.write()
        return passed

    def fail(self, cid, name, fmi, reason):
        return self.add(cid, name, fmi, "error", "-", False, reason=reason)

    def write(self):
        out = dict(self.data)
        out["checks"] = self.checks
        out["passed"] = sum(c["passed"] for c in self.checks)
        out["failed"] = sum(not c["passed"] for c in self.checks)
        tmp = self.path.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(out, indent=2, default=_json_default) + "\n")
        tmp.replace(self.path)

    def table(self):
        rows = [("check", "FMI", "measured", "limit", "result")]
        for c in self.checks:
            rows.append((f"({c['id']}) {c['name']}", str(c["fmi"]), str(c["measured"]), str(c["limit"]),
                         "pass" if c["passed"] else "FAIL"))
        w = [min(max(len(r[i]) for r in rows), 60) for i in range(5)]
        lines = []
        for k, r in enumerate(rows):
            lines.append("  ".join(s.ljust(w[i]) if i < 4 else s for i, s in enumerate(r)))
            if k == 0:
                lines.append("  ".join("-" * x for x in w))
        return "\n".join(lines)


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    return str(o)


def fnum(x, unit="", digits=4):
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    return f"{x:.{digits}g}{(' ' + unit) if unit else ''}"


# ---------------------------------------------------------------------------------------------
# files


def run_cmd(cmd, what):
    log(f"{what}: {' '.join(str(c) for c in cmd)}")
    t0 = time.monotonic()
    p = subprocess.run([str(c) for c in cmd], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.stdout.write(p.stdout[-4000:])
        sys.stderr.write(p.stderr[-4000:])
        last = next((ln.strip() for ln in reversed(p.stderr.splitlines()) if ln.strip()), "")
        raise CheckFailed(f"{what}: evtms exited with status {p.returncode}: {last}")
    return time.monotonic() - t0


def read_table(path):
    """A CSV with a header: (column names, 2-D float array; non-numbers are NaN)."""
    path = Path(path)
    if not path.is_file():
        raise CheckFailed(f"{path} was not written")
    with open(path) as f:
        header = [h.strip() for h in f.readline().strip().split(",")]
    data = np.genfromtxt(path, delimiter=",", skip_header=1, dtype=np.float64)
    if data.ndim == 1:
        data = data.reshape(1, -1)
    if data.shape[1] != len(header):
        raise CheckFailed(f"{path}: {data.shape[1]} columns in the rows, {len(header)} in the header")
    if not header or header[0] != "time_s":
        raise CheckFailed(f"{path}: the first column is `{header[0] if header else ''}`, expected time_s")
    if not np.all(np.diff(data[:, 0]) > 0):
        raise CheckFailed(f"{path}: time_s is not strictly increasing")
    return header, data


def read_summary(path):
    path = Path(path)
    if not path.is_file():
        raise CheckFailed(f"{path} was not written")
    s = json.loads(path.read_text())
    if "pump_energy_kj" not in s:
        raise CheckFailed(f"{path} has no pump_energy_kj")
    return s


def structured(header, data):
    """FMPy's input format: a structured array whose first field is `time`."""
    dtype = [("time", np.float64)] + [(h, np.float64) for h in header[1:]]
    sig = np.zeros(data.shape[0], dtype=dtype)
    sig["time"] = data[:, 0]
    for j, h in enumerate(header[1:], start=1):
        sig[h] = data[:, j]
    return sig


def read_cycle_csv(path):
    rows = []
    with open(path) as f:
        header = None
        for line in f:
            s = line.strip()
            if not s or s.startswith("#"):
                continue
            if header is None:
                header = [h.strip() for h in s.split(",")]
                continue
            rows.append([float(x) for x in s.split(",")])
    it, iv = header.index("time_s"), header.index("speed_kmh")
    a = np.array(rows)
    return a[:, it], a[:, iv]


def cycle_setpoint(name):
    """(time_s, speed_kmh) of a built-in cycle, concatenated as evtms-core's DriveCycle::then:
    the next trace is shifted to start at the end of the previous one and its first point
    (t = 0, standstill) is dropped."""
    if name not in CYCLE_FILES:
        raise CheckFailed(f"cycle {name}: not one of {', '.join(CYCLE_FILES)}")
    t, v = read_cycle_csv(CYCLES / CYCLE_FILES[name][0])
    for f in CYCLE_FILES[name][1:]:
        t2, v2 = read_cycle_csv(CYCLES / f)
        shift = t[-1] - t2[0]
        t = np.concatenate([t, t2[1:] + shift])
        v = np.concatenate([v, v2[1:]])
    return t, v


# ---------------------------------------------------------------------------------------------
# FMU helpers


def variables(md, causality):
    return [v for v in md.modelVariables if v.causality == causality and v.alias is None]


def fmi_major(md):
    return int(md.fmiVersion.split(".")[0])


def tolerance_of(md):
    de = md.defaultExperiment
    return float(de.tolerance) if de is not None and de.tolerance is not None else None


def new_slave(md, unzipdir, name):
    cls = FMU2Slave if fmi_major(md) == 2 else FMU3Slave
    return cls(guid=md.guid, unzipDirectory=str(unzipdir), modelIdentifier=md.coSimulation.modelIdentifier,
               instanceName=name)


def initialize(fmu, md, t0, t1, inp=None):
    """The initialisation sequence of fmpy.simulation.simulateCS (no start values)."""
    tol = tolerance_of(md)
    if fmi_major(md) == 2:
        fmu.setupExperiment(tolerance=tol, startTime=t0, stopTime=t1)
        fmu.enterInitializationMode()
        if inp is not None:
            inp.apply(t0)
        fmu.exitInitializationMode()
    else:
        fmu.enterInitializationMode(tolerance=tol, startTime=t0, stopTime=t1)
        if inp is not None:
            inp.apply(t0)
        fmu.exitInitializationMode()


def get_reals(fmu, md, vrs):
    return fmu.getReal(vrs) if fmi_major(md) == 2 else fmu.getFloat64(vrs)


def free(fmu):
    if fmu is None:
        return
    try:
        if fmu.component:
            fmu.freeInstance()
        else:
            fmu.freeLibrary()
    except Exception as e:  # noqa: BLE001 - the check has its verdict already
        log(f"note: freeing {fmu.instanceName} failed: {e}")


def simulate(path, t0, t1, dt, signals, outputs, **kw):
    return simulate_fmu(str(path), start_time=t0, stop_time=t1, output_interval=dt, input=signals,
                        output=outputs, remote_platform=None, **kw)


def grid_stop(t0, t1, dt):
    """The last communication point not after t1 on the grid t0 + k dt."""
    return t0 + math.floor((t1 - t0) / dt + 1e-9) * dt


def compare(res, ref_header, ref_data, names):
    """Largest |FMU - reference| per column at the reference times inside the FMU's time range."""
    t_fmu = np.asarray(res["time"], dtype=np.float64)
    t_ref = ref_data[:, 0]
    mask = (t_ref >= t_fmu[0] - 1e-9) & (t_ref <= t_fmu[-1] + 1e-9)
    if mask.sum() < 2:
        raise CheckFailed("the FMU result and the reference share no time range")
    per_col = {}
    worst = (-1.0, None, None)
    for n in names:
        y_fmu = np.interp(t_ref[mask], t_fmu, np.asarray(res[n], dtype=np.float64))
        d = np.abs(y_fmu - ref_data[mask, ref_header.index(n)])
        if not np.all(np.isfinite(d)):
            per_col[n] = math.inf
            k = int(np.argmax(~np.isfinite(d)))
        else:
            k = int(np.argmax(d))
            per_col[n] = float(d[k])
        if per_col[n] > worst[0]:
            worst = (per_col[n], n, float(t_ref[mask][k]))
    return worst, per_col, int(mask.sum())


# ---------------------------------------------------------------------------------------------
# the checks


def check_validate(R, tag, path, fmi, expect):
    """(a): validate_fmu, platform directories, and the documented interface."""
    problems = validate_fmu(str(path))
    for p in problems:
        log(f"  validate_fmu {path.name}: {p}")
    R.add("a", f"validate_fmu {tag}", fmi, f"{len(problems)} problems", "0", not problems,
          reason=f"validate_fmu {path.name}: {problems[0] if problems else ''}"
          + (f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""), problems=problems)
    md = read_model_description(str(path), validate=False)
    plats = supported_platforms(str(path))
    plat_dir = fmpy.platform if fmi == 2 else fmpy.platform_tuple
    R.data.setdefault("fmus", {})[path.name] = {
        "fmiVersion": md.fmiVersion,
        "modelIdentifier": md.coSimulation.modelIdentifier if md.coSimulation else None,
        "guid": md.guid,
        "platforms": plats,
        "inputs": [v.name for v in variables(md, "input")],
        "outputs": [v.name for v in variables(md, "output")],
        "parameters": {v.name: [v.variability, v.start] for v in variables(md, "parameter")},
    }
    issues = []
    if md.fmiVersion.split(".")[0] != str(fmi):
        issues.append(f"fmiVersion is {md.fmiVersion}")
    if md.coSimulation is None:
        issues.append("no CoSimulation interface")
    if md.coSimulation is not None:
        # the file FMPy loads: binaries/<platform>/<modelIdentifier><ext>, where the platform
        # directory is FMI 2.0's `linux64` and FMI 3.0's `x86_64-linux` (no fallback either way)
        lib = f"binaries/{plat_dir}/{md.coSimulation.modelIdentifier}{fmpy.sharedLibraryExtension}"
        with zipfile.ZipFile(path) as zf:
            if lib not in zf.namelist():
                issues.append(f"no {lib} in the archive")
    ins = {v.name: v for v in variables(md, "input")}
    outs = {v.name: v for v in variables(md, "output")}
    pars = {v.name: v for v in variables(md, "parameter")}
    for n in expect.get("inputs", []):
        if n not in ins:
            issues.append(f"input {n} missing")
    for n in expect.get("outputs", []):
        if n not in outs:
            issues.append(f"output {n} missing")
    for n, var in expect.get("parameters", {}).items():
        if n not in pars:
            issues.append(f"parameter {n} missing")
        elif pars[n].variability != var:
            issues.append(f"parameter {n} is {pars[n].variability}, expected {var}")
    for prefix in expect.get("input_prefixes", []):
        extra = [v for n, v in ins.items() if n.startswith(prefix)]
        for v in extra:
            if v.start is None or float(v.start) != -1.0:
                issues.append(f"input {v.name} has start {v.start}, expected -1")
    if not any(n.endswith("_c") for n in outs):
        issues.append("no temperature output (*_c)")
    R.add("a", f"interface {tag}", fmi,
          f"{len(ins)} in, {len(outs)} out, {len(pars)} par, {plat_dir}", "documented names",
          not issues, reason=f"interface of {path.name}: {'; '.join(issues)}", issues=issues)
    return md


def check_tms(R, path, fmi, md, signals, t0, t1, dt, ref_header, ref_data, ref_summary):
    """(b)+(c): simulate_fmu on the input table against `evtms run --inputs`."""
    outs = [v.name for v in variables(md, "output")]
    log(f"simulate_fmu {path.name}: t = {t0} .. {t1} s, communication step {dt} s, {len(outs)} outputs")
    w0 = time.monotonic()
    res = simulate(path, t0, t1, dt, signals, outs)
    wall = time.monotonic() - w0
    log(f"  {len(res)} samples in {wall:.1f} s")
    R.data.setdefault("wall_s", {})[f"simulate tms FMI {fmi}"] = wall
    if not math.isclose(float(res["time"][-1]), t1, rel_tol=0, abs_tol=1e-6):
        raise CheckFailed(f"simulate_fmu {path.name} stopped at t = {res['time'][-1]} s, before {t1} s")
    temps = [n for n in outs if n.endswith("_c") and n in ref_header]
    not_in_ref = [n for n in outs if n.endswith("_c") and n not in ref_header]
    if not_in_ref:
        log(f"  temperature outputs not in the reference timeseries (not compared): {', '.join(not_in_ref)}")
    if not temps:
        raise CheckFailed(f"{path.name}: no *_c output is a column of the reference timeseries")
    (dmax, col, at), per_col, n = compare(res, ref_header, ref_data, temps)
    R.add("c", "tms max |dT| vs evtms run --inputs", fmi, f"{fnum(dmax, 'K')} ({col} at t={at:g} s)",
          f"< {TMS_TEMP_LIMIT_K} K", dmax < TMS_TEMP_LIMIT_K,
          reason=f"tms FMU FMI {fmi}: {col} differs by {fnum(dmax, 'K')} at t = {at:g} s from evtms run "
          f"--inputs (limit {TMS_TEMP_LIMIT_K} K)",
          max_abs_diff_k=dmax, column=col, at_s=at, columns_compared=len(temps), samples=n,
          per_column_k=per_col, not_in_reference=not_in_ref)
    e_fmu = float(res["pump_energy_kj"][-1])
    e_ref = float(ref_summary["pump_energy_kj"])
    rel = abs(e_fmu - e_ref) / abs(e_ref) if e_ref != 0 else (0.0 if e_fmu == 0 else math.inf)
    R.add("c", "tms pump energy vs evtms run --inputs", fmi,
          f"{e_fmu:.3f} vs {e_ref:.3f} kJ ({100 * rel:.3f} %)", f"< {100 * TMS_ENERGY_LIMIT:g} %",
          rel < TMS_ENERGY_LIMIT,
          reason=f"tms FMU FMI {fmi}: pump energy {e_fmu:.3f} kJ vs {e_ref:.3f} kJ from evtms run --inputs "
          f"({100 * rel:.2f} %, limit {100 * TMS_ENERGY_LIMIT:g} %)",
          fmu_kj=e_fmu, reference_kj=e_ref, rel_diff=rel)
    return res


def check_twin(R, path, fmi, md, unzipdir, signals, t0, t1, dt, single):
    """(d): two instances in one process, interleaved doStep; instance 2 gets ambient +5 K (or
    the heat x1.5 when the table has no ambient)."""
    outs = [v.name for v in variables(md, "output")]
    vrs = [v.valueReference for v in variables(md, "output")]
    sig_b = signals.copy()
    if "ambient_c" in sig_b.dtype.names:
        sig_b["ambient_c"] += TWIN_AMBIENT_OFFSET_K
        change = f"ambient_c +{TWIN_AMBIENT_OFFSET_K:g} K"
    else:
        heats = [n for n in sig_b.dtype.names if n.endswith("_heat_w")]
        for n in heats:
            sig_b[n] *= 1.5
        change = "heat x1.5"
    a = b = None
    try:
        a = new_slave(md, unzipdir, "evtms_instance_1")
        b = new_slave(md, unzipdir, "evtms_instance_2")
        a.instantiate()
        b.instantiate()
        if a.component == b.component:
            raise CheckFailed(f"{path.name}: both instantiate calls returned the same instance pointer")
        in_b = Input(b, md, sig_b)
        initialize(b, md, t0, t1, in_b)
        rows_b = [[t0] + get_reals(b, md, vrs)]
        tb = [t0]

        def step_b(t, _recorder):
            # called by simulate_fmu right after instance 1's doStep to t: instance 2 follows
            h = t - tb[0]
            if h > 0:
                in_b.apply(tb[0], continuous=True, discrete=True, after_event=True)
                r = b.doStep(currentCommunicationPoint=tb[0], communicationStepSize=h)
                if fmi_major(md) == 3 and r[1]:
                    raise CheckFailed(f"{path.name}: instance 2 asked to terminate at t = {t}")
                tb[0] = t
                rows_b.append([t] + get_reals(b, md, vrs))
            return True

        log(f"two instances of {path.name}, interleaved ({change} for instance 2)")
        w0 = time.monotonic()
        # instance 1 goes through simulate_fmu exactly as the single-instance run of (c)
        res_a = simulate(unzipdir, t0, t1, dt, signals, outs, fmu_instance=a, model_description=md,
                         step_finished=step_b)
        wall = time.monotonic() - w0
        log(f"  {len(res_a)} + {len(rows_b)} samples in {wall:.1f} s")
        R.data.setdefault("wall_s", {})[f"two instances tms FMI {fmi}"] = wall
        b.terminate()
    finally:
        free(b)
        free(a)
    if len(res_a) != len(single) or not np.allclose(res_a["time"], single["time"], rtol=0, atol=1e-9):
        raise CheckFailed(f"{path.name}: instance 1 has {len(res_a)} samples, the single run {len(single)}")
    d1 = max(float(np.max(np.abs(np.asarray(res_a[n], float) - np.asarray(single[n], float)))) for n in outs)
    worst1 = max(outs, key=lambda n: float(np.max(np.abs(np.asarray(res_a[n], float) - np.asarray(single[n], float)))))
    R.add("d", "instance 1 of 2 vs single instance", fmi, f"{d1:.3g} (max over {len(outs)} outputs)",
          f"<= {TWIN_EQUAL_LIMIT:g}", d1 <= TWIN_EQUAL_LIMIT,
          reason=f"tms FMU FMI {fmi}: with a second instance stepping alongside, instance 1's {worst1} differs "
          f"by {d1:.3g} from the single-instance run (instances share state?)",
          max_abs_diff=d1, column=worst1)
    bt = np.array(rows_b)
    if bt.shape[0] != len(res_a):
        raise CheckFailed(f"{path.name}: instance 2 has {bt.shape[0]} samples, instance 1 {len(res_a)}")
    temps = [i for i, n in enumerate(outs) if n.endswith("_c")]
    diffs = np.array([bt[:, 1 + i] - np.asarray(res_a[outs[i]], float) for i in temps])
    final_mean = float(np.mean(diffs[:, -1]))
    max_abs = float(np.max(np.abs(diffs)))
    ok = final_mean > TWIN_WARMER_MIN_K and max_abs > TWIN_WARMER_MIN_K
    R.add("d", f"instance 2 ({change}) warmer", fmi,
          f"mean final dT {final_mean:+.3f} K, max |dT| {max_abs:.3f} K", f"> {TWIN_WARMER_MIN_K} K", ok,
          reason=f"tms FMU FMI {fmi}: instance 2 ({change}) is not warmer than instance 1 (mean final "
          f"difference {final_mean:+.3g} K, max {max_abs:.3g} K): its inputs did not reach it",
          mean_final_diff_k=final_mean, max_abs_diff_k=max_abs)


def check_full(R, path, fmi, md, t_sp, v_sp, dt, ref_header, ref_data, ref_summary):
    """(e): the full FMU driven by the cycle's speed set point against `evtms run --cycle`."""
    outs = [v.name for v in variables(md, "output")]
    sig = np.zeros(len(t_sp), dtype=[("time", np.float64), ("speed_setpoint_kmh", np.float64)])
    sig["time"], sig["speed_setpoint_kmh"] = t_sp, v_sp
    t0, t1 = float(t_sp[0]), grid_stop(float(t_sp[0]), float(t_sp[-1]), dt)
    log(f"simulate_fmu {path.name}: t = {t0} .. {t1} s, communication step {dt} s")
    w0 = time.monotonic()
    res = simulate(path, t0, t1, dt, sig, outs)
    wall = time.monotonic() - w0
    log(f"  {len(res)} samples in {wall:.1f} s")
    R.data.setdefault("wall_s", {})[f"simulate full FMI {fmi}"] = wall
    if not math.isclose(float(res["time"][-1]), t1, rel_tol=0, abs_tol=1e-6):
        raise CheckFailed(f"simulate_fmu {path.name} stopped at t = {res['time'][-1]} s, before {t1} s")
    temps = [n for n in outs if n.endswith("_c") and n in ref_header]
    if not temps:
        raise CheckFailed(f"{path.name}: no *_c output is a column of the reference timeseries")
    (dmax, col, at), per_col, n = compare(res, ref_header, ref_data, temps)
    speed = {}
    if "speed_kmh" in outs and "speed_kmh" in ref_header:
        (speed_d, _, speed_at), _, _ = compare(res, ref_header, ref_data, ["speed_kmh"])
        speed = {"speed_max_abs_diff_kmh": speed_d, "speed_at_s": speed_at}
        log(f"  speed_kmh: max |FMU - evtms run| {speed_d:.3g} km/h at t = {speed_at:g} s")
    R.add("e", "full max |dT| vs evtms run --cycle", fmi, f"{fnum(dmax, 'K')} ({col} at t={at:g} s)",
          f"< {FULL_TEMP_LIMIT_K} K", dmax < FULL_TEMP_LIMIT_K,
          reason=f"full FMU FMI {fmi}: {col} differs by {fnum(dmax, 'K')} at t = {at:g} s from evtms run "
          f"--cycle (limit {FULL_TEMP_LIMIT_K} K)",
          max_abs_diff_k=dmax, column=col, at_s=at, columns_compared=len(temps), samples=n,
          per_column_k=per_col, **speed)
    e_fmu = float(res["pump_energy_kj"][-1])
    e_ref = float(ref_summary["pump_energy_kj"])
    rel = abs(e_fmu - e_ref) / abs(e_ref) if e_ref != 0 else (0.0 if e_fmu == 0 else math.inf)
    R.add("e", "full pump energy vs evtms run --cycle", fmi,
          f"{e_fmu:.3f} vs {e_ref:.3f} kJ ({100 * rel:.3f} %)", f"< {100 * FULL_ENERGY_LIMIT:g} %",
          rel < FULL_ENERGY_LIMIT,
          reason=f"full FMU FMI {fmi}: pump energy {e_fmu:.3f} kJ vs {e_ref:.3f} kJ from evtms run --cycle "
          f"({100 * rel:.2f} %, limit {100 * FULL_ENERGY_LIMIT:g} %)",
          fmu_kj=e_fmu, reference_kj=e_ref, rel_diff=rel)


def check_errors(R, path, fmi, md, unzipdir, t0, t1, dt):
    """(f): an unknown value reference and doStep before initialisation must return an error
    status (FMPy raises FMICallException for Discard, Error and Fatal)."""
    bad_vr = max(v.valueReference for v in md.modelVariables) + 1000
    getter = "getReal" if fmi == 2 else "getFloat64"
    x = None
    try:
        x = new_slave(md, unzipdir, "evtms_bad_vr")
        x.instantiate()
        initialize(x, md, t0, t1)
        try:
            vals = get_reals(x, md, [bad_vr])
            R.add("f", f"{getter} unknown value reference {bad_vr}", fmi, f"status OK, value {vals[0]!r}",
                  "error status", False,
                  reason=f"tms FMU FMI {fmi}: {getter} with the unknown value reference {bad_vr} returned OK")
        except FMICallException as e:
            R.add("f", f"{getter} unknown value reference {bad_vr}", fmi, f"status {e.status}", "error status",
                  e.status >= 2, status=e.status)
    finally:
        free(x)
    y = None
    try:
        y = new_slave(md, unzipdir, "evtms_step_uninitialised")
        y.instantiate()
        try:
            y.doStep(currentCommunicationPoint=t0, communicationStepSize=dt)
            R.add("f", "doStep before initialisation", fmi, "status OK", "error status", False,
                  reason=f"tms FMU FMI {fmi}: doStep right after instantiate (no initialisation) returned OK")
        except FMICallException as e:
            R.add("f", "doStep before initialisation", fmi, f"status {e.status}", "error status",
                  e.status >= 2, status=e.status)
    finally:
        free(y)


# ---------------------------------------------------------------------------------------------


def guarded(R, cid, name, fmi, fn, *args, **kw):
    """Runs one check; an exception becomes a failed check (the next checks still run)."""
    try:
        return fn(*args, **kw)
    except CheckFailed as e:
        R.fail(cid, name, fmi, str(e))
    except Exception as e:  # noqa: BLE001 - any FMPy or FMU error is a failed check
        traceback.print_exc()
        R.fail(cid, name, fmi, f"{name} FMI {fmi}: {type(e).__name__}: {e}")
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("evtms", type=Path, help="the evtms binary")
    ap.add_argument("workdir", type=Path, help="work directory (its run-*, fmus, unzip subdirectories are replaced)")
    ap.add_argument("--layout", default="B3")
    ap.add_argument("--cycle", default="artemis", choices=sorted(CYCLE_FILES))
    ap.add_argument("--fmi", default="2,3", help="FMI versions to check (default 2,3)")
    ap.add_argument("--sample-hz", type=float, default=10.0, help="evtms run --sample-hz (default 10)")
    ap.add_argument("--comm-step", type=float, default=0.1, help="communication step [s] (default 0.1)")
    ap.add_argument("--full-comm-step", type=float, default=None,
                    help="communication step of the full FMU check (e) [s] (default: --comm-step)")
    ap.add_argument("--ref-rtol", default="1e-6",
                    help="evtms run --rtol of both reference runs (default 1e-6; 'default': evtms's own, 1e-4, "
                    "whose radiator_air_c wobbles by up to ~0.8 K between samples)")
    args = ap.parse_args()
    faulthandler.enable()

    evtms = args.evtms.resolve()
    work = args.workdir.resolve()
    work.mkdir(parents=True, exist_ok=True)
    for sub in ["run-cycle", "run-inputs", "fmus", "unzip"]:
        shutil.rmtree(work / sub, ignore_errors=True)
    fmis = [int(x) for x in args.fmi.split(",") if x.strip()]
    dt = args.comm_step
    R = Results(work / "fmu_check.json")
    R.data.update({"layout": args.layout, "cycle": args.cycle, "communication_step_s": dt,
                   "sample_hz": args.sample_hz, "evtms": str(evtms)})
    log(f"FMPy {fmpy.__version__}, platform {fmpy.platform} / {fmpy.platform_tuple}; work directory {work}")

    if not evtms.is_file():
        R.fail("-", "evtms binary", "-", f"{evtms} does not exist (build it: cargo build --release -p evtms-cli)")
        return finish(R)

    run_cycle, run_inputs, fmu_dir = work / "run-cycle", work / "run-inputs", work / "fmus"
    fmu_dir.mkdir()
    hz = f"{args.sample_hz:g}"
    rtol = [] if args.ref_rtol in ("", "default") else ["--rtol", args.ref_rtol]
    R.data["reference_rtol"] = args.ref_rtol
    dt_full = args.full_comm_step or dt
    R.data["full_communication_step_s"] = dt_full
    have = {}
    try:
        R.data.setdefault("wall_s", {})["evtms run --cycle"] = run_cmd(
            [evtms, "run", "--layout", args.layout, "--cycle", args.cycle, "--sample-hz", hz, *rtol, "--out", run_cycle],
            "coupled run")
        inputs_csv = run_cycle / "tms_inputs.csv"
        in_header, in_data = read_table(inputs_csv)
        R.data.setdefault("wall_s", {})["evtms run --inputs"] = run_cmd(
            [evtms, "run", "--layout", args.layout, "--inputs", inputs_csv, "--sample-hz", hz, *rtol, "--out", run_inputs],
            "TMS-only run on tms_inputs.csv (the reference)")
        have["tms_ref"] = (read_table(run_inputs / "timeseries.csv"), read_summary(run_inputs / "summary.json"))
        have["inputs"] = (in_header, in_data)
        log(f"  tms_inputs.csv: {in_data.shape[0]} rows, t = {in_data[0, 0]:g} .. {in_data[-1, 0]:g} s, "
            f"columns {', '.join(in_header[1:])}")
    except CheckFailed as e:
        R.fail("-", "evtms run", "-", str(e))
    try:
        have["full_ref"] = (read_table(run_cycle / "timeseries.csv"), read_summary(run_cycle / "summary.json"))
    except CheckFailed as e:
        if "tms_ref" in have:
            R.fail("-", "evtms run --cycle output", "-", str(e))

    fmus = {}
    for part in ["tms", "full"]:
        for fmi in fmis:
            out = fmu_dir / f"{args.layout}_{part}_fmi{fmi}.fmu"
            try:
                R.data.setdefault("wall_s", {})[f"evtms fmu {part} FMI {fmi}"] = run_cmd(
                    [evtms, "fmu", "--layout", args.layout, "--part", part, "--fmi", str(fmi), "-o", out],
                    f"build FMU {part} FMI {fmi}")
                if not out.is_file():
                    raise CheckFailed(f"evtms fmu did not write {out}")
                fmus[(part, fmi)] = out
            except CheckFailed as e:
                R.fail("-", f"evtms fmu {part}", fmi, str(e))

    # (a)
    mds = {}
    for (part, fmi), path in fmus.items():
        if part == "tms":
            expect = {
                "inputs": have["inputs"][0][1:] if "inputs" in have else [],
                "input_prefixes": ["pump_cmd_"],
                "outputs": ["pump_energy_kj"],
                "parameters": {"motor_min_flow_lpm": "tunable", "inverter_min_flow_lpm": "tunable",
                               "initial_temp_c": "fixed"},
            }
        else:
            expect = {"inputs": ["speed_setpoint_kmh"], "outputs": ["speed_kmh", "pump_energy_kj"],
                      "parameters": {"ambient_c": "tunable"}}
        md = guarded(R, "a", f"validate {part}", fmi, check_validate, R, part, path, fmi, expect)
        if md is not None:
            mds[(part, fmi)] = md

    # (b), (c), (d), (f): the tms FMU
    if "inputs" in have and "tms_ref" in have:
        in_header, in_data = have["inputs"]
        signals = structured(in_header, in_data)
        t0 = float(in_data[0, 0])
        t1 = grid_stop(t0, float(in_data[-1, 0]), dt)
        (ref_header, ref_data), ref_summary = have["tms_ref"]
        for fmi in fmis:
            if ("tms", fmi) not in mds:
                continue
            path, md = fmus[("tms", fmi)], mds[("tms", fmi)]
            single = guarded(R, "c", "tms simulate_fmu", fmi, check_tms, R, path, fmi, md, signals, t0, t1, dt,
                             ref_header, ref_data, ref_summary)
            unzipdir = work / "unzip" / path.stem
            extract(str(path), unzipdir)
            if single is not None:
                guarded(R, "d", "two instances", fmi, check_twin, R, path, fmi, md, unzipdir, signals, t0, t1, dt,
                        single)
            guarded(R, "f", "error handling", fmi, check_errors, R, path, fmi, md, unzipdir, t0, t1, dt)

    # (e): the full FMU
    if "full_ref" in have:
        t_sp, v_sp = cycle_setpoint(args.cycle)
        (ref_header, ref_data), ref_summary = have["full_ref"]
        R.data["setpoint"] = {"points": len(t_sp), "t_end_s": float(t_sp[-1])}
        if abs(float(t_sp[-1]) - float(ref_data[-1, 0])) > 1.0:
            log(f"note: the set point ends at {t_sp[-1]:g} s, evtms run --cycle at {ref_data[-1, 0]:g} s")
        for fmi in fmis:
            if ("full", fmi) in mds:
                guarded(R, "e", "full simulate_fmu", fmi, check_full, R, fmus[("full", fmi)], fmi,
                        mds[("full", fmi)], t_sp, v_sp, dt_full, ref_header, ref_data, ref_summary)
    return finish(R)


def finish(R):
    R.data["total_wall_s"] = time.monotonic() - T_START
    R.write()
    print()
    print(R.table())
    print(f"\nsummary: {R.path}")
    failed = [c for c in R.checks if not c["passed"]]
    if failed:
        more = f" (and {len(failed) - 1} more failed checks)" if len(failed) > 1 else ""
        print(f"FAILED: {failed[0]['reason']}{more}")
    print(f"fmu_check: {len(R.checks) - len(failed)} passed, {len(failed)} failed", flush=True)
    return 1 if failed or not R.checks else 0


if __name__ == "__main__":
    sys.exit(main())
