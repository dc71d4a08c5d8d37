"""A fuzz harness for the readers (issue 21): any text, bytes or workbook gives
either a record or a one-line DataFileError, never another exception (nor a
fault that the readers' guard turned into one)."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from epply_pde import datafiles as df

SETTINGS = settings(
    max_examples=40, deadline=None, derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)  # fmt: skip

# pieces of what exports hold, so that the fuzz reaches deep into the parser
TOKENS = [
    "0", "1", "2.5", "-0,5", "1,234", "1.234,5", "12 345", "1e3", "1e999", "nan", "inf",
    "-", ".", ",", ";", "\t", " ", "  ", "\n", "\r\n", "\r", "\n\n", '"', '"1,5"',
    "#", "[step]", "[File Parameters]", "[Pa]", "(1/s)", "[s]", "[%]", "Pa", "1/s",
    "rate", "Shear rate", "stress", "Stress", "time", "Step time", "G'", "G''",
    "Storage modulus", "Loss modulus", "Angular frequency", "Frequency [Hz]",
    "strain", "Compliance", "Relaxation Modulus", "sample", "Action Name",
    "Result:", "Test:", "Interval and data points:", "Interval data:",
    "Résultat:", "Intervalle et points de données:", "3 (invalid)", "Trios version",
    "Creep - 1", "Step name", "direction", "+", "(-,+)", "µ", "°C", "\x00", "\ufeff",
]  # fmt: skip
READERS = [
    lambda p: df.read_flow_curve(p),
    lambda p: df.read_flow_curve(p, positive=False, step=1),
    lambda p: df.read_saos(p),
    lambda p: df.read_relaxation(p),
    lambda p: df.read_startup(p, rate=1.0),
    lambda p: df.read_creep(p, stress="2 Pa"),
    lambda p: df.read_creep(p),
    lambda p: df.read_probe(p),
    lambda p: df.steps(p),
    lambda p: df.curves(p, "saos"),
]


def read_everything(path) -> None:
    for read in READERS:
        try:
            out = read(path)
        except df.DataFileError as err:
            assert "\n" not in str(err), str(err)
            # the readers' guard turns a fault into a refusal; the fuzz wants none
            assert "fault of epply-pde's reader" not in str(err), str(err)
            continue
        if isinstance(out, df.FlowCurveData):
            assert len(out.rates) == len(out.lines) == len(out.stress)
            assert len(out.lines) + len(out.dropped_lines) == out.rows_read
        if hasattr(out, "lines") and not isinstance(out, df.ProbeData):
            assert len(out.lines) + len(out.dropped_lines) == out.rows_read


@SETTINGS
@given(
    st.lists(st.sampled_from(TOKENS), max_size=60), st.sampled_from(["utf-8", "utf-16"])
)
def test_any_text(tmp_path, tokens, encoding):
    p = tmp_path / "f.txt"
    p.write_bytes("".join(tokens).encode(encoding, "surrogatepass"))
    read_everything(p)


HEADERS = ["rate", "Shear rate", "stress", "Stress", "Step time", "time", "G'", "G''",
           "Storage modulus", "Loss modulus", "Angular frequency", "Frequency",
           "Strain", "Compliance", "Relaxation Modulus", "sample", "Action Name",
           "Point No.", "Interval data:", "Status", "direction",
           "Temperature"]  # fmt: skip
UNITS = ["[1/s]", "1/s", "[Pa]", "Pa", "kPa", "MPa", "[s]", "min", "%", "[%]", "Hz",
         "rad/s", "[rad/s]", "1/MPa", "", "°C", "(Pa)", "[mPa·s]", "s-¹"]  # fmt: skip
PREAMBLE = ["[File Parameters]", "Trios version\t0.0.0.00000", "[step]", "Creep - 1",
            "Result:\tR 1", "Interval and data points:\t1\t4", "Stress\t12 Pa",
            "Résultat:\tR 2", "Filename\tx.tri", "# a comment", ""]  # fmt: skip
WORDS = ["", "", "n/a", "12 (invalid)", "Dy_auto", "1,234", "1.234,5", "nan", "-"]


@st.composite
def number(draw):
    x = draw(st.floats(-1e5, 1e5, allow_nan=False) | st.integers(-100, 10**6))
    text = draw(st.sampled_from(["{:g}", "{!r}", "{:.3f}", "{:.4e}"])).format(x)
    return text.replace(".", ",") if draw(st.booleans()) else text


@st.composite
def tables(draw):
    """A table as exports write them: title and metadata lines, a header, a units
    row, rows of numbers with empty cells, words and junk lines among them."""
    sep = draw(st.sampled_from([",", ";", "\t", "   "]))
    width = draw(st.integers(1, 4))
    lines = draw(st.lists(st.sampled_from(PREAMBLE), max_size=4))
    lines.append(sep.join(draw(st.lists(st.sampled_from(HEADERS), min_size=width,
                                        max_size=width))))  # fmt: skip
    if draw(st.booleans()):
        lines.append(sep.join(draw(st.lists(st.sampled_from(UNITS), min_size=width,
                                            max_size=width))))  # fmt: skip
    cell = st.one_of(number(), number(), number(), st.sampled_from(WORDS))
    for _ in range(draw(st.integers(0, 10))):
        n = draw(st.sampled_from([width] * 4 + [width - 1, width + 1]))
        cells = draw(st.lists(cell, min_size=n, max_size=n))
        lines.append(sep.join(cells))
        if draw(st.integers(0, 9)) == 0:
            lines.append(draw(st.sampled_from(PREAMBLE + HEADERS)))
    return "\n".join(lines) + draw(st.sampled_from(["", "\n"]))


def outcome(read, p):
    try:
        return read(p)
    except df.DataFileError as err:
        return str(err)


@st.composite
def clean_tables(draw):
    """Runs of clean numbers (one decimal mark, one width) broken here and there
    by what exports hold: an empty cell, a word, a blank or comment line, a
    wider row, a repeated header."""
    sep = draw(st.sampled_from([",", ";", "\t", "  "]))
    mark = draw(st.sampled_from([".", ","] if sep != "," else ["."]))
    width = draw(st.integers(1, 3))
    head = sep.join(["rate", "stress", "time"][:width])
    lines = [head]
    for _ in range(draw(st.integers(3, 25))):
        x = draw(st.lists(st.floats(-1e4, 1e4, allow_nan=False), min_size=width,
                          max_size=width))  # fmt: skip
        fmt = draw(st.sampled_from(["{!r}", "{:g}", "{:.2e}", "{:.0f}"]))
        lines.append(sep.join(fmt.format(v).replace(".", mark) for v in x))
        if draw(st.integers(0, 6)) == 0:
            junk = ["", "# c", head, sep.join(["1"] * (width + 1)), "1" + sep, "x"]
            lines.append(draw(st.sampled_from(junk)))
    return "\n".join(lines) + "\n"


@settings(SETTINGS, max_examples=60)
@given(clean_tables())
def test_the_fast_path_agrees_with_the_careful_one(tmp_path, monkeypatch, text):
    """Run for runs of two rows, the fast path gives what the careful path
    gives: the same values, lines, dropped rows, or the same refusal."""
    from epply_pde.datafiles import fast

    p = tmp_path / "c.txt"
    p.write_text(text)
    monkeypatch.setattr(fast, "MIN_RUN", 2)
    quick = [outcome(r, p) for r in READERS[:2]]
    monkeypatch.setattr(fast, "MIN_RUN", 10**9)
    careful = [outcome(r, p) for r in READERS[:2]]
    assert_same(quick, careful)


def assert_same(quick, careful) -> None:
    for a, b in zip(quick, careful):
        assert type(a) is type(b)
        if isinstance(a, str):
            assert a == b
        else:
            assert a.lines == b.lines and a.dropped_rows() == b.dropped_rows()
            for name in (
                "rates",
                "stress",
                "omega",
                "storage",
                "loss",
                "times",
                "values",
            ):
                if hasattr(a, name):
                    assert np.array_equal(getattr(a, name), getattr(b, name))


@settings(SETTINGS, max_examples=60)
@given(tables())
def test_structured_tables(tmp_path, monkeypatch, text):
    """Tables as exports write them: a record or a one-line refusal, and the fast
    path (here for runs of two rows) gives what the careful path gives."""
    from epply_pde.datafiles import fast

    p = tmp_path / "t.txt"
    p.write_text(text)
    read_everything(p)
    monkeypatch.setattr(fast, "MIN_RUN", 2)
    quick = [outcome(r, p) for r in READERS[:4]]
    monkeypatch.setattr(fast, "MIN_RUN", 10**9)
    careful = [outcome(r, p) for r in READERS[:4]]
    assert_same(quick, careful)


@settings(SETTINGS, max_examples=30)
@given(st.binary(max_size=400))
def test_any_bytes(tmp_path, data):
    p = tmp_path / "f.csv"
    p.write_bytes(data)
    read_everything(p)


CELLS = st.one_of(
    st.none(), st.floats(allow_nan=True, allow_infinity=True), st.integers(-5, 10**6),
    st.sampled_from(["rate", "stress", "Stress [Pa]", "1/s", "[Pa]", "time", "G'",
                     "G''", "omega [rad/s]", "=A1*2", "=1/0", "note", "", "1,5",
                     "#DIV/0!"]),
)  # fmt: skip


@settings(SETTINGS, max_examples=12)
@given(st.lists(st.lists(CELLS, max_size=5), max_size=8), st.booleans())
def test_any_workbook(tmp_path, rows, two_sheets):
    openpyxl = pytest.importorskip("openpyxl")
    book = openpyxl.Workbook()
    sheets = [book.active] + ([book.create_sheet("B")] if two_sheets else [])
    for sheet in sheets:
        for row in rows:
            sheet.append([None if isinstance(c, float) and not np.isfinite(c) else c
                          for c in row])  # fmt: skip
    p = tmp_path / "f.xlsx"
    book.save(p)
    read_everything(p)
