"""Instrument exports read as the software writes them (issues 19, 20, 21).

Every test reads a file of tests/data (provenance in its README) and checks the
reader against the file itself, parsed here independently with plain string
operations: the values, the units converted once, the steps and their kinds, and
that every row read is used or dropped with its line and reason.
"""

import shlex
from pathlib import Path

import numpy as np
import pytest

from epply_pde import datafiles as df

DATA = Path(__file__).parent / "data"
TRIOS = DATA / "trios_multi_technique.txt"
CREEP = DATA / "trios_creep.txt"
RC_FLOW = DATA / "rheocompass_flow_curves.csv"
RC_RELAX = DATA / "rheocompass_relaxation.csv"
RC_AMP = DATA / "rheocompass_amplitude_sweep.csv"
RC_SHEAR = DATA / "rheocompass_shear_test.csv"
RC_FR = DATA / "rheocompass_french.csv"
RC_DE = DATA / "rheocompass_german.txt"
RSPACE = DATA / "rspace_sequence.csv"
MUCUS = DATA / "creep_compliance_mucus.tsv"


# ------------------------------------------------- the files, parsed by hand


def text_of(path) -> str:
    raw = path.read_bytes()
    return raw.decode("utf-16") if raw[:2] == b"\xff\xfe" else raw.decode("utf-8")


def trios_block(path, name):
    """(header, units, [(line, cells)]) of a TRIOS [step] block, by hand."""
    lines = text_of(path).splitlines()
    k = lines.index(name)
    assert lines[k - 1] == "[step]"
    header, units = lines[k + 1].split("\t"), lines[k + 2].split("\t")
    rows, n = [], k + 3
    while n < len(lines) and lines[n].strip():
        rows.append((n + 1, lines[n].split("\t")))
        n += 1
    return header, units, rows


def rc_blocks(path):
    """[(header, [(line, cells)])] of each RheoCompass interval, by hand."""
    lines = text_of(path).splitlines()
    out = []
    for k, ln in enumerate(lines):
        if ln.split("\t")[0] in (
            "Interval data:",
            "Interval données:",
            "Intervalldaten:",
        ):
            header = ln.split("\t")
            n, rows = k + 3, []  # the qualifier and units rows
            while n < len(lines) and lines[n].startswith("\t") and lines[n].strip():
                rows.append((n + 1, lines[n].split("\t")))
                n += 1
            out.append((header, rows))
    return out


def column(header, rows, name, comma=False):
    j = header.index(name)
    cells = [r[j].replace(",", ".") if comma else r[j] for _, r in rows]
    return np.array([float(c) if c else np.nan for c in cells])


# ------------------------------------------------------------------ TRIOS


def test_trios_metadata_never_reaches_number_parsing():
    """The issue's file: 'Trios version 0.0.0.00000' refused it as mixing decimal
    marks; the metadata blocks are metadata, the steps are read."""
    t = df.read_table(TRIOS)
    assert t.vendor == "TA TRIOS" and t.decimal == "."
    assert ("File Parameters", "Trios version", "0.0.0.00000") in t.metadata
    assert sum(b == "Analysis" for b, _, _ in t.metadata) > 10
    info = df.steps(TRIOS)
    assert [(s.index, s.name, s.kind) for s in info] == [
        (1, "Amplitude sweep - 1", "amplitude_sweep"),
        (2, "Frequency sweep - 2", "saos"),
        (3, "Flow ramp - 3", "flow_curve"),
    ]
    assert [s.rows for s in info] == [29, 29, 223]
    assert not info[0].fittable and info[1].fittable
    # the amplitude sweep has shear-rate and stress columns too: not a flow curve
    assert df.curves(TRIOS) == ["Flow ramp - 3"]
    assert df.curves(TRIOS, "saos") == ["Frequency sweep - 2"]


