"""The fast path for long runs of clean numeric rows gives what the careful path
gives: the same floats bit for bit, the same lines, drops and refusals."""

import numpy as np
import pytest

from epply_pde import datafiles as df
from epply_pde.datafiles import fast
from epply_pde.datafiles.fast import Block
from epply_pde.datafiles.text import scan

N = 1200  # rows: above fast.MIN_RUN


def numbers(seed=0):
    rng = np.random.default_rng(seed)
    rates = np.geomspace(1e-3, 1e3, N) * (1 + 0.01 * rng.random(N))
    return rates, 10 ** rng.uniform(-3, 4, N)


def body(fmt, sep, mark=".", end="\n"):
    rates, stress = numbers()
    rows = [f"{fmt % a}{sep}{fmt % b}" for a, b in zip(rates, stress)]
    if mark == ",":
        rows = [r.replace(".", ",") for r in rows]
    return rows


def same_tables(p, block=True):
    a, b = df.read_table(p), df.read_table(p, fast_path=False)
    assert block == any(isinstance(x, Block) for s in a.sections for x in s.rows.parts)
    assert not any(isinstance(x, Block) for s in b.sections for x in s.rows.parts)
    assert (a.decimal, a.delimiter, len(a.sections)) == (
        b.decimal,
        b.delimiter,
        len(b.sections),
    )
    for s, t in zip(a.sections, b.sections):
        assert [c.header for c in s.columns] == [c.header for c in t.columns]
        assert np.array_equal(s.lines, t.lines) and s.skipped == t.skipped
        idx = np.arange(len(s.rows))
        for j in range(len(s.columns)):
            (v, st), (w, su) = (
                s.rows.numbers(j, idx, s.number),
                t.rows.numbers(j, idx, t.number),
            )
            assert np.array_equal(st, su) and np.array_equal(v, w, equal_nan=True)
    return a


@pytest.mark.parametrize(
    "name, head, sep, rows, end",
    [
        ("comma.csv", "rate [1/s],stress [Pa]", ",", body("%.17g", ","), "\n"),
        ("semi.csv", "rate [1/s];stress [Pa];", ";",
         [r + ";" for r in body("%.6g", ";", ",")], "\n"),
        ("tab.txt", "rate\tstress", "\t", body("%.8e", "\t"), "\r\n"),
        ("space.txt", "rate  stress", "   ", body("%.5f", "   "), "\n"),
        ("cr.txt", "rate;stress", ";", body("%.4g", ";", ","), "\r"),
    ],
)  # fmt: skip
def test_fast_and_careful_paths_agree(
    tmp_path, monkeypatch, name, head, sep, rows, end
):
    """Decimal marks, delimiters, trailing delimiters, line ends, a blank line,
    a comment and an empty cell: the C reader's floats equal the careful
    parser's, bit for bit (both correctly rounded)."""
    rows = list(rows)
    rows[500] = rows[500].split(sep)[0] + sep.strip()  # an empty stress cell
    text = end.join([head, *rows[:300], "", "# a comment", *rows[300:]]) + end
    p = tmp_path / name
    p.write_text(text)
    same_tables(p)
    got = df.read_flow_curve(p)
    monkeypatch.setattr(fast, "MIN_RUN", 10**9)
    want = df.read_flow_curve(p)
    assert np.array_equal(got.rates, want.rates) and np.array_equal(
        got.stress, want.stress
    )
    assert got.lines == want.lines and got.dropped_rows() == want.dropped_rows()


def test_a_run_read_with_another_mark_than_the_files_goes_back(tmp_path):
    """'1,234' alone could be either; a later '0.5' shows the file's point, so the
    run's commas group thousands (1234), as on the careful path."""
    rows = [f"{k + 1};{1 + k % 999},{k % 1000:03d}" for k in range(N)]
    p = tmp_path / "g.csv"
    text = "\n".join(["n;stress", *rows, "", "n;stress", "1;0.5"]) + "\n"
    p.write_text(text)
    assert any(isinstance(x, Block) for x in scan(text, ";"))  # read at once, then
    a = same_tables(p, block=False)  # read again: its commas are not decimal
    assert a.decimal == "." and a.sections[0].rows[1][1] == "2,001"
    c = df.read_flow_curve(p, rate_column=1, stress_column=2, step=1)
    assert c.stress[1] == 2001


@pytest.mark.parametrize(
    "rows, message",
    [
        ([*(f"{k};{k},5" for k in range(N)), "1;0.5"],
         r"mixes decimal points \(line 1202: '0.5'\) and decimal commas "
         r"\(line 2: '0,5'\)"),
        ([*(f"{k};{k}" for k in range(N)), "1;1e999"], r"line 1202: stress .* 1e999"),
        ([*(f"{k};{k}" for k in range(N)), "1;12,34.5"], r"line 1202: .* '12,34.5'"),
    ],
)  # fmt: skip
def test_refusals_name_the_same_line_on_both_paths(
    tmp_path, monkeypatch, rows, message
):
    p = tmp_path / "r.csv"
    p.write_text("\n".join(["rate;stress", *rows]) + "\n")
    with pytest.raises(df.DataFileError, match=message) as fast_err:
        df.read_flow_curve(p, positive=False)
    monkeypatch.setattr(fast, "MIN_RUN", 10**9)
    with pytest.raises(df.DataFileError) as careful_err:
        df.read_flow_curve(p, positive=False)
    assert str(fast_err.value) == str(careful_err.value)


@pytest.mark.slow
def test_a_million_rows(tmp_path):
    """1e6 rows of a clean CSV: every value read, every line numbered (the time
    and memory are the benchmark's: benchmarks/read_speed.py)."""
    n = 1_000_000
    rates = np.geomspace(1e-3, 1e3, n)
    p = tmp_path / "big.csv"
    with open(p, "w") as f:
        f.write("Shear rate [1/s],Stress [Pa]\n")
        np.savetxt(f, np.column_stack([rates, 2 * rates]), fmt="%.17g", delimiter=",")
    c = df.read_flow_curve(p)
    assert np.array_equal(c.rates, rates) and np.array_equal(c.stress, 2 * rates)
    assert c.lines[0] == 2 and c.lines[-1] == n + 1 and c.rows_read == n
