"""One vocabulary on the command line: names, options, did-you-mean, the new commands."""

from __future__ import annotations

import json

import pytest

from auvctl.cli import main


def run(capsys, argv, code=0):
    assert main(argv) == code
    return capsys.readouterr()


@pytest.mark.parametrize(("argv", "closest"), [
    (["simulate", "paper-cse2"], "closest: 'paper-case2', 'paper-case1', 'paper-case2-ftc'"),
    (["info", "--vehicle", "bluerov"], "closest: 'bluerov2-heavy', 'bluerov2-heavy-t200', 'paper-auv'"),
    (["campaign", "horizontal-fault"], "closest: 'horizontal-faults'"),
    (["allocate", "--tau", "1", "0", "0", "0", "0", "0", "--method", "pinv-scale"],
     "unknown method 'pinv-scale'; closest: 'pinv-scaled', 'pinv', "),
    (["report", "--only", "paper-case"], "unknown study 'paper-case'; closest: 'paper-cases'"),
    (["list", "method"], "unknown kind 'method'; closest: 'methods'"),
    (["plot", "nowhere", "--kind", "pth"], "unknown figure kind 'pth'; closest: 'path'"),
])
def test_unknown_names_get_the_three_closest(capsys, argv, closest):
    err = run(capsys, argv, 2).err
    assert closest in err and len(err.strip().splitlines()) == 1, err
    # Three names at most (a kind of two gets two).
    names = err.split("closest: ")[1].split(" (")[0]
    assert names.count("'") <= 6, names


def test_old_spellings_are_accepted_with_a_note(capsys):
    out = run(capsys, ["allocate", "--tau", "1", "0", "0", "0", "0", "0", "--method",
                       "lp_error", "--repeat", "0", "--json"])
    assert json.loads(out.out)["results"][0]["method"] == "lp-error"
    assert "note: 'lp_error' is spelt 'lp-error' now" in out.err
    out = run(capsys, ["info", "paper-auv", "--json"])  # the old positional vehicle
    assert json.loads(out.out)["name"] == "paper-auv"
    assert "note: the vehicle is an option now: --vehicle paper-auv" in out.err
    out = run(capsys, ["scenarios", "paper_case2"])  # underscores for hyphens
    assert out.out.startswith("#") and 'vehicle = "paper-auv"' in out.out
    err = run(capsys, ["info", "paper-auv", "--vehicle", "bluerov2-heavy"], 2).err
    assert "the vehicle is given twice" in err


@pytest.mark.parametrize("failed", [["T1,T4"], ["1,4"], ["T1", "T4"], ["1", "T4"]])
def test_failed_is_spelt_one_way_everywhere(capsys, failed):
    out = run(capsys, ["allocate", "--tau", "60", "20", "0", "0", "0", "0", "--method",
                       "pinv", "--repeat", "0", "--failed", *failed, "--json"])
    assert json.loads(out.out)["health"] == "T1, T4 failed"


def test_list_names_every_builtin(capsys):
    out = json.loads(run(capsys, ["list", "--json"]).out)
    tables = {t["title"]: {r["name"] for r in t["rows"]} for t in out["tables"]}
    assert {"paper-auv", "bluerov2-heavy"} <= tables["Built-in vehicles"]
    assert "paper-case2-ftc" in tables["Built-in scenarios"]
    assert "horizontal-faults" in tables["Built-in campaigns"]
    assert "prioritized-qp" in tables["Built-in methods"]
    assert {"paper-cases", "fault-map"} <= tables["Built-in studies"]  # hyphens
    text = run(capsys, ["list", "methods", "--width", "80"]).out
    assert max(len(x) for x in text.splitlines()) <= 80 and "fast-qp" in text


def test_scenarios_name_prints_the_file(capsys):
    from auvctl.config import resolve_file

    text = run(capsys, ["scenarios", "paper-case1"]).out
    assert text == resolve_file("scenarios", "paper-case1").read_text(encoding="utf-8")
    listing = run(capsys, ["scenarios", "--format", "csv"]).out
    assert listing.startswith("name,duration [s],vehicle,method,faults,description")


