"""Reading measured tables: formats, units, curve selection and one-line errors."""

import csv
from pathlib import Path

import numpy as np
import pytest

from epply_pde import datafiles as df

DATA = Path(__file__).parent.parent / "examples" / "data"
CARBOPOL = DATA / "carbopol_glycerin_flow_curves.csv"
FOAM = DATA / "shaving_foam_relaxation.tsv"


def write(tmp_path, name, text, encoding="utf-8"):
    p = tmp_path / name
    p.write_text(text, encoding=encoding)
    return p


# ------------------------------------------------------------------ real files


def test_carbopol_curves_and_values():
    assert df.curves(CARBOPOL) == ["T_20", "T_30", "T_40"]
    with open(CARBOPOL) as f:
        rows = [r for r in csv.DictReader(f) if r["sample_id"] == "T_30"]
    c = df.read_flow_curve(CARBOPOL, sample="T_30")
    assert c.sample == "T_30" and len(c.rates) == 51 == len(rows)
    assert np.array_equal(c.rates, [float(r["shear_rate_1/s"]) for r in rows])
    assert np.array_equal(c.stress, [float(r["stress_Pa"]) for r in rows])
    assert c.units == ("1/s", "Pa") and c.assumed_units == ()
    assert c.lines[0] == 53  # header, 51 rows of T_20, then T_30


def test_foam_relaxation_modulus_in_si_assumed():
    r = df.read_relaxation(FOAM)
    assert r.kind == "modulus" and len(r.times) == 1692
    assert r.times[0] == 0.40226 and r.values[0] == 175.18
    assert r.times[-1] == 1399.3 and r.values[-1] == 4.5452
    assert r.columns == ("Time", "Relaxation Modulus")
    assert r.assumed_units == ("time", "modulus")  # the file gives no units


# -------------------------------------------------------------------- formats


def test_units_in_brackets_parentheses_and_suffixes(tmp_path):
    p = write(
        tmp_path, "a.csv",
        "Shear rate (1/min),Stress [kPa]\n60,0.0123\n600,0.0201\n6000,0.0405\n",
    )  # fmt: skip
    c = df.read_flow_curve(p)
    assert np.allclose(c.rates, [1, 10, 100])
    assert np.allclose(c.stress, [12.3, 20.1, 40.5])
    assert c.units == ("1/min", "kPa")
    p = write(tmp_path, "b.csv", "time_min,stress_mPa\n1,5000\n2,4000\n")
    r = df.read_relaxation(p)
    assert r.kind == "stress"
    assert np.allclose(r.times, [60, 120]) and np.allclose(r.values, [5, 4])
    # MPa and mPa differ by case; a lower-case "mpa" is ambiguous
    p = write(tmp_path, "c.csv", "gamma_dot [s^-1],sigma [MPa]\n1,2e-6\n2,3e-6\n")
    assert np.allclose(df.read_flow_curve(p).stress, [2, 3])
    p = write(tmp_path, "d.csv", "rate_1/s,stress_mpa\n1,2\n2,3\n")
    with pytest.raises(df.DataFileError, match=r"ambiguous: mPa .* or MPa"):
        df.read_flow_curve(p)


def test_whitespace_table_with_comments_and_multiword_header(tmp_path):
    p = write(
        tmp_path, "w.txt",
        "# exported by hand\n# second comment\n"
        "Shear rate [1/s]    Shear stress [Pa]\n"
        "0.1   5.0\n1     8.0\n10    20.0\n",
    )  # fmt: skip
    c = df.read_flow_curve(p)
    assert c.columns == ("Shear rate [1/s]", "Shear stress [Pa]")
    assert np.allclose(c.rates, [0.1, 1, 10]) and np.allclose(c.stress, [5, 8, 20])


