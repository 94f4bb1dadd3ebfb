"""Runs release the GIL: several in threads give what they give one after the other."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np

import evtms
from conftest import without_measured

CASES = [("A1", "artemis-urban"), ("B3", "artemis-urban"), ("A2", "artemis-rural"), ("B1", "artemis-urban")]


def test_runs_in_threads_equal_the_sequence():
    seq = [evtms.run(layout=l, cycle=c) for l, c in CASES]
    with ThreadPoolExecutor(max_workers=4) as ex:
        par = list(ex.map(lambda lc: evtms.run(layout=lc[0], cycle=lc[1]), CASES))
    for a, b in zip(seq, par):
        assert without_measured(a.summary) == without_measured(b.summary)
        assert a.timeseries.columns == b.timeseries.columns
        for c in a.timeseries.columns:
            assert np.array_equal(a.timeseries[c], b.timeseries[c], equal_nan=True)


def test_models_in_threads_equal_the_sequence():
    def go(layout):
        m = evtms.Model(layout, "tms")
        m.set_inputs({n: 700.0 for n in m.input_names if n.endswith("_heat_w")} | {"speed_kmh": 60.0})
        m.step(5000)
        return m.outputs()

    names = ["A1", "B3", "B2"]
    seq = [go(n) for n in names]
    with ThreadPoolExecutor(max_workers=3) as ex:
        par = list(ex.map(go, names))
    assert seq == par
