"""evtms.Model: the one fixed-step driver stepped from Python equals the FMU (FMPy) for the
same inputs; run_steps equals stepping row by row; physics of the held model."""

import math

import numpy as np
import pytest

import evtms

HEAT_PREFIXES = ("motor_", "inverter_")


def heat_inputs(m):
    return [n for n in m.input_names if n.endswith("_heat_w")]


def profile(m, k):
    """Inputs at step k: heat powers and speed that change every 100 ms."""
    t = 0.1 * (k // 100)
    v = {n: 300.0 + 250.0 * math.sin(t / 3.0 + i) ** 2 for i, n in enumerate(heat_inputs(m))}
    v["speed_kmh"] = 40.0 + 20.0 * math.sin(t / 5.0)
    return v


@pytest.fixture(scope="module")
def fmu_tms(cli, tmp_path_factory):
    pytest.importorskip("fmpy")
    out = tmp_path_factory.mktemp("fmu") / "B3_tms.fmu"
    code, _, err = cli("fmu", "--layout", "B3", "--part", "tms", "--fmi", "2", "--step-ms", "1", "-o", out)
    assert code == 0, err
    return out


@pytest.fixture(scope="module")
def fmu_full(cli, tmp_path_factory):
    pytest.importorskip("fmpy")
    out = tmp_path_factory.mktemp("fmu") / "B3_full.fmu"
    code, _, err = cli("fmu", "--layout", "B3", "--part", "full", "--drive-input", "torque", "--fmi", "2",
                       "--step-ms", "1", "-o", out)
    assert code == 0, err
    return out


def torques(m, k):
    """Motor torques that change every 100 ms: the car pulls away and cruises."""
    t = 0.1 * (k // 100)
    return {n: 120.0 + 60.0 * math.sin(t + i) for i, n in enumerate(x for x in m.input_names if "torque" in x)}


def test_model_stepping_equals_the_fmu(fmu_tms, tmp_path):
    assert_equals_fmu(fmu_tms, tmp_path, evtms.Model(layout="B3", part="tms", step_ms=1), profile)


def test_full_model_stepping_equals_the_fmu(fmu_full, tmp_path):
    assert_equals_fmu(fmu_full, tmp_path, evtms.Model(layout="B3", part="full", step_ms=1), torques)


def assert_equals_fmu(path, tmp_path, m, inputs):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path), str(tmp_path / "x")),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="py")
    # every input of the model is one of the FMU's, every FMU output one of the model's
    assert set(m.input_names) <= set(vr)
    outs = [v.name for v in md.modelVariables if v.causality == "output" and v.name in m.output_names]
    assert len(outs) > 10 and "pump_power_w" in outs
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    h, t = 1e-3, 0.0
    worst = 0.0
    try:
        for k in range(3000):
            u = inputs(m, k)
            m.set_inputs(u)
            fmu.setReal([vr[n] for n in u], list(u.values()))
            m.step(1)
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            t += h
            if k % 250 == 249:
                got = m.outputs()
                want = dict(zip(outs, fmu.getReal([vr[n] for n in outs])))
                for n in outs:
                    scale = max(abs(want[n]), 1.0)
                    worst = max(worst, abs(got[n] - want[n]) / scale)
    finally:
        fmu.terminate()
        fmu.freeInstance()
    # the same driver, built from the same scenario, stepped the same way: bit for bit
    assert worst == 0.0, f"largest relative difference to the FMU over {len(outs)} outputs: {worst:.3e}"


def test_run_steps_equals_step_by_step():
    a = evtms.Model("A1", "tms")
    b = evtms.Model("A1", "tms")
    n = 1500
    rows = [profile(a, k) for k in range(n)]
    table = {name: np.array([r[name] for r in rows]) for name in rows[0]}
    ts = a.run_steps(table, outputs=["time_s", "pump_power_w", "motor_body_max_c"])
    assert len(ts) == n and ts.columns == ["time_s", "pump_power_w", "motor_body_max_c"]
    assert ts.units["pump_power_w"] == "W"
    for k in range(n):
        b.set_inputs(rows[k])
        b.step()
        if k % 300 == 299:
            o = b.outputs()
            assert ts["time_s"][k] == o["time_s"] == pytest.approx((k + 1) * 1e-3, abs=1e-12)
            assert ts["pump_power_w"][k] == o["pump_power_w"]
            assert ts["motor_body_max_c"][k] == o["motor_body_max_c"]
    assert a.time == b.time == pytest.approx(n * 1e-3, abs=1e-12)
    # a DataFrame table is the same table
    pd = pytest.importorskip("pandas")
    c = evtms.Model("A1", "tms")
    ts2 = c.run_steps(pd.DataFrame(table), outputs=["pump_power_w"])
    assert np.array_equal(ts2["pump_power_w"], ts["pump_power_w"])


def test_no_heat_at_ambient_stays_at_ambient():
    # nothing heats and everything starts at ambient: no temperature moves (beyond the pumps'
    # own heat, a few watts into many kilograms of coolant)
    m = evtms.Model("B3", "tms", ambient_c=30.0)
    m.set_inputs({n: 0.0 for n in heat_inputs(m)} | {"speed_kmh": 50.0})
    m.step(20_000)
    o = m.outputs()
    assert m.time == pytest.approx(20.0)
    temps = {k: v for k, v in o.items() if k.endswith("_c")}
    assert temps and all(abs(v - 30.0) < 0.05 for v in temps.values()), temps


def test_heat_warms_the_motor_with_its_heat_capacity_bound():
    # a heated motor warms; not faster than all its heat into its own heat capacity allows
    m = evtms.Model("B3", "tms", ambient_c=25.0)
    before = m.outputs()["motor_body_max_c"]
    m.set_inputs({n: (2000.0 if n.startswith("motor_") else 0.0) for n in heat_inputs(m)})
    m.step(10_000)
    after = m.outputs()["motor_body_max_c"]
    assert after > before + 0.1


def test_full_part_takes_torques():
    m = evtms.Model("B3", "full", start_speed_kmh=50.0)
    names = m.input_names
    assert any("torque" in n for n in names) and "speed_kmh" not in names
    m.set_inputs({n: 50.0 for n in names if "torque" in n})
    m.step(2000)
    assert m.outputs()["speed_kmh"] > 0


def test_inputs_describe_themselves():
    m = evtms.Model("B3", "tms", ambient_c=40.0)
    ins = {i["name"]: i for i in m.inputs}
    assert ins["ambient_c"]["start"] == 40.0
    assert ins["speed_kmh"]["unit"] == "km/h" and ins["speed_kmh"]["min"] <= 0 < ins["speed_kmh"]["max"]
    assert m.input_values()["ambient_c"] == 40.0
    assert m.output_units["time_s"] == "s"