TRIOS = """Filename\tcarbopol.tri
Instrument serial number\t4010-1234
Instrument name\tDiscovery HR-3
operator\tsomeone
rundate\t1/2/2025
Sample name\tCarbopol 0.2 wt%

[step]
Flow sweep - 1
Point No.\tStep time\tShear rate\tStress\tViscosity\tTemperature
\ts\t1/s\tkPa\tPa.s\t°C
1\t10.2\t0.01\t0.0123\t1.23\t25.0
2\t20.4\t0.1\t0.0201\t0.201\t25.0
3\t30.6\t1\t0.0405\t0.0405\t25.0

[step]
Flow sweep - 2
Point No.\tStep time\tShear rate\tStress\tViscosity\tTemperature
\ts\t1/s\tkPa\tPa.s\t°C
1\t10.2\t10\t0.101\t0.0101\t25.0
2\t20.4\t1\t0.0400\t0.040\t25.0
"""


def test_trios_steps_units_row_and_selection(tmp_path):
    p = write(tmp_path, "trios.txt", TRIOS)
    assert df.curves(p) == ["Flow sweep - 1", "Flow sweep - 2"]
    message = r"holds 2 flow curve steps \(1 'Flow sweep - 1', 2 'Flow sweep - 2'\)"
    with pytest.raises(df.DataFileError, match=message + r".*--step N or NAME"):
        df.read_flow_curve(p)
    assert df.read_flow_curve(p, step=2).lines == (20, 21)
    assert df.read_flow_curve(p, step="Flow sweep - 2").step_index == 2
    c = df.read_flow_curve(p, sample="Flow sweep - 2")
    assert c.columns == ("Shear rate [1/s]", "Stress [kPa]")
    assert np.allclose(c.rates, [10, 1]) and np.allclose(c.stress, [101, 40])
    assert c.lines == (20, 21)  # the file lines of the two rows


def test_trios_lims_variables_and_data_point_rows(tmp_path):
    p = write(
        tmp_path, "lims.txt",
        "Filename\tx.tri\n\n[step]\nStep name\tStress relaxation (25 °C)\n"
        "Number of points\t3\n"
        "Variables\tStep time\tStress\tStrain\n"
        "\ts\tPa\t%\n"
        "Data point\t0.5\t12.0\t1.0\n"
        "Data point\t5\t10.0\t1.0\n"
        "Data point\t50\t7.5\t1.0\n",
    )  # fmt: skip
    r = df.read_relaxation(p)
    assert r.sample == "Stress relaxation (25 °C)" and r.kind == "stress"
    assert np.allclose(r.times, [0.5, 5, 50]) and np.allclose(r.values, [12, 10, 7.5])


RHEOCOMPASS = (
    "Project:;Carbopol\nTest:;Relaxation\nResult:;Relaxation 1\n"
    "Interval and data points:;1;4\n"
    "Interval data:;Point No.;Time;Interval Time;Shear Strain;Shear Stress;"
    "Relaxation Modulus\n"
    ";;;;;;\n"
    ";;[s];[s];[%];[Pa];[Pa]\n"
    ";1;100,0;0,0;;50,0;\n"
    ";2;100,5;0,5;1;40,5;4050\n"
    ";3;105,0;5,0;1;33,0;3300\n"
    ";4;150,0;50,0;1;20,25;2025\n"
)


def test_rheocompass_semicolons_decimal_commas_and_empty_cells(tmp_path):
    p = write(tmp_path, "rc.csv", RHEOCOMPASS)
    t = df.read_table(p)
    assert t.delimiter == ";" and t.decimal == ","
    r = df.read_relaxation(p)
    # "Interval Time" (since the step) wins over the instrument clock "Time"; the
    # first row has an empty modulus (the step itself) and is skipped
    assert r.columns == ("Interval Time [s]", "Relaxation Modulus [Pa]")
    assert np.allclose(r.times, [0.5, 5, 50])
    assert np.allclose(r.values, [4050, 3300, 2025])
    assert r.dropped_lines == (8,)
    s = df.read_relaxation(p, value_column="Shear Stress", kind="stress")
    assert s.kind == "stress" and np.allclose(s.values, [40.5, 33, 20.25])
    assert s.dropped_lines == (8,)  # the step itself, at interval time 0