def test_trios_frequency_sweep_values_units_and_the_negative_loss():
    """The one step of its kind is taken without step=; MPa converted once; the
    negative G'' at the highest frequency is dropped with its line, not refused."""
    header, units, rows = trios_block(TRIOS, "Frequency sweep - 2")
    assert units[header.index("Loss modulus")] == "MPa"
    w = column(header, rows, "Angular frequency")
    g1 = column(header, rows, "Storage modulus") * 1e6
    g2 = column(header, rows, "Loss modulus") * 1e6
    bad = [k for k in range(len(rows)) if g2[k] <= 0]
    assert bad == [0] and w[0] == w.max()  # the highest frequency
    s = df.read_saos(TRIOS)
    assert s.step == "Frequency sweep - 2" and s.step_index == 2
    keep = [k for k in range(len(rows)) if k not in bad]
    assert np.array_equal(s.omega, w[keep]) and np.array_equal(s.storage, g1[keep])
    assert np.array_equal(s.loss, g2[keep])
    assert s.dropped_lines == (rows[0][0],) and "loss modulus G''" in s.drop_reasons[0]
    assert s.notes and "1 of 29 rows" in s.notes[0]
    assert len(s.lines) + len(s.dropped_lines) == s.rows_read == len(rows)


def test_trios_amplitude_sweep_is_recognised_and_not_fitted():
    with pytest.raises(df.DataFileError, match=r"step 1 .* is an amplitude sweep"):
        df.read_saos(TRIOS, step=1)
    with pytest.raises(df.DataFileError, match=r"--step 4: the file has 3 steps"):
        df.read_saos(TRIOS, step=4)
    with pytest.raises(df.DataFileError, match=r"no step 'Creep'") as err:
        df.read_saos(TRIOS, step="Creep")
    assert len(err.value.choices) == 3  # one line per step, for the CLI


def test_trios_creep_stress_from_the_held_column_and_the_load_row():
    """483 rows: the stress held at 0.0005 MPa gives 500 Pa; the row at t = 0 (the
    load) is dropped with its line; J x stress is the strain the file gives."""
    header, _, rows = trios_block(CREEP, "Creep - 1")
    t = column(header, rows, "Step time") * 60  # min
    strain = column(header, rows, "Strain") / 100
    c = df.read_creep(CREEP)
    assert c.stress == pytest.approx(500) and "Stress [MPa]" in c.stress_source
    assert t[0] == 0 and c.dropped_lines == (rows[0][0],)
    assert c.drop_reasons == ("t = 0: the stress is applied, not a reading",)
    assert np.array_equal(c.times, t[1:]) and np.allclose(c.strain, strain[1:])
    compliance = column(header, rows, "Compliance")[1:] * 1e-6  # 1/MPa
    assert np.allclose(c.compliance, compliance)
    assert np.allclose(compliance * 500, strain[1:], rtol=1e-5)
    assert c.measured == "strain" and c.rows_read == 483 == len(rows)


def test_a_file_that_truly_mixes_decimal_marks_is_refused_naming_the_line(tmp_path):
    """Metadata with commas or dots never counts; data that mixes does."""
    head = (
        "[File Parameters]\nTrios version\t5,7,1,74\nGap\t1,5 mm\n\n[step]\nCreep - 1\n"
    )
    body = "Step time\tStrain\tStress\ns\t%\tPa\n0.5\t1.5\t10\n1.5\t2,5\t10\n2\t3\t10\n"
    p = tmp_path / "mixed.txt"
    p.write_text(head + body)
    message = (
        r"mixes decimal points \(line 9: '0.5'\) and decimal commas \(line 10: "
        r"'2,5'\); export the file with one decimal mark"
    )
    with pytest.raises(df.DataFileError, match=message) as err:
        df.read_creep(p)
    assert "\n" not in str(err.value)
    p.write_text(head + body.replace("2,5", "2.5"))
    assert np.allclose(df.read_creep(p).strain, [0.015, 0.025, 0.03])


