"""Fault campaigns: many closed-loop runs over fault sets, times, kinds, currents, allocators.

A campaign file names a base scenario and the values to vary; the runs are every
combination of them or random draws; each run is one closed-loop simulation, and the
results form one table, a row per run holding its inputs and its metrics. One module per
step:

==================  ====================================================================
module              concept
==================  ====================================================================
:mod:`.spec`        the campaign file: layout, validation, expansion into runs
:mod:`.run`         one run: its specification, its scenario, its execution into a row
:mod:`.perturb`     plant-parameter error: a vehicle drawn about the model
:mod:`.rows`        the typed row record and the table's files (JSON lines, CSV, Parquet)
:mod:`.runner`      running: local processes or Dask, the resume log, the outputs
:mod:`.summary`     statistics: the summary table and the numbers the figures draw
==================  ====================================================================

Everything public is importable from :mod:`auvctl.campaign` itself.
"""

from __future__ import annotations

from .perturb import perturb_vehicle
from .rows import (
    COLUMNS,
    JSONL,
    NONDETERMINISTIC,
    TABLE,
    RunRow,
    read_rows,
    read_table,
    write_table,
)
from .run import RunSpec, execute_run, run_scenario
from .runner import MANIFEST, CampaignResult, run_campaign
from .spec import (
    DEFAULT_MAX_RUNS,
    HEALTH_MODES,
    Campaign,
    builtin_campaigns,
    load_campaign,
    parse_campaign,
)
from .summary import (
    DelayCurve,
    FaultSetErrors,
    errors_by_fault_set,
    fault_set_order,
    success_by_delay,
    summarize,
)

__all__ = [
    "COLUMNS",
    "HEALTH_MODES",
    "DEFAULT_MAX_RUNS",
    "JSONL",
    "MANIFEST",
    "NONDETERMINISTIC",
    "TABLE",
    "RunRow",
    "RunSpec",
    "Campaign",
    "CampaignResult",
    "DelayCurve",
    "FaultSetErrors",
    "builtin_campaigns",
    "load_campaign",
    "parse_campaign",
    "run_scenario",
    "execute_run",
    "perturb_vehicle",
    "run_campaign",
    "read_rows",
    "read_table",
    "write_table",
    "summarize",
    "errors_by_fault_set",
    "fault_set_order",
    "success_by_delay",
]