def test_columns_by_name_or_number_and_utf16(tmp_path):
    p = write(tmp_path, "n.tsv", "a\tb\tc\n1\t2\t3\n4\t5\t6\n7\t8\t9\n", "utf-16")
    c = df.read_flow_curve(p, rate_column="c", stress_column=2)
    assert np.allclose(c.rates, [3, 6, 9]) and np.allclose(c.stress, [2, 5, 8])
    assert c.assumed_units == ("rate", "stress")


def test_headerless_numbers_need_columns(tmp_path):
    p = write(tmp_path, "h.txt", "0.1 1.0\n1 2.0\n10 4.0\n")
    message = r"'column 1', 'column 2'.*--rate-column"
    with pytest.raises(df.DataFileError, match=message):
        df.read_flow_curve(p)
    c = df.read_flow_curve(p, rate_column=1, stress_column=2)
    assert np.allclose(c.stress, [1, 2, 4])


# ---------------------------------------------------------------- bad inputs


@pytest.mark.parametrize(
    "text, kwargs, message",
    [
        ("", {}, "is empty"),
        ("\n\n  \n", {}, "is empty"),
        ("rate,stress\n", {}, "has no data rows"),
        ("time,stress\n1,2\n", {}, "no shear rate column found; the columns are "
         "'time', 'stress'; name it with --rate-column"),
        ("rate,stress\n1,2\n2,3\n", {"stress_column": "sigma"},
         "no column 'sigma' for --stress-column; the columns are 'rate', 'stress'"),
        ("rate,stress\n1,2\n2,abc\n", {}, "line 3: stress .* 'abc' is not a number"),
        ("rate,stress\n1,2\n2,nan\n", {}, "line 3: stress .* is nan; give a finite"),
        ("rate,stress\n1,2\ninf,3\n", {}, "line 3: shear rate .* is inf"),
        ("rate,stress\n1,2\n-2,3\n3,4\n", {}, "line 3: shear rate -2 .* not positive"),
        ("rate,stress\n1,0\n2,3\n", {}, "line 2: stress 0 .*not positive.*log space"),
        ("rate [1/s],stress [s]\n1,2\n2,3\n", {},
         "column 'stress \\[s\\]' is used as the stress but its unit 's' is a time "
         "unit; give a stress unit"),
        ("rate [Hz],stress [Pa]\n1,2\n2,3\n", {}, "unit 'Hz' is a frequency unit"),
        ("rate,stress [psi]\n1,2\n2,3\n", {}, "unknown unit 'psi'.*known stress units"),
        ("rate,stress,shear stress\n1,2,3\n", {},
         "several stress columns \\('stress', 'shear stress'\\); choose one with "
         "--stress-column"),
        ("sample,rate,stress\na,1,2\nb,1,2\n", {},
         "holds 2 curves \\('a', 'b'\\); choose one with --sample"),
        ("sample,rate,stress\na,1,2\nb,1,2\n", {"sample": "c"},
         "no curve 'c'; the curves are 'a', 'b'"),
        ("rate,stress\n1,2\n2,3\n", {"rate_column": 1, "stress_column": "rate"},
         "the rate and stress columns are the same"),
    ],
)  # fmt: skip
def test_bad_flow_curve_files(tmp_path, text, kwargs, message):
    p = write(tmp_path, "bad.csv", text)
    with pytest.raises(df.DataFileError, match=message) as err:
        df.read_flow_curve(p, **kwargs)
    assert "\n" not in str(err.value) and str(p) in str(err.value)