def test_trios_step_parameters_give_the_creep_stress_and_startup_rate(tmp_path):
    """A step's parameter lines state what its columns do not (decimal commas)."""
    p = tmp_path / "params.txt"
    p.write_text(
        "Filename\tx.tri\n[step]\nCreep - 1\nStress\t12,5 Pa\nDuration\t60 s\n"
        "Step time\tStrain\ns\t%\n0\t0\n1,5\t2,5\n3,5\t3,25\n\n"
        "[step]\nPeak hold - 2\nShear rate\t0,5 1/s\n"
        "Step time\tStress\ns\tPa\n0,5\t1,5\n1,5\t2,5\n2,5\t3,0\n"
    )
    info = df.steps(p)
    assert [s.kind for s in info] == ["creep", "startup"]
    assert info[0].parameters == (("Stress", "12,5 Pa"), ("Duration", "60 s"))
    c = df.read_creep(p)
    assert c.stress == 12.5 and c.stress_source == "step parameter 'Stress'"
    assert np.allclose(c.strain, [0.025, 0.0325])
    s = df.read_startup(p)
    assert s.rate == 0.5 and s.rate_source == "step parameter 'Shear rate'"
    assert np.allclose(s.strain, [0.25, 0.75, 1.25])


# ------------------------------------------------------------- RheoCompass


def test_rheocompass_utf16_tests_results_intervals_and_qualifier_rows():
    """12 tests in one UTF-16 export, each read as its step; the low-rate
    stresses below the torque resolution (a run at the start) are dropped."""
    blocks = rc_blocks(RC_FLOW)
    info = df.steps(RC_FLOW)
    assert len(info) == 12 == len(blocks) and {s.kind for s in info} == {"flow_curve"}
    assert (
        info[2].name
        == "Steady State Viscosity Curve-LO70C / Viscosity curve 1 / interval 1"
    )
    with pytest.raises(df.DataFileError, match=r"holds 12 flow curve steps") as err:
        df.read_flow_curve(RC_FLOW)
    assert len(err.value.choices) == 12
    header, rows = blocks[2]
    rate = column(header, rows, "Shear Rate")
    stress = column(header, rows, "Shear Stress")
    bad = np.flatnonzero(stress <= 0)
    assert bad.tolist() == list(range(8))  # a run at the lowest rates
    c = df.read_flow_curve(RC_FLOW, step=3)
    assert np.array_equal(c.rates, rate[8:]) and np.array_equal(c.stress, stress[8:])
    assert c.dropped_lines == tuple(rows[k][0] for k in bad)
    assert (
        "at the start of the step" in c.notes[0]
        and c.vendor == "Anton Paar RheoCompass"
    )
    assert len(c.lines) + len(c.dropped_lines) == c.rows_read == 25


def test_rheocompass_relaxation_modulus_is_stress_over_strain():
    """G(t) is chosen over the stress; the file's own G = stress / strain holds."""
    [(header, rows)] = rc_blocks(RC_RELAX)
    r = df.read_relaxation(RC_RELAX)
    assert r.kind == "modulus" and r.columns[1] == "Relaxation Modulus [Pa]"
    assert np.array_equal(r.times, column(header, rows, "Time"))
    stress = column(header, rows, "Shear Stress")
    strain = column(header, rows, "Shear Strain") / 100
    assert np.allclose(r.values, stress / strain, rtol=2e-3)
    assert df.steps(RC_RELAX)[0].held_value("strain") == pytest.approx(0.03)


def test_rheocompass_amplitude_sweep_and_constant_rate_test():
    assert df.steps(RC_AMP)[0].kind == "amplitude_sweep"
    [(header, rows)] = rc_blocks(RC_SHEAR)
    s = df.read_startup(RC_SHEAR)
    assert s.rate == 50 and s.rate_source == "column 'Shear Rate [1/s]'"
    assert np.array_equal(s.stress, column(header, rows, "Shear Stress"))


