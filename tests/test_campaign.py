"""Fault campaigns: the file, the expansion, local and Dask runs, failures, resume, bad input.

Every campaign here runs a short mission (a 30 s run along 4 m of path at 0.2 m/s), so a
run takes about 0.1 s.
"""

from __future__ import annotations

import csv
import json
import textwrap

import numpy as np
import pytest

from auvctl.campaign import (
    COLUMNS,
    NONDETERMINISTIC,
    builtin_campaigns,
    load_campaign,
    perturb_vehicle,
    read_rows,
    run_campaign,
)
from auvctl.exceptions import OutputExistsError, ParameterError

SCENARIO = """\
name = "short"
vehicle = "paper-auv"
duration = 30.0
[path]
waypoints = [[0, 0, 2], [-2, 0, 2], [-2, 2, 2]]
speed = 0.2
"""

CAMPAIGN = """\
name = "small"
scenario = "short.toml"
seed = 1
[faults]
thrusters = ["T1", "T3"]
sizes = [1, 2]
times = [5.0, 10.0]
[axes]
allocators = ["pinv", "fast-qp"]
"""


def write(tmp_path, text, name="c.toml", scenario=SCENARIO):
    (tmp_path / "short.toml").write_text(scenario)
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def strip(rows):
    return [{k: v for k, v in r.items() if k not in NONDETERMINISTIC} for r in rows]


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    return load_campaign(write(tmp_path_factory.mktemp("small"), CAMPAIGN))


@pytest.fixture(scope="module")
def serial_rows(small, tmp_path_factory):
    return run_campaign(small, tmp_path_factory.mktemp("serial"), workers=1).rows


# -- the file and its expansion --------------------------------------------------------------
def test_grid_expansion(small):
    # 3 fault sets ({T1}, {T3}, {T1, T3}) x 2 times x 1 kind x 2 allocators = 12 runs.
    assert len(small) == 12
    sets = {tuple(r.inputs["fault_set"]) for r in small.runs}
    assert sets == {("T1",), ("T3",), ("T1", "T3")}
    assert len({r.run_id for r in small.runs}) == 12
    assert len({r.seed for r in small.runs}) == 12
    # Run ids and seeds depend on the file only.
    again = load_campaign(small.file)
    assert [r.run_id for r in again.runs] == [r.run_id for r in small.runs]
    assert again.fingerprint() == small.fingerprint()


def test_detector_runs_ignore_the_delay_axis(tmp_path):
    c = load_campaign(write(tmp_path, CAMPAIGN + 'detection_delays = [0.0, 2.0]\n'
                            'health = ["oracle", "detector"]\n'))
    # oracle: 12 x 2 delays; detector: 12 (the delay does not apply) -> 36.
    assert len(c) == 36
    assert all(r.inputs["detection_delay_s"] is None for r in c.runs
               if r.inputs["health"] == "detector")


def test_random_mode_is_reproducible(tmp_path):
    text = CAMPAIGN.replace('seed = 1', 'seed = 1\nmode = "random"\nsamples = 7').replace(
        "times = [5.0, 10.0]", "times = {min = 2.0, max = 20.0}")
    a = load_campaign(write(tmp_path, text))
    b = load_campaign(a.file)
    assert len(a) == 7
    assert [r.inputs for r in a.runs] == [r.inputs for r in b.runs]
    assert all(2.0 <= r.inputs["fault_time_s"] <= 20.0 for r in a.runs)


def test_builtin_campaigns_load():
    names = builtin_campaigns()
    assert "horizontal-faults" in names
    c = load_campaign("horizontal-faults")
    # All 10 single and double horizontal fault sets x 5 fault times x 2 allocators.
    assert len(c) == 100
    assert len({tuple(r.inputs["fault_set"]) for r in c.runs}) == 10
    for name in names:
        assert len(load_campaign(name)) > 0


