"""Fault detection from the motor current: signatures, delays, false alarms, ROC.

``python analysis/fault_detection.py [OUT]``

Writes figures and tables into OUT (default ``out/analysis/detection``); ``--quick`` for the
short version (about 30 s instead of about 80 s). The study itself is
:mod:`auvctl.studies.detection`.
"""

from __future__ import annotations

import sys

from auvctl.studies import detection
from auvctl.studies._script import run_script


def main(argv: list[str] | None = None) -> int:
    """Run the study from the command line."""
    return run_script(detection, argv)


if __name__ == "__main__":
    sys.exit(main())