@pytest.mark.parametrize(
    "text, kwargs, message",
    [
        ("time,G(t)\n1,5\n1,4\n", {}, "line 3: time 1 s is not after the previous 1 s"),
        ("time,G(t)\n2,5\n1,4\n", {}, "times must increase strictly"),
        ("time,G(t)\n-1,5\n1,4\n", {}, "line 2: time -1 .*counted from the step"),
        ("time,G(t)\n1,5\n0,4\n", {}, "line 3: time 0 s is not after"),
        ("time [Pa],G(t)\n1,5\n2,4\n", {}, "is a stress unit; give a time unit"),
        ("time,G(t) [s]\n1,5\n2,4\n", {}, "relaxation modulus but its unit 's'"),
        ("time,torque\n1,5\n2,4\n", {},
         "no relaxation modulus or stress column found; the columns are 'time', "
         "'torque'"),
        ("time,torque\n1,5\n2,4\n", {"value_column": "torque"},
         "cannot tell whether column 'torque' is a stress or a relaxation modulus; "
         "pass --kind"),
        ("time,stress\n1,5\n2,4\n", {"kind": "modulus"},
         "no relaxation modulus column found"),
        ("time,stress\n1,5\n2,4\n", {"kind": "strain"}, "kind='strain'"),
        ("time,stress\n1,-5\n2,4\n", {}, "line 2: stress -5 .*negate a \\(-,\\+\\)"),
    ],
)  # fmt: skip
def test_bad_relaxation_files(tmp_path, text, kwargs, message):
    p = write(tmp_path, "bad.csv", text)
    with pytest.raises(df.DataFileError, match=message) as err:
        df.read_relaxation(p, **kwargs)
    assert "\n" not in str(err.value)


def test_missing_folder_and_binary_files(tmp_path):
    with pytest.raises(df.DataFileError, match="no such file"):
        df.read_flow_curve(tmp_path / "nope.csv")
    with pytest.raises(df.DataFileError, match="is a folder"):
        df.read_flow_curve(tmp_path)
    p = tmp_path / "b.tri"
    p.write_bytes(b"\x00\x01\x02binary")
    with pytest.raises(df.DataFileError, match="binary file"):
        df.read_flow_curve(p)
    assert issubclass(df.DataFileError, ValueError)  # the CLI's one-line errors


# ------------------------------------------- rows and numbers (issue 13, class 1)
# One test per rule of the package docstring, each on a minimal file. Refused
# files raise DataFileError with one line naming the line and the fix.

RATES = [f"{10 ** (k / 3 - 2):.4g}" for k in range(12)]


def test_a_blank_line_inside_a_table_does_not_end_it(tmp_path):
    """The issue-13 file: 12 points with a blank line after the 8th (read: 8)."""
    rows = [f"{g},{5 + k}" for k, g in enumerate(RATES)]
    p = write(tmp_path, "b.csv", "\n".join(["rate,stress", *rows[:8], "", *rows[8:]]))
    c = df.read_flow_curve(p)
    assert len(c.rates) == 12 and np.allclose(c.stress, np.arange(5, 17))
    assert c.dropped_lines == () and c.lines[8] == 11  # line 10 is the blank one


def test_comment_lines_anywhere(tmp_path):
    p = write(tmp_path, "c.csv", "# top\nrate,stress\n1,2\n# mid\n  # indented\n2,3\n")
    c = df.read_flow_curve(p)
    assert np.allclose(c.stress, [2, 3]) and c.dropped_lines == ()


def test_quoted_cells_hold_the_delimiter(tmp_path):
    """A quoted "1,234.5" in a CSV is 1234.5 (it was misread before)."""
    p = write(tmp_path, "q.csv", 'rate,"stress"\n1,"1,234.5"\n"2","12,345,678.5"\n')
    c = df.read_flow_curve(p)
    assert np.array_equal(c.stress, [1234.5, 12345678.5])


def test_an_unquoted_thousands_separator_is_refused(tmp_path):
    p = write(tmp_path, "u.csv", "rate,stress\n1,234.5\n2,1,234.5\n")
    message = r"line 3 has 3 fields but the header names 2 columns.*quote the cells"
    with pytest.raises(df.DataFileError, match=message):
        df.read_flow_curve(p)


@pytest.mark.parametrize(
    "text",
    [
        "rate;stress\n0,5;12,25\n1,0;1,5e1\n",  # semicolons
        "rate\tstress\n0,5\t12,25\n1\t15\n",  # tabs
        "rate stress\n0,5 12,25\n1 15,0\n",  # spaces
    ],
)
def test_decimal_commas(tmp_path, text):
    p = write(tmp_path, "d.csv", text)
    assert df.read_table(p).decimal == ","
    assert np.allclose(df.read_flow_curve(p).stress, [12.25, 15])