# -- running ------------------------------------------------------------------------------
def test_serial_table(serial_rows, tmp_path):
    assert len(serial_rows) == 12
    assert all(r["status"] == "ok" for r in serial_rows)
    assert [r["index"] for r in serial_rows] == list(range(12))
    singles = [r for r in serial_rows if r["n_faults"] == 1]
    doubles = [r for r in serial_rows if r["n_faults"] == 2]
    # One horizontal thruster lost: three remain for three horizontal DOF, the path is
    # completed (final error ~1 mm); T1 and T3 lost (paper Eq. 23): two thrusters for three
    # DOF and the end of the path is missed by 0.58-0.64 m (> the 0.5 m limit).
    assert all(r["success"] and r["final_position_error_m"] < 0.01 for r in singles)
    assert all(not r["success"] and r["final_position_error_m"] > 0.5 for r in doubles)


def test_process_pool_gives_the_same_table(small, serial_rows, tmp_path):
    res = run_campaign(small, tmp_path, workers=2)
    assert res.complete and res.ran == 12
    assert strip(res.rows) == strip(serial_rows)
    with open(tmp_path / "campaign.csv") as fh:
        table = list(csv.reader(fh))
    assert table[0] == list(COLUMNS) and len(table) == 13
    assert (tmp_path / "summary.md").exists()


# 300 s: the whole test, cluster start and shutdown included (~15 s on 2 idle cores); a
# cluster that does not come up fails the test instead of hanging the suite.
@pytest.mark.timeout(300)
def test_dask_local_cluster_gives_the_same_table(small, serial_rows, tmp_path):
    distributed = pytest.importorskip("distributed")
    # Any free port for the scheduler (0) and for its HTTP server (":0"; with None it still
    # binds the default 8787, which another cluster on the machine may hold: distributed's
    # "Port 8787 is already in use" warning then fails the start), loopback only.
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", scheduler_port=0,
                                  dashboard_address="127.0.0.1:0",
                                  worker_dashboard_address="127.0.0.1:0") as cluster:
        # Both workers up before the campaign starts: under load a worker process takes
        # tens of seconds to import, longer than the campaign's default 10 s "no worker"
        # deadline, which is then the thing tested instead of the table.
        with distributed.Client(cluster, set_as_default=False) as client:
            client.wait_for_workers(2, timeout=120)
        # By address, as `auvctl campaign --scheduler ADDRESS` connects.
        res = run_campaign(small, tmp_path, scheduler=cluster.scheduler_address,
                           connect_timeout=120.0)
    assert res.complete and res.failed == 0
    assert strip(res.rows) == strip(serial_rows)


def test_unreachable_scheduler_is_one_error_and_loses_nothing(small, tmp_path):
    run_campaign(small, tmp_path, workers=1)
    before = (tmp_path / "runs.jsonl").read_text()
    with pytest.raises(ParameterError, match="no Dask scheduler answered"):
        run_campaign(small, tmp_path, scheduler="tcp://127.0.0.1:1", overwrite=True,
                     connect_timeout=1.0)
    assert (tmp_path / "runs.jsonl").read_text() == before


def test_a_failed_run_is_recorded_and_the_campaign_goes_on(tmp_path):
    # A yaw-rate limit of 0.05 rad/s: the single-fault runs stay below it (0.01 rad/s), the
    # T1+T3 runs yaw at 0.077 rad/s (paper Eq. 23 couples yaw) and stop with a
    # SimulationError. Through the process pool, as a real campaign runs.
    c = load_campaign(write(tmp_path, CAMPAIGN.replace(
        'seed = 1', 'seed = 1\nset = ["simulation.max_rate=0.05"]')))
    res = run_campaign(c, tmp_path / "out", workers=2)
    assert res.complete and res.failed == 4
    for r in res.rows:
        if r["n_faults"] == 2:
            assert r["status"] == "error" and r["success"] is False
            assert r["error"].startswith("SimulationError: simulation diverged")
        else:
            assert r["status"] == "ok" and r["error"] == ""


