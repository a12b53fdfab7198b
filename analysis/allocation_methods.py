"""Allocation methods of the literature compared (open and closed loop).

``python analysis/allocation_methods.py [OUT] [--quick] [--overwrite]``

Writes figures and tables into OUT (default ``out/analysis/allocation_methods``). The study
itself is :mod:`auvctl.studies.allocation_methods`.
"""

from __future__ import annotations

import sys

from auvctl.studies import allocation_methods
from auvctl.studies._script import run_script


def main(argv: list[str] | None = None) -> int:
    """Run the study from the command line."""
    return run_script(allocation_methods, argv)


if __name__ == "__main__":
    sys.exit(main())
