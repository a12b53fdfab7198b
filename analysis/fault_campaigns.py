"""Fault campaigns over the paper's mission: fault sets, times, delays, detector.

``python analysis/fault_campaigns.py [OUT]``

Runs the built-in campaigns horizontal-faults, detection-delay and detector-closed-loop
(268 runs, about 3 minutes on 2 cores; ``--quick``: 36 runs) and writes their tables and
figures into OUT (default ``out/analysis/campaign``). The study itself is
:mod:`auvctl.studies.campaign`; the timing benchmark is ``analysis/bench_campaign.py``.
"""

from __future__ import annotations

import sys

from auvctl.studies import campaign
from auvctl.studies._script import run_script


def main(argv: list[str] | None = None) -> int:
    """Run the study from the command line."""
    return run_script(campaign, argv)


if __name__ == "__main__":
    sys.exit(main())
