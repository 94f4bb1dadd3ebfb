"""Bad input raises ValueError with the CLI's one-line message; nothing half-done is left."""

import numpy as np
import pytest

import evtms


def test_unknown_layout_is_the_cli_message(cli_error):
    want = cli_error("run", "--layout", "B9", "--cycle", "wltc")
    with pytest.raises(ValueError) as e:
        evtms.run(layout="B9", cycle="wltc")
    assert str(e.value) == want


def test_unknown_cycle_and_missing_file_are_the_cli_messages(cli_error, tmp_path):
    for cycle in ("nedc", str(tmp_path / "none.csv")):
        want = cli_error("run", "--layout", "B3", "--cycle", cycle)
        with pytest.raises(ValueError) as e:
            evtms.run(layout="B3", cycle=cycle)
        assert str(e.value) == want


def test_bad_cycle_file_names_the_line(cli_error, tmp_path):
    p = tmp_path / "c.csv"
    p.write_text("time_s,speed_kmh\n0,0\n1,abc\n")
    want = cli_error("run", "--layout", "B3", "--cycle", p)
    with pytest.raises(ValueError) as e:
        evtms.run(layout="B3", cycle=p)
    assert str(e.value) == want and ":3" in want


def test_condition_out_of_range_is_the_cli_message_with_the_keyword(cli_error):
    want = cli_error("run", "--layout", "B3", "--cycle", "wltc", "--ambient-c", "99")
    with pytest.raises(ValueError) as e:
        evtms.run(layout="B3", cycle="wltc", ambient_c=99)
    # the CLI names the flag (--ambient-c), Python the keyword (ambient_c)
    assert want == "--ambient-c 99: must lie in -40…60 °C"
    assert str(e.value) == "ambient_c 99: must lie in -40…60 °C"
    cases = [("fan", "--fan", 2.0), ("rtol", "--rtol", 1.0), ("motor_min_flow_lpm", "--motor-min-flow-lpm", -1),
             ("ambient_c", "--ambient-c", float("nan")), ("initial_temp_c", "--initial-temp-c", float("inf"))]
    for kw, flag, v in cases:
        want = cli_error("run", "--layout", "B3", "--cycle", "wltc", flag, v)
        with pytest.raises(ValueError) as e:
            evtms.run(layout="B3", cycle="wltc", **{kw: v})
        assert "--" + str(e.value).replace(kw, kw.replace("_", "-"), 1) == want


def test_hydraulics_range(cli_error):
    want = cli_error("hydraulics", "--layout", "B3", "--coolant-temp-c", "200")
    with pytest.raises(ValueError) as e:
        evtms.hydraulics("B3", coolant_temp_c=200)
    assert "--" + str(e.value).replace("coolant_temp_c", "coolant-temp-c") == want


def test_model_refuses_bad_values_with_the_policy_message():
    m = evtms.Model("B3", "tms")
    v0 = m.input_values()
    for bad in (-5.0, float("nan"), float("inf"), 1e9):
        with pytest.raises(ValueError, match=r"^speed_kmh = .*: must lie in"):
            m.set_inputs({"speed_kmh": bad, "motor_FL_heat_w": 123.0})
    # a refused set changes nothing
    assert m.input_values() == v0
    with pytest.raises(ValueError, match="unknown input nonsense_w"):
        m.set_inputs(nonsense_w=1.0)
    with pytest.raises(ValueError, match="part gearbox: must be tms or full"):
        evtms.Model("B3", "gearbox")
    with pytest.raises(ValueError, match="step_ms 0: must lie in"):
        evtms.Model("B3", "tms", step_ms=0)


def test_run_steps_checks_the_whole_table_first():
    m = evtms.Model("B3", "tms")
    speed = np.full(100, 30.0)
    speed[42] = -5.0
    with pytest.raises(ValueError, match=r"^row 42: speed_kmh = -5: must lie in -1…400 km/h"):
        m.run_steps({"speed_kmh": speed})
    assert m.time == 0.0
    with pytest.raises(ValueError, match="column motor_FL_heat_w: 3 rows, the others 100"):
        m.run_steps({"speed_kmh": np.full(100, 30.0), "motor_FL_heat_w": np.zeros(3)})
    with pytest.raises(ValueError, match="no output nonsense"):
        m.run_steps({"speed_kmh": np.full(10, 30.0)}, outputs=["nonsense"])
    assert m.time == 0.0


def test_unknown_keyword_is_a_type_error():
    with pytest.raises(TypeError):
        evtms.run(layout="B3", cycle="wltc", ambient=45)


def test_time_series_rows_have_the_cli_limit(tmp_path):
    # in memory at the most the rows --out writes (10 million), checked before the run
    p = tmp_path / "long.csv"
    p.write_text("time_s,speed_kmh\n0,0\n150000,0\n")
    with pytest.raises(ValueError, match=r"^sample_hz 100: 150000 s at 100 Hz gives more than 10000000 rows"):
        evtms.run(layout="B3", cycle=p, sample_hz=100.0)
    with pytest.raises(ValueError, match=r"^sample_hz 100: 150000 s at 100 Hz gives more than 10000000 rows"):
        evtms.drive(p, sample_hz=100.0)