def test_query_commands_write_nothing_without_out(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    run(capsys, ["linearize", "thruster", "--operating-point", "0,12"])
    run(capsys, ["methods", "--failed", "4", "--inside", "5", "--outside", "2", "--method",
                 "pinv", "--no-progress"])
    run(capsys, ["faults", "--samples", "0"])
    assert list(tmp_path.iterdir()) == []
    # Twice in a row is fine (nothing to overwrite).
    run(capsys, ["linearize", "thruster", "--operating-point", "0,12"])


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Two short runs of the paper's vehicle and one of the BlueROV2, saved."""
    folder = tmp_path_factory.mktemp("results")
    runs = {"case1": ("paper-case1", ["duration=2"]),
            "case2": ("paper-case2", ["duration=3", "faults.0.time=1", "faults.1.time=2"]),
            "rov": ("bluerov2-mission", ["duration=2"])}
    for name, (scenario, sets) in runs.items():
        argv = ["simulate", scenario, "--no-figures", "--no-loop-check", "--no-progress",
                "--out", str(folder / name)]
        for s in sets:
            argv += ["--set", s]
        assert main(argv) == 0
    return folder


def test_compare_puts_metrics_side_by_side(results, capsys):
    out = json.loads(run(capsys, ["compare", str(results / "case1"),
                                  str(results / "case2" / "result.json"), "--json"]).out)
    rows = {r["metric"]: r for r in out["tables"][0]["rows"]}
    from auvctl.simulation.result import SimulationResult

    a = SimulationResult.load(results / "case1" / "result").metrics()
    b = SimulationResult.load(results / "case2" / "result").metrics()
    e = rows["final position error [m]"]
    assert e["first"] == a["final_position_error_m"] and e["second"] == \
        b["final_position_error_m"]
    assert e["second_first"] == pytest.approx(b["final_position_error_m"]
                                              - a["final_position_error_m"], abs=1e-15)
    assert rows["heading error from"]["first"] == "path reference"
    assert rows["faults"]["second"].startswith("T4 total at 1 s")
    text = run(capsys, ["compare", str(results / "case1"), str(results / "case2"),
                        "--width", "100"]).out
    assert max(len(x) for x in text.splitlines()) <= 100


def test_compare_refuses_different_vehicles_in_one_line(results, capsys):
    err = run(capsys, ["compare", str(results / "case1"), str(results / "rov")], 2).err
    assert err.strip() == ("auvctl compare: error: the results are of different vehicles "
                           "(paper-auv and bluerov2-heavy); their metrics do not compare")


def test_plot_draws_the_figures_again(results, tmp_path, capsys):
    out = json.loads(run(capsys, ["plot", str(results / "case2"), "--out", str(tmp_path),
                                  "--kind", "error,thrust", "--json"]).out)
    assert sorted(p.rsplit("/", 1)[1] for p in out["files"]) == [
        "error.png", "error.svg", "thrust.png", "thrust.svg"]
    assert (tmp_path / "error.png").stat().st_size > 10_000
    err = run(capsys, ["plot", str(results / "case2"), "--out", str(tmp_path),
                       "--kind", "error"], 2).err
    assert "already exists; pass --overwrite" in err
    err = run(capsys, ["plot", str(tmp_path / "none")], 2).err
    assert "no such file (a result is a .npz + .json pair)" in err


def test_completion_script(capsys):
    pytest.importorskip("shtab")
    text = run(capsys, ["completion", "bash"]).out
    # Completes the commands and an option of one of them.
    assert "compare" in text and "--operating-point" in text and "_shtab_auvctl" in text


def test_progress_is_plain_lines_when_not_a_terminal(capsys):
    # capsys's stderr is not a terminal: lines, no carriage-return bar redraws.
    err = run(capsys, ["simulate", "paper-case1", "--set", "duration=2", "--no-figures",
                       "--no-loop-check", "--overwrite", "--out", "/dev/null/x"], 2).err
    assert "\r" not in err
    run_err = None
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        run_err = run(capsys, ["simulate", "paper-case1", "--set", "duration=2",
                               "--no-figures", "--no-loop-check", "--out", tmp,
                               "--overwrite"]).err
    assert "\r" not in run_err
    assert "paper-case1 (pinv) (2/2 s simulated" in run_err and "done" in run_err