def test_interrupted_campaign_resumes_without_redoing_runs(small, serial_rows, tmp_path):
    def stop(row, seen=[]):  # noqa: B006 -- a counter across calls
        seen.append(row)
        if len(seen) == 5:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_campaign(small, tmp_path, workers=1, on_row=stop)
    first = read_rows(tmp_path / "runs.jsonl")
    assert len(first) == 5
    with open(tmp_path / "campaign.csv") as fh:
        assert len(list(csv.reader(fh))) == 6  # the table is saved on the way out
    # The library says what to pass in Python; the CLI says --resume (test_cli_campaign).
    with pytest.raises(OutputExistsError, match="resume=True"):
        run_campaign(small, tmp_path, workers=1)
    res = run_campaign(small, tmp_path, workers=1, resume=True)
    assert (res.resumed, res.ran) == (5, 7) and res.complete
    rows = read_rows(tmp_path / "runs.jsonl")
    assert sorted(r["run_id"] for r in rows) == sorted(r.run_id for r in small.runs)
    # The five finished rows are kept as they were (same wall times: not re-run).
    kept = {r["run_id"]: r for r in rows}
    assert all(kept[r["run_id"]] == r for r in first)
    assert strip(res.rows) == strip(serial_rows)
    # Nothing left to do: a second resume runs nothing.
    assert run_campaign(small, tmp_path, workers=1, resume=True).ran == 0


def test_torn_last_line_is_redone(small, tmp_path):
    run_campaign(small, tmp_path, workers=1)
    lines = (tmp_path / "runs.jsonl").read_text().splitlines()
    (tmp_path / "runs.jsonl").write_text("\n".join(lines[:-1]) + "\n" + lines[-1][:20])
    res = run_campaign(small, tmp_path, workers=1, resume=True)
    assert res.ran == 1 and res.complete


def test_resume_with_another_campaign_is_refused(small, tmp_path):
    run_campaign(small, tmp_path, workers=1)
    other = load_campaign(write(tmp_path / "..", CAMPAIGN.replace("[5.0, 10.0]", "[6.0]"),
                                name="other.toml"))
    with pytest.raises(ParameterError, match="different campaign"):
        run_campaign(other, tmp_path, workers=1, resume=True)
    assert len(read_rows(tmp_path / "runs.jsonl")) == 12  # untouched


def test_detector_health_in_a_campaign(tmp_path):
    c = load_campaign(write(tmp_path, """\
        name = "det"
        scenario = "short.toml"
        [faults]
        sets = [["T1"]]
        times = [5.0]
        kinds = ["dead", "total"]
        [axes]
        health = ["detector"]
        """))
    rows = run_campaign(c, tmp_path / "out", workers=1).rows
    dead, total = rows
    # A dead drive shows in the current: declared within 1.5 s; the paper's "total" fault
    # (thrust gone, motor untouched) does not: missed.
    assert dead["detections"].startswith("T1 dead at")
    assert 0 < dead["first_detection_delay_s"] <= 1.5 and dead["missed_detections"] == 0
    assert total["detections"] == "" and total["missed_detections"] == 1


WEIGHTED = SCENARIO + """\
[allocator]
name = "pinv"
dof_weights = [1, 1, 1, 1, 1, 0.1]
"""