@pytest.mark.parametrize(
    "text, stress",
    [
        ("rate;stress\n0,5;1.234,5\n1;12.345.678\n", [1234.5, 12345678]),
        ("rate;stress\n0,5;1 234,5\n1;12 345\n", [1234.5, 12345]),
        ("rate\tstress\n0.5\t1\u2009234.5\n1\t12\u202f345\n", [1234.5, 12345]),
        ("rate\tstress\n0.5\t1\u00a0234.5\n1\t2\n", [1234.5, 2]),
        ("rate;stress\n0.5;1'234.5\n1;12’345\n", [1234.5, 12345]),
        ('rate,stress\n0.5,"1,234,567.5"\n1,"1,234"\n', [1234567.5, 1234]),
    ],
)
def test_thousands_separators(tmp_path, text, stress):
    """Comma, point, space, no-break or thin space and apostrophe groupings."""
    p = write(tmp_path, "t.csv", text)
    assert np.array_equal(df.read_flow_curve(p).stress, stress)


def test_three_decimals_follow_the_mark_the_file_shows(tmp_path):
    """'2,500' is 2.5 where another cell shows the decimal comma ('0,5')."""
    p = write(tmp_path, "m.csv", "rate;stress\n0,5;1,234\n2;2,500\n")
    assert np.array_equal(df.read_flow_curve(p).stress, [1.234, 2.5])


def test_ambiguous_numbers_are_refused(tmp_path):
    """'1,234' in a file that shows no decimal mark: 1.234 or 1234? Refused;
    decimal= says which."""
    p = write(tmp_path, "a.csv", "rate;stress\n1;1,234\n2;2,500\n")
    message = (
        r"a.csv line 2: '1,234' could be 1.234 or 1234 \(no number in the file "
        r"shows its decimal mark\).*pass decimal=',' or decimal='.'"
    )
    with pytest.raises(df.DataFileError, match=message) as err:
        df.read_flow_curve(p)
    assert "\n" not in str(err.value)
    assert np.array_equal(df.read_flow_curve(p, decimal=",").stress, [1.234, 2.5])
    assert np.array_equal(df.read_flow_curve(p, decimal=".").stress, [1234, 2500])


@pytest.mark.parametrize(
    "text, message",
    [
        ("rate\tstress\n0.5\t2\n1\t1,5\n",
         r"mixes decimal points \(line 2: '0.5'\) and decimal commas \(line 3: "
         r"'1,5'\); export the file with one decimal mark"),
        ('rate,stress\n0.5,"12,34.5"\n1,2\n',
         r"line 2: stress \(column 'stress'\) '12,34.5' is not a number"),
        ("rate;stress\n0,5;1.2.3\n1;2\n", r"line 2: stress .* '1.2.3' is not a number"),
    ],
)  # fmt: skip
def test_numbers_that_cannot_be_read_are_refused(tmp_path, text, message):
    p = write(tmp_path, "n.csv", text)
    with pytest.raises(df.DataFileError, match=message):
        df.read_flow_curve(p)


def test_trailing_separators(tmp_path):
    p = write(tmp_path, "t.csv", "rate;stress;\n0,5;2;\n1;3;;\n")
    c = df.read_flow_curve(p)
    assert np.allclose(c.stress, [2, 3]) and c.dropped_lines == ()


@pytest.mark.parametrize("units", ["[1/s],[Pa]", "(1/s),(Pa)", "1/s,Pa"])
def test_units_rows(tmp_path, units):
    p = write(tmp_path, "u.csv", f"Shear rate,Shear stress\n{units}\n1,2\n2,3\n")
    c = df.read_flow_curve(p)
    assert c.units == ("1/s", "Pa") and c.assumed_units == ()


