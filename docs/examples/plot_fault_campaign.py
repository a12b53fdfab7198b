"""
Fault campaigns
===============

A campaign runs many closed-loop simulations -- every combination of fault sets, fault
times, kinds, ocean currents, parameter errors and allocators in a TOML file -- and collects
one table. The figures below plot the table of the built-in ``horizontal-faults`` campaign
as the benchmark recorded it (``docs/benchmarks/campaign_runs.csv``, from
``analysis/bench_campaign.py``): all 10 single and double horizontal fault sets x 5 fault
times x 2 allocators. To run it yourself::

    auvctl campaign horizontal-faults --workers 2            # local processes
    auvctl campaign horizontal-faults --scheduler tcp://host:8786   # a Dask cluster
    auvctl campaign horizontal-faults --resume               # after an interruption
"""

# %%
# Worst error per fault set
# -------------------------
import tempfile
import textwrap
from pathlib import Path

import auvctl
from auvctl.campaign import (
    errors_by_fault_set,
    load_campaign,
    read_table,
    run_campaign,
    summarize,
)
from auvctl.plotting.campaign import campaign_error_plot

root = Path(auvctl.__file__).resolve().parents[1]  # the source tree
rows = read_table(root / "docs" / "benchmarks" / "campaign_runs.csv")
campaign_error_plot(errors_by_fault_set(rows), limit=2.0)

# %%
print(summarize(rows).to_markdown(3))

# %%
# A small campaign from Python
# ----------------------------
# Four runs of a short mission, run in this process (``workers=1``); the table is written
# to a temporary folder with ``runs.jsonl`` (the resume log) beside it.
tmp = Path(tempfile.mkdtemp())
(tmp / "short.toml").write_text(textwrap.dedent("""\
    name = "short"
    duration = 30.0
    [path]
    waypoints = [[0, 0, 2], [-2, 0, 2], [-2, 2, 2]]
    speed = 0.2
    """))
(tmp / "tiny.toml").write_text(textwrap.dedent("""\
    name = "tiny"
    scenario = "short.toml"
    [faults]
    sets = [["T1"], ["T1", "T3"]]
    times = [5.0]
    kinds = ["dead"]
    [axes]
    health = ["oracle", "detector"]
    """))
result = run_campaign(load_campaign(tmp / "tiny.toml"), tmp / "out", workers=1)
for r in result.rows:
    print(r["fault_set"], r["health"], r["success"], round(r["final_position_error_m"], 3),
          r["detections"] or "-")