def test_campaign_run_keeps_the_scenario_allocator_options(tmp_path):
    from auvctl.scenario import load_scenario

    # The base scenario weights yaw at 0.1 (Eq. 18's DOF weights); a one-run campaign
    # over it (T1 and T3 failed at 5 s) must run exactly that scenario with those faults.
    faults = "[[faults]]\nthruster = 'T1'\ntime = 5.0\n[[faults]]\nthruster = 'T3'\ntime = 5.0\n"
    (tmp_path / "direct.toml").write_text(WEIGHTED + faults)
    path = write(tmp_path, """\
        name = "weighted"
        scenario = "short.toml"
        [faults]
        sets = [["T1", "T3"]]
        times = [5.0]
        """, scenario=WEIGHTED)
    campaign = load_campaign(path)
    assert dict(campaign.runs[0].scenario.allocator_options) == {
        "dof_weights": [1, 1, 1, 1, 1, 0.1]}
    (row,) = run_campaign(campaign, tmp_path / "out", workers=1).rows
    direct = load_scenario(tmp_path / "direct.toml").run().metrics()
    unweighted = load_scenario(tmp_path / "direct.toml",
                               ["allocator.dof_weights=[1, 1, 1, 1, 1, 1]"]).run().metrics()
    # Same scenario, same code path, same process: equal to rounding (rtol 1e-12).
    for column, metric in (("final_position_error_m", "final_position_error_m"),
                           ("max_position_error_m", "max_position_error_norm_m"),
                           ("max_abs_heading_error_rad", "max_abs_heading_error_rad"),
                           ("saturated_time_s", "saturated_time_s"),
                           ("energy_J", "energy_J")):
        np.testing.assert_allclose(row[column], direct[metric], rtol=1e-12, atol=0)
    # And the weight matters here, so dropping it would fail the test: giving up yaw
    # (weight 0.1) the two remaining horizontal thrusters keep the path (final error ~4 mm);
    # with unit weights they miss its end by ~0.64 m (test_serial_table).
    assert row["final_position_error_m"] < 0.01 < 0.5 < unweighted["final_position_error_m"]


def test_a_strategy_brings_its_own_allocator_options(tmp_path):
    """Under ``[axes] strategies`` the strategy's allocator and its options replace the base
    scenario's (as its guidance does); with ``allocators`` the base options are kept."""
    from auvctl.campaign.run import run_scenario
    from auvctl.strategy import STRATEGIES

    path = write(tmp_path, """\
        name = "strategies"
        scenario = "short.toml"
        [faults]
        sets = [["T1"]]
        times = [5.0]
        [axes]
        strategies = ["paper-pinv", "prioritized-qp"]
        """, scenario=WEIGHTED)
    campaign = load_campaign(path)
    for spec in campaign.runs:
        # the base scenario weights yaw (dof_weights); the strategies do not take that
        assert dict(spec.scenario.allocator_options) == {"dof_weights": [1, 1, 1, 1, 1, 0.1]}
        strategy = STRATEGIES[spec.inputs["strategy"]]
        scenario = run_scenario(spec)
        assert scenario.allocator == strategy.allocator["name"]
        assert dict(scenario.allocator_options) == {
            k: v for k, v in strategy.allocator.items() if k != "name"}
        assert scenario.guidance == strategy.guidance["name"]


def test_allocator_options_an_allocator_does_not_take_are_refused(tmp_path):
    # closed-form takes only `weights`, not the base scenario's `dof_weights`.
    path = write(tmp_path, CAMPAIGN.replace('"fast-qp"', '"closed-form"'), scenario=WEIGHTED)
    with pytest.raises(ParameterError, match=r"axes\.allocators\[1\].*dof_weights.*closed-form"):
        load_campaign(path)


def test_perturb_vehicle(paper_vehicle):
    a = perturb_vehicle(paper_vehicle, 0.1, seed=3)
    b = perturb_vehicle(paper_vehicle, 0.1, seed=3)
    assert np.array_equal(a.linear_damping, b.linear_damping)
    ratio = a.linear_damping / paper_vehicle.linear_damping
    assert np.all(np.abs(ratio - 1) <= 0.2 + 1e-12)  # clipped at 2 sd
    assert not np.array_equal(a.linear_damping, paper_vehicle.linear_damping)
    assert perturb_vehicle(paper_vehicle, 0.0, seed=3) is paper_vehicle