def test_lines_without_numbers_inside_a_table_are_dropped_and_said(tmp_path):
    p = write(tmp_path, "x.csv", "rate;stress\n1;2\nn/a;n/a\nStep 2\n3;4\n4;\n")
    c = df.read_flow_curve(p)
    assert np.allclose(c.rates, [1, 3]) and c.dropped_lines == (3, 4, 6)
    assert c.dropped_rows() == [
        "line 3: not a data row: no number ('n/a, n/a')",
        "line 4: not a data row: no number ('Step 2')",
        "line 6: no stress (empty cell)",
    ]


def test_blank_line_separated_blocks_with_their_headers(tmp_path):
    p = write(
        tmp_path, "b.txt",
        "Sample A\nrate\tstress\n1\t2\n2\t3\n\nSample B\nrate\tstress\n1\t4\n2\t5\n"
        "\n\nrate\tstress\n1\t6\n",
    )  # fmt: skip
    assert df.curves(p) == ["Sample A", "Sample B", "section 3"]
    assert np.allclose(df.read_flow_curve(p, sample="Sample B").stress, [4, 5])


def test_bom_crlf_and_latin1(tmp_path):
    text = "rate [1/s],stress [Pa],T [°C]\r\n1,2,25\r\n2,3,25\r\n"
    for name, raw in [
        ("bom.csv", "\ufeff".encode() + text.encode()),
        ("latin1.csv", text.encode("latin-1")),
        ("cr.csv", text.replace("\r\n", "\r").encode()),
    ]:
        p = tmp_path / name
        p.write_bytes(raw)
        c = df.read_flow_curve(p)
        assert np.allclose(c.stress, [2, 3]) and c.columns[0] == "rate [1/s]", name


# -------------------------------------------------- new data kinds (issue 11)


def test_saos_in_hz_is_converted_to_rad_per_s(tmp_path):
    p = write(
        tmp_path, "saos.txt",
        "Frequency\tStorage modulus\tLoss modulus\tOscillation strain\n"
        "Hz\tkPa\tPa\t%\n0.1\t0.1\t12\t1\n1\t0.12\t15\t1\n10\t0.15\t\t1\n",
    )  # fmt: skip
    s = df.read_saos(p)
    assert np.allclose(s.omega, [0.2 * np.pi, 2 * np.pi])  # x 2 pi, explicitly
    assert np.allclose(s.storage, [100, 120]) and np.allclose(s.loss, [12, 15])
    assert np.allclose(s.strain, [0.01, 0.01])
    assert s.units == ("Hz", "kPa", "Pa", "%") and s.dropped_lines == (5,)
    assert s.drop_reasons == ("no loss modulus G'' (empty cell)",)
    assert df.curves(p, kind="saos") == ["all"]


def test_saos_angular_frequency_wins_and_a_bare_frequency_is_refused(tmp_path):
    p = write(
        tmp_path, "a.csv", "f [Hz],omega [rad/s],G',G''\n1,6.3,10,1\n2,12.6,11,2\n"
    )
    s = df.read_saos(p)
    assert s.columns[0] == "omega [rad/s]" and np.allclose(s.omega, [6.3, 12.6])
    assert s.strain is None and s.assumed_units == ("storage", "loss")
    p = write(tmp_path, "b.csv", "Frequency,G',G''\n1,10,1\n2,11,2\n")
    message = r"column 'Frequency' gives no unit; write it in the header, e.g\. "
    with pytest.raises(df.DataFileError, match=message + r"'Frequency \[Hz\]'"):
        df.read_saos(p)


def test_startup_against_strain_at_a_stated_rate(tmp_path):
    p = write(tmp_path, "s.csv", "Strain [%],Stress [Pa]\n0,0\n10,5\n20,8\n")
    s = df.read_startup(p, rate="0.5 1/s")
    assert np.allclose(s.strain, [0.1, 0.2]) and np.allclose(s.times, [0.2, 0.4])
    assert s.rate == 0.5 and s.rate_source == "stated" and s.derived == ("time",)
    assert s.dropped_rows() == ["line 2: t = 0: the start itself, not a reading"]
    with pytest.raises(df.DataFileError, match="states no start-up shear rate; give"):
        df.read_startup(p)
    with pytest.raises(
        df.DataFileError, match="'Pa' is a unit of stress, but this is a shear rate"
    ):
        df.read_startup(p, rate="2 Pa")