def test_rheocompass_french_export_invalid_points_and_decimal_commas():
    """French titles and columns; a rest interval whose points are all invalid
    is a step of 10 rows, all dropped; the flow curve's two invalid points are
    dropped with their lines."""
    info = df.steps(RC_FR)
    assert [s.kind for s in info] == ["startup", "unknown", "flow_curve", "saos"]
    assert info[0].name == "Carbopol 2024-05-14 / Courbe d'écoulement 1 / interval 1"
    assert (info[1].rows, info[1].dropped) == (10, 10)
    blocks = rc_blocks(RC_FR)
    header, rows = blocks[2]
    invalid = [no for no, r in rows if "(invalide)" in r[1]]
    c = df.read_flow_curve(RC_FR)
    assert c.dropped_lines == tuple(invalid) and len(invalid) == 2
    assert all("marked invalid" in r for r in c.drop_reasons)
    ok = [k for k, (_, r) in enumerate(rows) if "(invalide)" not in r[1]]
    rate = column(header, rows, "Gradient de Cisaillement", comma=True)
    assert np.array_equal(c.rates, rate[ok]) and c.rows_read == 21
    header, rows = blocks[3]
    s = df.read_saos(RC_FR)
    assert np.array_equal(s.omega, column(header, rows, "Fréquence Angulaire", True))
    assert np.allclose(s.strain, 0.005)


def test_rheocompass_german_creep_at_a_held_stress():
    info = df.steps(RC_DE)
    assert [s.kind for s in info] == ["creep", "amplitude_sweep"]
    [(header, rows), _] = rc_blocks(RC_DE)
    c = df.read_creep(RC_DE)
    assert c.stress == 10 and c.stress_source == "column 'Schubspannung [Pa]'"
    t = column(header, rows, "Intervallzeit", comma=True)
    assert t[0] == 0 and np.array_equal(c.times, t[1:])  # the load row dropped
    strain = column(header, rows, "Deformation", comma=True)[1:] / 100
    assert np.allclose(c.strain, strain)
    with pytest.raises(df.DataFileError, match="is an amplitude sweep"):
        df.read_saos(RC_DE, step=2)


# ----------------------------------------------------------------- rSpace


def rspace_rows(action):
    lines = RSPACE.read_text(encoding="utf-8").splitlines()
    header = lines[0].split(";")
    rows = [
        (k + 1, ln.split(";"))
        for k, ln in enumerate(lines)
        if ln.startswith(action + ";")
    ]
    return header, rows


def test_rspace_actions_are_steps_units_inside_the_names():
    info = df.steps(RSPACE)
    assert [(s.name, s.kind) for s in info] == [
        ("Pre Shear Initial", "startup"), ("Rest", "unknown"),
        ("Flow Curve Down", "flow_curve"), ("Oscillation Frequency Table", "saos"),
        ("Oscillation Amplitude Table", "amplitude_sweep"), ("Creep", "creep"),
    ]  # fmt: skip
    header, rows = rspace_rows("Oscillation Frequency Table")
    f = column(header, rows, "Frequency(Hz)", comma=True)
    s = df.read_saos(RSPACE)
    assert np.allclose(s.omega, 2 * np.pi * f)  # Hz x 2 pi, explicitly
    g1 = column(header, rows, "Shear modulus (elastic component)(Pa)", comma=True)
    assert np.array_equal(s.storage, g1) and s.step == "Oscillation Frequency Table"
    u = df.read_startup(RSPACE)
    assert u.rate == 50 and u.units[-1] == "s-¹"  # the unit as written
    c = df.read_creep(RSPACE)
    assert c.stress == 20 and c.times[0] > 0 and c.rows_read == 25


# ------------------------------------------------------------ compliance


def test_compliance_without_a_stress_column(tmp_path):
    """J(t) alone: refused without a stress (naming --stress); with one, the
    strain is J x stress and the record says the file held the compliance."""
    lines = MUCUS.read_text().splitlines()
    t = np.array([float(x.split("\t")[0]) for x in lines[1:]])
    j = np.array([float(x.split("\t")[1]) for x in lines[1:]])
    assert df.steps(MUCUS)[0].kind == "creep"
    with pytest.raises(
        df.DataFileError, match=r"gives the creep compliance.*--stress S"
    ):
        df.read_creep(MUCUS)
    c = df.read_creep(MUCUS, stress="2 Pa")
    assert c.measured == "compliance" and c.derived == ("strain",)
    assert np.array_equal(c.compliance, j) and np.array_equal(c.strain, 2 * j)
    assert np.array_equal(c.times, t) and c.assumed_units == ("time", "compliance")