# -- bad input: one clear error, before anything runs -------------------------------------
@pytest.mark.parametrize("edit, match", [
    (lambda t: "colour = 'red'\n" + t, r"c\.toml: colour: unknown key"),
    (lambda t: t.replace("[axes]", "[axes]\nallocator = ['qp']"), r"axes\.allocator: unknown key.*allocators"),
    (lambda t: t.replace("[faults]", "[faults]\ntimez = [1.0]"), r"faults\.timez: unknown key"),
    (lambda t: t.replace("times = [5.0, 10.0]", "times = []"), r"faults\.times: the list is empty"),
    (lambda t: t.replace('allocators = ["pinv", "fast-qp"]', "allocators = []"), r"axes\.allocators: the list is empty"),
    (lambda t: t.replace('sizes = [1, 2]', "sizes = []"), r"faults\.sizes: the list is empty"),
    (lambda t: t.replace('"T3"]', '"T9"]'), r"faults\.thrusters\[1\].*no thruster 'T9'"),
    (lambda t: t.replace('"fast-qp"', '"magic"'), r"axes\.allocators\[1\]: expected one of"),
    (lambda t: t.replace("times = [5.0, 10.0]", "times = [5.0, 99.0]"), r"99 s is outside"),
    (lambda t: t.replace("times = [5.0, 10.0]", "times = [5.0, 10.0]\nkinds = ['melted']"), r"kinds\[0\]"),
    (lambda t: t.replace("times = [5.0, 10.0]", "times = [5.0]\nkinds = [{kind = 'partial', effectiveness = 3.0}]"), "effectiveness"),
    (lambda t: t.replace('seed = 1', 'seed = 1\nmode = "random"'), "samples"),
    (lambda t: t.replace('short.toml', 'missing.toml'), "missing.toml"),
    (lambda t: t + "[detector]\nhold_time = -1.0\n", "hold_time"),
])
def test_bad_campaign_files(tmp_path, edit, match):
    path = write(tmp_path, edit(CAMPAIGN))
    with pytest.raises(ParameterError, match=match):
        load_campaign(path)


def test_bad_base_scenario_is_named(tmp_path):
    path = write(tmp_path, CAMPAIGN, scenario=SCENARIO.replace("speed = 0.2", "speed = -1"))
    with pytest.raises(ParameterError, match=r"c\.toml: scenario: short\.toml: path\.speed"):
        load_campaign(path)


def test_manifest(small, tmp_path):
    run_campaign(small, tmp_path, workers=1)
    manifest = json.loads((tmp_path / "campaign.json").read_text())
    assert manifest["runs"] == 12 and manifest["identity"] == small.identity


def test_csv_table_round_trips(small, serial_rows, tmp_path):
    from auvctl.campaign import read_table

    run_campaign(small, tmp_path, workers=1)
    back = read_table(tmp_path / "campaign.csv")
    assert strip(back) == strip(serial_rows)
    with pytest.raises(ParameterError, match="not a campaign table"):
        read_table(tmp_path / "summary.csv")


def test_run_row_record_round_trips(serial_rows):
    from auvctl.campaign import RunRow

    # Every row (the runs.jsonl form) is a RunRow's to_dict(): reading it back gives the
    # same record, field by field, so a log written earlier resumes as it was.
    for r in serial_rows:
        assert list(r) == list(COLUMNS)
        assert RunRow.from_dict(r).to_dict() == r
    # The CSV form (strings) reads back typed.
    cells = {k: "" if v is None else str(v) for k, v in serial_rows[0].items()}
    assert RunRow.from_dict(cells).to_dict() == serial_rows[0]
    with pytest.raises(ParameterError, match="unknown columns colour"):
        RunRow.from_dict({**serial_rows[0], "colour": "red"})
    with pytest.raises(ParameterError, match="n_faults: expected an integer"):
        RunRow.from_dict({**cells, "n_faults": "two"})