def test_startup_against_time_with_the_rate_in_a_column(tmp_path):
    p = write(
        tmp_path, "t.txt",
        "Step time\tShear rate\tStress\ns\t1/s\tPa\n0\t0.1\t0\n1\t0.1\t3\n2\t0.1\t4\n",
    )  # fmt: skip
    s = df.read_startup(p)
    assert s.rate == pytest.approx(0.1) and s.rate_source == "column 'Shear rate [1/s]'"
    assert np.allclose(s.strain, [0.1, 0.2]) and s.derived == ("strain",)
    p = write(tmp_path, "v.csv", "time,rate,stress\n0,0.1,0\n1,1,3\n")
    with pytest.raises(df.DataFileError, match=r"column 'rate' varies \(0.1 to 1 "):
        df.read_startup(p)
    p = write(tmp_path, "n.csv", "rate,stress\n1,2\n2,3\n")
    with pytest.raises(df.DataFileError, match="no strain or time column found"):
        df.read_startup(p, rate=1)


def test_creep_compliance_or_strain_at_a_stated_stress(tmp_path):
    p = write(tmp_path, "j.csv", "Time [min],Compliance [1/kPa]\n0,0\n1,2\n2,3\n")
    c = df.read_creep(p, stress="20 Pa")
    assert np.allclose(c.times, [60, 120]) and c.stress == 20
    assert np.allclose(c.compliance, [2e-3, 3e-3]) and c.measured == "compliance"
    assert np.allclose(c.strain, [0.04, 0.06]) and c.derived == ("strain",)
    assert c.dropped_rows() == ["line 2: t = 0: the stress is applied, not a reading"]
    with pytest.raises(
        df.DataFileError, match=r"gives the creep compliance J.*--stress"
    ):
        df.read_creep(p)
    p = write(tmp_path, "g.csv", "t,strain,stress\n0,0,10\n1,0.5,10.1\n2,0.9,9.9\n")
    c = df.read_creep(p)
    assert c.stress == 10 and np.allclose(c.compliance, [0.05, 0.09])
    p = write(tmp_path, "x.csv", "t,strain\n0,0\n2,1\n1,2\n")
    with pytest.raises(df.DataFileError, match="line 4: time 1 s is not after"):
        df.read_creep(p, stress=1)


PROBE_SECTIONS = """[step]
Step name\t(+,+) step 1 %
Step time\tStress
s\tPa
0\t3.0
0.1\t2.0
1\t1.5

[step]
Step name\t(-,+) step 1 %
Step time\tStress
s\tPa
0.1\t-0.5
1\t-0.2
"""


def test_probe_readings_by_sections(tmp_path):
    p = write(tmp_path, "rsp.txt", PROBE_SECTIONS)
    r = df.read_probe(p)
    assert [x.notation for x in r.readings] == ["(+,+)", "(-,+)"]
    assert [x.step for x in r.readings] == [0.01, 0.01]
    assert np.allclose(r.readings[0].times, [0.1, 1])  # t = 0 is the step itself
    assert np.allclose(r.readings[1].stress, [-0.5, -0.2])  # (-,+) may be negative
    assert r.dropped_lines == (5,) and "the step itself" in r.drop_reasons[0]
    assert df.curves(p, kind="probe") == ["(+,+) step 1 %", "(-,+) step 1 %"]


def test_probe_readings_by_step_and_direction_columns(tmp_path):
    p = write(
        tmp_path, "rsp.csv",
        "step strain [%],direction,time [s],stress [Pa]\n"
        "0.3,+,0.1,2\n0.3,+,1,1\n0.3,-,0.1,-1\n0.3,-,1,-0.5\n1,reverse,0.1,1\n",
    )  # fmt: skip
    r = df.read_probe(p)
    got = [(x.step, x.conditioning, len(x.times)) for x in r.readings]
    assert got == [(0.003, 1, 2), (0.003, -1, 2), (0.01, -1, 1)]
    assert r.columns == ("time [s]", "stress [Pa]")
    one = df.read_probe(p, sample="0.3 -")
    assert len(one.readings) == 1 and one.readings[0].conditioning == -1


