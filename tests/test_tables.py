"""``auvctl.tables.Table``: cell formatting, JSON records, CSV round trip, captions and notes."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from auvctl.exceptions import InputError
from auvctl.tables import Table, format_value, pole_pair


def _table() -> Table:
    return Table(
        ("pole_1_s", "tau_s", "zeta", "count", "stable", "dof"),
        [(complex(-0.5, 2.0), np.inf, np.nan, np.int64(3), np.bool_(True), "roll"),
         (complex(-0.25, 0.0), 4.0, None, 0, False, "surge")],
        "Poles & <modes>",
        name="poles",
        notes=("tau = -1/Re(pole); inf for an integrator.", "zeta empty: no oscillation."),
    )


@pytest.mark.parametrize("value, text", [
    (complex(-0.5, 2.0), "-0.5 + 2j"),
    (np.complex128(-1.0, -0.125), "-1 - 0.125j"),
    (complex(-0.25, 0.0), "-0.25"),  # a real pole shows no imaginary part
    (np.inf, "inf"),
    (-np.inf, "-inf"),
    (np.nan, "—"),
    (None, "—"),
    (True, "yes"),
    (np.bool_(False), "no"),
    (np.int64(12345678), "12345678"),  # integers in full, not to 4 digits
    (-0.0, "0"),
    (np.float64(1 / 3), "0.3333"),
    ([complex(-1, 1), 2.5], "-1 + 1j, 2.5"),
    ("surge", "surge"),
])
def test_format_value(value, text):
    assert format_value(value) == text


def test_records_are_json_ready():
    rec = _table().records()
    assert rec[0]["pole_1_s"] == [-0.5, 2.0] == pole_pair(complex(-0.5, 2.0))
    assert rec[0]["tau_s"] is None and rec[0]["zeta"] is None  # inf and NaN -> null
    assert rec[0]["count"] == 3 and type(rec[0]["count"]) is int
    assert rec[0]["stable"] is True
    d = json.loads(json.dumps(_table().to_json(), allow_nan=False))
    assert set(d) == {"title", "columns", "rows", "notes"}  # the keys of linearize --json
    assert d["title"] == "Poles & <modes>" and len(d["notes"]) == 2
    assert d["rows"][1] == {"pole_1_s": [-0.25, 0.0], "tau_s": 4.0, "zeta": None,
                            "count": 0, "stable": False, "dof": "surge"}


def test_csv_round_trip_is_exact(tmp_path):
    # Values that 9 significant digits would not reproduce exactly.
    values = [1 / 3, np.float64(np.pi) * 1e-7, 123456789.123456789, -2.0 ** -40]
    poles = [complex(-1 / 3, 2 / 7), complex(-1e-12, 0.0)]
    t = Table(["x", "pole", "n", "missing"],
              [[v, p, k, None] for k, (v, p) in enumerate(zip(values, poles * 2, strict=True))])
    with open(t.to_csv(tmp_path / "t.csv"), newline="") as fh:
        header, *rows = list(csv.reader(fh))
    assert header == ["x", "pole", "n", "missing"]
    assert [float(r[0]) for r in rows] == [float(v) for v in values]
    assert [complex(r[1]) for r in rows] == poles * 2
    assert [int(r[2]) for r in rows] == [0, 1, 2, 3]
    assert all(r[3] == "" for r in rows)
    # inf and NaN are written so that float() reads them back.
    path = Table(["v"], [[np.inf], [np.nan]]).to_csv(tmp_path / "u.csv")
    got = [float(line) for line in path.read_text().split()[1:]]
    assert got[0] == math.inf and math.isnan(got[1])


def test_markdown_and_html_show_caption_and_notes():
    t = _table()
    md = t.to_markdown()
    assert md.startswith("**Poles & <modes>**\n\n| pole_1_s |")
    assert "| -0.5 + 2j | inf | — | 3 | yes | roll |" in md
    assert "| -0.25 | 4 | — | 0 | no | surge |" in md  # NaN and None alike
    assert md.rstrip().endswith("- zeta empty: no oscillation.")
    page = t.to_html()
    assert "<caption>Poles &amp; &lt;modes&gt;" in page
    assert '<span class="note">tau = -1/Re(pole); inf for an integrator.</span>' in page
    assert "<td>—</td>" in page and "<th>pole_1_s</th>" in page
    # text columns are marked for left alignment, numeric ones (blanks allowed) are not
    assert '<th class="text">dof</th>' in page and '<td class="text">roll</td>' in page
    assert "<th>tau_s</th>" in page
    rst = t.to_rst()
    assert rst.startswith(".. list-table:: Poles & <modes>\n   :header-rows: 1")
    assert "   * - -0.5 + 2j\n     - inf" in rst


def test_write_uses_the_name_and_save_the_stem(tmp_path):
    t = _table()
    csv_path, md_path = t.write(tmp_path)
    assert (csv_path.name, md_path.name) == ("poles.csv", "poles.md")
    assert md_path.read_text() == t.to_markdown()
    assert [p.name for p in t.save(tmp_path / "margins_h0.1")] == ["margins_h0.1.csv",
                                                                    "margins_h0.1.md"]
    with pytest.raises(InputError, match="name"):
        Table(["a"], [[1]]).write(tmp_path)


def test_positional_signature_and_rows():
    t = Table(["a [m]", "b [-]"], caption="c")
    t.add_row([1.0, "x"])
    assert (t.columns, t.rows, t.caption, t.name, t.notes) == (
        ["a [m]", "b [-]"], [[1.0, "x"]], "c", "", ())
    assert t.column("b [-]") == ["x"]
    with pytest.raises(ValueError, match="expected 2"):
        t.add_row([1.0])
    with pytest.raises(ValueError, match="row 0 has 1 cells"):
        Table(["a", "b"], [[1]])
    with pytest.raises(TypeError):
        Table(["a"], [], "c", "name")  # name and notes are keyword-only
    with pytest.raises(InputError, match="sequence of strings"):
        Table(["a"], notes="one note")
