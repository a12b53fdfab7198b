"""Study fault tolerance: see :mod:`auvctl.studies.fault_tolerance`.

``python analysis/fault_tolerance.py [OUT]``

Writes figures and tables into OUT (default ``out/analysis/fault_tolerance``); ``--quick`` for the
short version. The study itself is :mod:`auvctl.studies.fault_tolerance`.
"""

from __future__ import annotations

import sys

from auvctl.studies import fault_tolerance
from auvctl.studies._script import run_script


def main(argv: list[str] | None = None) -> int:
    """Run the study from the command line."""
    return run_script(fault_tolerance, argv)


if __name__ == "__main__":
    sys.exit(main())