# ------------------------------------------------------------------ Excel


def workbook(tmp_path, sheets):
    openpyxl = pytest.importorskip("openpyxl")
    book = openpyxl.Workbook()
    book.remove(book.active)
    for title, rows in sheets.items():
        sheet = book.create_sheet(title)
        for row in rows:
            sheet.append(row)
    p = tmp_path / "data.xlsx"
    book.save(p)
    return p


def test_xlsx_sheets_are_sections_and_numbers_come_typed(tmp_path):
    p = workbook(
        tmp_path,
        {
            "Flow": [
                ["Shear rate", "Stress"],
                ["1/s", "kPa"],
                [0.1, 0.0123],
                [None, None],  # a blank row does not end the table
                [1, 0.0201],
                [10, None],
            ],
            "SAOS": [
                ["Angular frequency [rad/s]", "G' [Pa]", "G'' [Pa]"],
                [1, 100, "12,5"],  # a cell formatted as text, decimal comma
                [10, 120, "15,25"],
            ],
        },
    )
    assert df.curves(p) == ["Flow"] and df.curves(p, kind="saos") == ["SAOS"]
    c = df.read_flow_curve(p)
    assert c.sample == "Flow" and np.allclose(c.stress, [12.3, 20.1])
    assert c.units == ("1/s", "kPa") and c.lines == (3, 5)
    assert c.dropped_rows() == ["line 6: no stress (empty cell)"]
    s = df.read_saos(p)
    assert np.array_equal(s.loss, [12.5, 15.25]) and np.array_equal(s.omega, [1, 10])


def test_xlsx_refusals(tmp_path, monkeypatch):
    p = workbook(tmp_path, {"A": [["rate", "stress"], [1, "abc"], [2, 3]]})
    with pytest.raises(df.DataFileError, match=r"sheet 'A' row 2: stress .* 'abc'"):
        df.read_flow_curve(p)
    bad = tmp_path / "bad.xlsx"
    bad.write_text("not a zip")
    with pytest.raises(df.DataFileError, match=r"is not a readable \.xlsx workbook"):
        df.read_flow_curve(bad)
    monkeypatch.setitem(__import__("sys").modules, "openpyxl", None)
    with pytest.raises(df.DataFileError) as err:
        df.read_flow_curve(p)
    assert 'pip install "epply-pde[xlsx]"' in str(err.value)
    assert "\n" not in str(err.value)


# --------------------------------------------------------------------- CLI


def test_cli_fit_prints_the_dropped_rows_and_the_json_keeps_them(tmp_path, capsys):
    import json

    import epply_pde as ep
    from epply_pde.cli import main

    m = ep.EPPLY.from_params("power_law", nu=1.5, eps=0.003, l0=0.5)
    g = np.geomspace(1e-2, 1e2, 9)
    rows = [f"{a:.8g};{b:.8g}" for a, b in zip(g, 30 * ep.flow_curve(m, g * 20))]
    rows[3] = rows[3].split(";")[0] + ";"  # an empty stress cell
    text = "\n".join(["rate;stress", *rows[:5], "", "n/a;n/a", *rows[5:]])
    p = write(tmp_path, "f.csv", text.replace(".", ","))
    out = tmp_path / "fit.json"
    args = ["fit", "flow-curve", str(p), "--json", str(out), "--starts", "1"]
    assert main([*args, "--screen", "3"]) == 0
    stdout = capsys.readouterr().out
    assert "8 points, 0.01 to 100 1/s; 2 rows dropped" in stdout
    assert "  dropped line 5: no stress (empty cell)" in stdout
    assert "  dropped line 8: not a data row: no number ('n/a, n/a')" in stdout
    data = json.loads(out.read_text())["data"]
    assert data["dropped_lines"] == [5, 8]
    assert data["dropped"][0] == {"line": 5, "reason": "no stress (empty cell)"}
