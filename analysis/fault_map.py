"""Study fault map: see :mod:`auvctl.studies.fault_map`.

``python analysis/fault_map.py [OUT]``

Writes figures and tables into OUT (default ``out/analysis/fault_map``); ``--quick`` for the
short version. The study itself is :mod:`auvctl.studies.fault_map`.
"""

from __future__ import annotations

import sys

from auvctl.studies import fault_map
from auvctl.studies._script import run_script


def main(argv: list[str] | None = None) -> int:
    """Run the study from the command line."""
    return run_script(fault_map, argv)


if __name__ == "__main__":
    sys.exit(main())
