"""``to_pandas()`` on simulation results and campaign tables: the numbers, unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from auvctl.scenario import load_scenario

pd = pytest.importorskip("pandas")


@pytest.fixture(scope="module")
def result():
    # 120 s of Case 2 with its first fault only (T4 at 100 s), so a fault shows in the frame.
    return load_scenario("paper-case2", ["duration=120", "faults.1.time=120"]).run()


def test_simulation_to_pandas_round_trips(result, tmp_path):
    df = result.to_pandas()
    assert df.index.name == "t_s" and np.array_equal(df.index.to_numpy(), result.t)
    # The result's own arrays, bit for bit.
    assert np.array_equal(df["x_m"].to_numpy(), result.eta[:, 0])
    assert np.array_equal(df["T_T4_N"].to_numpy(), result.thrust[:, 3])
    assert np.array_equal(df["N_demand_Nm"].to_numpy(), result.tau_demand[:, 5])
    assert list(df["allocation_status"]) == list(result.allocation_status)
    # Every CSV column is there, once.
    assert ["t_s", *df.columns] == list(result.columns())
    assert df.attrs["vehicle"] == "paper-auv" and df.attrs["faults"][0]["thruster"] == "T4"
    # Through a file and back: floats written at full precision read back exactly.
    path = tmp_path / "r.csv"
    df.to_csv(path, float_format="%.17g")
    back = pd.read_csv(path, index_col="t_s")
    assert np.array_equal(back["T_T4_N"].to_numpy(), result.thrust[:, 3])
    # After 100 s the failed thruster delivers nothing.
    assert (df.loc[df.index > 100.0, "T_T4_N"] == 0).all()
