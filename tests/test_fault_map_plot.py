"""The fault map's heat map (auvctl.plotting.fault_tolerance.fault_map_plot).

Its cell texts are left out of the layout (``in_layout=False``): each is centred in its
cell, inside the axes, so it cannot move the layout or the saved figure's tight bounding
box, and leaving hundreds of them out makes the figure quicker to lay out and save. These
tests check that the claim holds: the bounding box with the texts in the layout is the
same, on the full map of the BlueROV2 Heavy (36 fault sets) and on a narrow one.
"""

from __future__ import annotations

import itertools
from unittest import mock

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.axes import Axes  # noqa: E402

from auvctl.plotting.fault_tolerance import fault_map_plot  # noqa: E402


def _rows(sets, strategies, seed=0):
    rng = np.random.default_rng(seed)
    rows = []
    for k, (fs, s) in enumerate(itertools.product(sets, strategies)):
        status = "not applicable" if k % 11 == 5 else "ok"
        rows.append({"fault_set": fs, "strategy": s, "status": status,
                     "max_cross_track_m": float(10 ** rng.uniform(-5, 1.5)),
                     "final_position_error_m": float(10 ** rng.uniform(-5, 1.5)),
                     "max_heading_deviation_rad": float(10 ** rng.uniform(-5, 0.5)),
                     "heading_verdict": "not controlled" if k % 7 == 3 else "controlled",
                     "path_kept": bool(k % 3), "success": bool(k % 2),
                     "finish_time_s": 400.0, "offset_heading_change_rad": 0.1,
                     "offset_heading_follow_rad": 0.01})
    return rows


names = [f"T{i}" for i in range(1, 9)]
FULL = names + ["+".join(c) for c in itertools.combinations(names, 2)]


@pytest.mark.parametrize(("sets", "strategies"), [
    (FULL, ["pinv", "qp", "position-first", "heading-first", "fault-aware", "lqr"]),
    (["T1", "T1+T4"], ["pinv", "fault-aware"]),
], ids=["bluerov2-full", "narrow"])
def test_cell_texts_out_of_layout_do_not_move_the_saved_box(sets, strategies):
    rows = _rows(sets, strategies)
    rows = [r for r in rows if not (r["fault_set"] == sets[-1] and r["strategy"] == "pinv")]
    fig = fault_map_plot(rows, strategies, title="map")
    cells = [t for ax in fig.axes for t in ax.texts]
    # every value, "not run", "n.a." and "n.c." cell of the three metric panels, and the
    # outcome panel's
    assert len(cells) == 4 * len(sets) * len(strategies)
    assert not any(t.get_in_layout() for t in cells)
    renderer = fig.canvas.get_renderer()
    out = fig.get_tightbbox(renderer)
    positions = [ax.get_position().extents for ax in fig.axes]
    # The same figure with every cell text in the layout (Axes.text without in_layout).
    text = Axes.text

    def text_in_layout(self, *args, in_layout=True, **kwargs):
        return text(self, *args, **kwargs)

    with mock.patch.object(Axes, "text", text_in_layout):
        ref = fault_map_plot(rows, strategies, title="map")
    assert all(t.get_in_layout() for ax in ref.axes for t in ax.texts)
    inside = ref.get_tightbbox(ref.canvas.get_renderer())
    # Same layout and box to rounding of the text extents (1e-9 in, 1e-12 of the figure):
    # the texts lie inside their axes.
    np.testing.assert_allclose(out.extents, inside.extents, atol=1e-9)
    np.testing.assert_allclose([ax.get_position().extents for ax in ref.axes], positions,
                               atol=1e-12)
    plt.close(ref)
    plt.close(fig)