# -- command line -------------------------------------------------------------------------
def test_cli_campaign(tmp_path, capsys):
    from auvctl.cli import main

    path = write(tmp_path, CAMPAIGN)
    out = tmp_path / "out"
    assert main(["campaign", str(path), "--workers", "1", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "small: 12 runs" in text and "0 failed" in text
    assert (out / "campaign.csv").exists() and (out / "max_error_by_fault_set.png").exists()
    # Again without --resume/--overwrite: one line on stderr, exit 2, nothing changed.
    before = (out / "runs.jsonl").read_text()
    assert main(["campaign", str(path), "--workers", "1", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--resume" in err[0]
    assert (out / "runs.jsonl").read_text() == before
    assert main(["campaign", str(path), "--out", str(out), "--resume", "--json"]) == 0
    assert '"resumed": 12' in capsys.readouterr().out


def test_cli_campaign_bad_input(tmp_path, capsys):
    from auvctl.cli import main

    path = write(tmp_path, "colour = 'red'\n" + CAMPAIGN)
    assert main(["campaign", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "colour: unknown key" in err[0]
    good = write(tmp_path, CAMPAIGN, name="good.toml")
    assert main(["campaign", str(good), "--out", str(tmp_path / "o2"), "--scheduler",
                 "tcp://127.0.0.1:1", "--timeout", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no Dask scheduler answered" in err[0]
    assert not (tmp_path / "o2" / "runs.jsonl").exists()


def test_cli_detect(tmp_path, capsys):
    from auvctl.cli import main

    scen = tmp_path / "s.toml"
    scen.write_text(textwrap.dedent("""\
        name = "s"
        duration = 12.0
        [path]
        waypoints = [[0, 0, 2], [0, 3, 2]]
        speed = 0.2
        [[faults]]
        thruster = "T4"
        time = 4.0
        kind = "jammed"
        """))
    assert main(["detect", str(scen), "--out", str(tmp_path / "d")]) == 0
    text = capsys.readouterr().out
    assert "T4 jammed at 4 s: declared jammed at 4.6" in text
    assert (tmp_path / "d" / "residual_T4.png").exists()


def test_campaign_rows_and_summary_to_pandas(small, serial_rows):
    pytest.importorskip("pandas")
    from auvctl.campaign import CampaignResult
    from auvctl.campaign.rows import COLUMNS
    from auvctl.campaign.summary import summarize

    df = CampaignResult(campaign=small, rows=serial_rows).to_pandas()
    assert list(df.columns) == list(COLUMNS) and len(df) == len(serial_rows)
    for c in ("max_error_after_fault_m", "allocator"):
        if c in COLUMNS:  # the row's own values, unchanged
            assert df[c].tolist() == [r[c] for r in serial_rows]
    table = summarize(serial_rows)
    sdf = table.to_pandas()
    assert sdf.values.tolist() == [list(r) for r in table.rows]


def test_fault_times_are_typed_on_the_run_and_checked_when_the_campaign_is_read(tmp_path):
    import pickle

    from auvctl.faults import FaultSchedule

    text = CAMPAIGN.replace("times = [5.0, 10.0]", "times = [5.0, 10.0]\nstagger = 4.0")
    camp = load_campaign(write(tmp_path, text))
    for spec in camp.runs:
        assert isinstance(spec.faults, FaultSchedule)
        fs = spec.inputs["fault_set"]
        names = [spec.scenario.vehicle.thruster_names[f.thruster] for f in spec.faults.faults]
        assert names == fs
        if fs:
            # Hand values: the first at the run's time, then 4 s apart in the set's order.
            assert spec.fault_time == spec.inputs["fault_time_s"]
            assert [f.time for f in spec.faults.faults] == [
                spec.fault_time + 4.0 * j for j in range(len(fs))]
        else:
            assert spec.fault_time is None
        # A run goes to worker processes whole, faults and all.
        back = pickle.loads(pickle.dumps(spec))
        assert back.faults == spec.faults and back.fault_time == spec.fault_time
    # A stagger that pushes the second fault past the end is refused at load, naming the run.
    late = CAMPAIGN.replace("times = [5.0, 10.0]", "times = [5.0, 10.0]\nstagger = 25.0")
    with pytest.raises(ParameterError, match=r"run .*the fault on T3 at 35 s is outside the run"):
        load_campaign(write(tmp_path, late, name="late.toml"))