# ------------------------------------------------------- rows accounted for

ACCOUNTED = [
    (df.read_flow_curve, TRIOS, {}),
    (df.read_saos, TRIOS, {}),
    (df.read_creep, CREEP, {}),
    (df.read_flow_curve, RC_FLOW, {"step": 7}),
    (df.read_relaxation, RC_RELAX, {}),
    (df.read_startup, RC_SHEAR, {}),
    (df.read_flow_curve, RC_FR, {}),
    (df.read_startup, RC_FR, {}),
    (df.read_saos, RC_FR, {}),
    (df.read_creep, RC_DE, {}),
    (df.read_startup, RSPACE, {}),
    (df.read_flow_curve, RSPACE, {}),
    (df.read_saos, RSPACE, {}),
    (df.read_creep, RSPACE, {}),
    (df.read_creep, MUCUS, {"stress": 1.0}),
    (df.read_probe, DATA / "rheocompass_relaxation.csv", {}),
]


@pytest.mark.parametrize(
    "reader, path, kw",
    ACCOUNTED,
    ids=lambda x: getattr(x, "__name__", getattr(x, "name", "")),
)
def test_every_row_read_is_used_or_dropped(reader, path, kw):
    """used + dropped = rows read, the rows of the step counted in its StepInfo
    (data rows and the lines inside the table that are not data); every dropped
    row has its line and a reason."""
    d = reader(path, **kw)
    info = df.steps(path)[d.step_index - 1]
    assert len(d.lines) + len(d.dropped_lines) == d.rows_read == info.rows
    assert len(set(d.lines) | set(d.dropped_lines)) == d.rows_read  # no row twice
    assert len(d.drop_reasons) == len(d.dropped_lines) and all(d.drop_reasons)
    first, last = info.lines
    assert all(first <= n <= last for n in (*d.lines, *d.dropped_lines))


def test_every_drop_reason_on_one_file(tmp_path):
    """Each reason at its line: the step's t = 0 row, an empty cell, a line
    without numbers, an invalid point, a repeated header and units row, a
    non-positive value among many."""
    rows = [f"{t:g};{10 / (1 + t):.6g}" for t in range(1, 15)]
    rows[3] = "4;"
    rows[6] = "7;-0.5"
    body = ["time;G(t)", "s;Pa", "0;12", *rows[:5], "n/a;n/a", "8 (invalid);",
            "time;G(t)", "s;Pa", *rows[5:]]  # fmt: skip
    p = tmp_path / "r.csv"
    p.write_text("\n".join(body))
    r = df.read_relaxation(p)
    assert r.dropped_rows() == [
        "line 3: t = 0: the step itself, not a reading",
        "line 7: no relaxation modulus (empty cell)",
        "line 9: not a data row: no number ('n/a, n/a')",
        "line 10: marked invalid by the instrument software ('8 (invalid)')",
        "line 11: a repeated header row",
        "line 12: a repeated units row",
        "line 14: relaxation modulus -0.5 Pa is not positive: a fit in log space needs "
        "positive values",
    ]
    assert len(r.lines) == 12 and r.rows_read == 19 and len(r.notes) == 1


# ------------------------------------------------------------------- CLI


def _inspect(capsys, path):
    from epply_pde.cli import main

    assert main(["inspect", str(path)]) == 0
    return capsys.readouterr().out.splitlines()


