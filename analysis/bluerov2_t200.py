"""The BlueROV2 Heavy on identified T200 thrusters at 16 V, commanded in PWM.

``python analysis/bluerov2_t200.py [OUT]``

Writes figures and tables into OUT (default ``out/analysis/bluerov2_t200``); ``--quick``
flies the first 60 s of each mission (about 10 s instead of about 30 s). The study itself
is :mod:`auvctl.studies.bluerov2_t200`.
"""

from __future__ import annotations

import sys

from auvctl.studies import bluerov2_t200
from auvctl.studies._script import run_script


def main(argv: list[str] | None = None) -> int:
    """Run the study from the command line."""
    return run_script(bluerov2_t200, argv)


if __name__ == "__main__":
    sys.exit(main())
