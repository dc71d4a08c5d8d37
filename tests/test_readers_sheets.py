"""Spreadsheets as people save them (issue 21, class 2): a header narrower than
its rows, a comment column, a stray note, formulas; and any failure inside a
reader is a one-line DataFileError naming the file, the sheet and the row."""

import re
import zipfile

import numpy as np
import pytest

from epply_pde import datafiles as df

openpyxl = pytest.importorskip("openpyxl")


def save(book, path, cached=None):
    """Save `book`; give formula cells the values a spreadsheet program saves
    with them ({"Sheet!B3": 3.0}), as openpyxl itself does not compute them."""
    book.save(path)
    if not cached:
        return path
    with zipfile.ZipFile(path) as z:
        files = {n: z.read(n) for n in z.namelist()}
    for ref, value in cached.items():
        sheet, cell = ref.split("!")
        n = book.sheetnames.index(sheet) + 1
        name = f"xl/worksheets/sheet{n}.xml"
        xml = files[name].decode()
        pattern = rf'(<c r="{cell}"[^>]*>\s*<f>[^<]*</f>)\s*<v\s*/>'
        xml, k = re.subn(pattern, rf"\g<1><v>{value}</v>", xml)
        assert k == 1, ref
        files[name] = xml.encode()
    with zipfile.ZipFile(path, "w") as z:
        for n, data in files.items():
            z.writestr(n, data)
    return path


def as_people_save_it(tmp_path, cached=True):
    book = openpyxl.Workbook()
    sheet = book.active
    sheet.title = "Flow"
    sheet.append(["Shear rate [1/s]", "Stress [Pa]", None, None, "measured by J."])
    sheet.append([0.1, 12.5, "first point, check the gap"])  # a comment column
    sheet.append([1, "=B2*1.2"])  # a formula
    sheet.append([10, 20.0])
    sheet.append([100, "=B4+B2"])
    sheet.append([])
    sheet.append(["n = 4; sample 3 of batch 12"])  # a stray note below
    values = {"Flow!B3": 15.0, "Flow!B5": 32.5} if cached else None
    return save(book, tmp_path / "flow.xlsx", values)


def test_a_sheet_as_people_save_it(tmp_path):
    """The header is narrower than the rows (a comment column), a note sits
    beside the header and another below the table, two stresses are formulas:
    read by the values saved with them; the notes are reported and skipped."""
    c = df.read_flow_curve(as_people_save_it(tmp_path))
    assert np.array_equal(c.rates, [0.1, 1, 10, 100])
    assert np.array_equal(c.stress, [12.5, 15.0, 20.0, 32.5])
    assert c.columns == ("Shear rate [1/s]", "Stress [Pa]") and c.dropped_lines == ()
    notes = "\n".join(c.notes)
    assert "cell E1: 'measured by J.' beside the header" in notes
    assert "cell C2: 'first point, check the gap' beside the table" in notes
    assert "cell A7: 'n = 4; sample 3 of batch 12' after the table" in notes
    assert c.rows_read == 4 == len(c.lines)


def test_a_formula_without_a_saved_value_is_an_empty_cell_and_said(tmp_path):
    c = df.read_flow_curve(as_people_save_it(tmp_path, cached=False))
    assert np.array_equal(c.rates, [0.1, 10]) and c.dropped_lines == (3, 5)
    assert c.drop_reasons == ("no stress (empty cell)",) * 2
    assert "cell B3 holds a formula without a saved value (=B2*1.2)" in "\n".join(
        c.notes
    )


def test_text_where_a_number_is_used_names_the_sheet_and_row(tmp_path):
    book = openpyxl.Workbook()
    book.active.title = "Flow"
    for row in (["rate", "stress"], [1, 2], [2, "#DIV/0!"], [3, 4]):
        book.active.append(row)
    p = save(book, tmp_path / "e.xlsx")
    with pytest.raises(
        df.DataFileError, match=r"sheet 'Flow' row 3: stress .*'#DIV/0!'"
    ):
        df.read_flow_curve(p)


def test_any_failure_inside_a_reader_is_one_line_naming_sheet_and_row(
    tmp_path, monkeypatch
):
    """A cell that openpyxl returns oddly (here: an object whose str fails)."""
    import epply_pde.datafiles.excel as excel

    book = openpyxl.Workbook()
    book.active.title = "Data"
    for row in (["rate", "stress"], [1, 2], [2, 3]):
        book.active.append(row)
    p = save(book, tmp_path / "odd.xlsx")
    real = excel._cell

    class Odd:
        def __str__(self):
            raise AttributeError("'NoneType' object has no attribute 'strip'")

    monkeypatch.setattr(excel, "_cell", lambda v: real(Odd() if v == 3 else v))
    with pytest.raises(df.DataFileError) as err:
        df.read_flow_curve(p)
    msg = str(err.value)
    assert "\n" not in msg and str(p) in msg and "sheet 'Data' row 3" in msg