@pytest.mark.parametrize("path", [TRIOS, CREEP, RC_FR, RC_DE, RSPACE, RC_SHEAR])
def test_inspect_prints_runnable_fit_commands(capsys, tmp_path, monkeypatch, path):
    """Each printed `epply fit` command parses and reads the step it names, with
    every value it needs from the file (the fit itself is stubbed: its own tests
    run it)."""
    from epply_pde.cli import build_parser, datasource

    out = _inspect(capsys, path)
    fits = [ln.split("fit: ", 1)[1] for ln in out if ln.strip().startswith("fit: ")]
    kinds = [s.kind for s in df.steps(path) if s.fittable]
    assert len(fits) == len(kinds) > 0
    monkeypatch.chdir(tmp_path)
    for line, kind in zip(fits, kinds):
        argv = shlex.split(line)
        assert (
            argv[:2] == ["epply", "fit"] and "RATE" not in argv and "STRESS" not in argv
        )
        args = build_parser().parse_args(argv[1:])
        extra = {"rate": args.rate} if kind == "startup" else {}
        extra = {"stress": args.stress} if kind == "creep" else extra
        d = datasource.read(kind, args, **extra)
        assert d.step_index == int(argv[argv.index("--step") + 1])
        assert d.path == str(path) and len(d.lines) > 3


def test_inspect_gives_one_command_per_sample(capsys, tmp_path, monkeypatch):
    """A step that a sample column splits into curves: one command per curve,
    each reading its own."""
    from epply_pde.cli import build_parser
    from epply_pde.cli.datasource import read as datafiles_read

    p = tmp_path / "s.csv"
    p.write_text("sample,rate,stress\na,1,2\na,2,3\na,4,5\nb,1,4\nb,2,5\nb,4,7\n")
    lines = [ln.split("fit: ")[1] for ln in _inspect(capsys, p) if "fit: " in ln]
    assert [shlex.split(ln)[-1] for ln in lines] == ["a", "b"]
    for line, want in zip(lines, ([2, 3, 5], [4, 5, 7])):
        args = build_parser().parse_args(shlex.split(line)[1:])
        assert np.array_equal(datafiles_read("flow_curve", args).stress, want)


def test_inspect_names_what_the_file_does_not_state(capsys):
    """A compliance without a stress: the command holds a placeholder, and says
    what to give."""
    [line] = [ln for ln in _inspect(capsys, MUCUS) if "fit: " in ln]
    assert "epply fit creep" in line and "--stress STRESS" in line
    assert "(give STRESS: the creep stress [Pa]: the file does not state it)" in line


def test_inspect_then_fit_a_flow_curve_end_to_end(capsys, tmp_path, monkeypatch):
    """The printed command runs as printed: the fit writes its JSON, the step and
    the dropped rows in it."""
    import json

    from epply_pde.cli import main

    out = _inspect(capsys, RC_FR)
    line = next(ln for ln in out if "--step 3 " in ln).split("fit: ", 1)[1]
    monkeypatch.chdir(tmp_path)
    argv = [*shlex.split(line)[1:], "--starts", "1", "--screen", "3"]
    assert main(argv) == 0
    data = json.loads(Path(argv[argv.index("--json") + 1]).read_text())["data"]
    assert data["step_index"] == 3 and data["rows_read"] == 21
    assert len(data["dropped"]) == 2 and data["rows_used"] == 19


def test_fit_with_several_steps_lists_them_and_exits_2(capsys, tmp_path):
    from epply_pde.cli import main

    code = main(["fit", "flow-curve", str(RC_FLOW), "--json", str(tmp_path / "f.json")])
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and err[0].startswith("epply: error: ") and "--step N" in err[0]
    assert len(err) == 13 and err[3].startswith("  --step 3: ")


def test_relaxation_step_strain_flag_and_the_old_spelling(capsys, tmp_path):
    from epply_pde.cli import build_parser

    parser = build_parser()
    args = parser.parse_args(
        ["fit", "relaxation", "x.csv", "--json", "j", "--step-strain", "0.02"]
    )
    assert args.step == 0.02 and args.data_step is None
    args = parser.parse_args(
        ["fit", "relaxation", "x.csv", "--json", "j", "--step", "0.01"]
    )
    assert args.step == 0.01 and args.data_step is None
    assert "is --step-strain now" in capsys.readouterr().err
    args = parser.parse_args(
        ["fit", "relaxation", "x.csv", "--json", "j", "--step", "2"]
    )
    assert args.data_step == "2" and args.step is None
    args = parser.parse_args(["fit", "saos", "x.csv", "--json", "j", "--step", "0.5"])
    assert args.data_step == "0.5"  # a name: only relaxation and probe had a strain
