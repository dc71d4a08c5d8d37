"""What a fit says must be true (issue 20): defaults as the help states them,
undetermined quantities said so, bounds that mean what they say, the plotted
model converged, every row accounted for, figures that say what they are.

Synthetic data come from the exact rest-state response and steady state
(``response.saos``, ``response.rest_response``, ``flow_curve``) with seeded
log-normal noise, so each fit is cheap and its truth known.
"""

import json
import math
import re

import numpy as np
import pytest

import epply_pde as ep
from epply_pde.cli import build_parser, main
from epply_pde.cli.fit import fit_options
from epply_pde.fitting import (
    FitOptions,
    StartUpCurve,
    fit,
    fit_relaxation,
    fit_saos,
)
from epply_pde.fitting.result import with_error
from epply_pde.protocols import StartUp
from epply_pde.response import rest_response, saos

FIT_COMMANDS = ("flow-curve", "relaxation", "saos", "startup", "creep", "probe")
#: flag -> the FitOptions field it sets
FIELDS = {"--well": "well", "--starts": "starts", "--seed": "seed",
          "--solvent": "solvent", "--nu": "nu", "--accuracy": "accuracy"}  # fmt: skip
NEEDS = {"startup": ["--rate", "1"], "creep": ["--stress", "1"],
         "probe": ["--rate", "1", "--t-train", "0"]}  # fmt: skip


def help_text(capsys, *argv) -> str:
    with pytest.raises(SystemExit) as stop:
        main([*argv, "--help"])
    assert stop.value.code == 0
    return capsys.readouterr().out


def stated_defaults(text: str) -> dict[str, str]:
    """{flag: the first word of its "(default: ...)"} read off a --help text."""
    out = {}
    blocks = re.split(r"\n(?=  -)", text)
    for block in blocks:
        flag = block.split()[0].rstrip(",")
        m = re.search(r"\(default:\s*([^)]*)\)", " ".join(block.split()))
        if flag.startswith("--") and m:
            out[flag] = re.split(r"[\s:;,]", m.group(1).strip())[0]
    return out


def recorded(value) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    return str(value)


@pytest.mark.parametrize("command", FIT_COMMANDS)
def test_every_fit_default_is_what_its_help_says(capsys, command):
    """Each `epply fit KIND --help` states its defaults; the options a run with no
    flags uses (the one FitOptions of the flags, recorded in the JSON) are them."""
    stated = stated_defaults(help_text(capsys, "fit", command))
    for flag in ("--well", "--starts", "--seed", "--solvent", "--nu"):
        assert flag in stated, (command, flag, sorted(stated))
    args = build_parser().parse_args(
        ["fit", command, "data.csv", "--json", "x.json", *NEEDS.get(command, [])]
    )
    used = fit_options(args).record()
    for flag, field in FIELDS.items():
        if flag in stated:
            assert recorded(used[field]) == stated[flag], (command, flag, used[field])


def test_help_states_the_defaults_of_every_command(capsys):
    """Every option of every command with a default shows it."""
    parser = build_parser()
    sub = parser._subparsers._group_actions[0].choices
    for name, p in sub.items():
        for action in p._actions:
            d = action.default
            if not action.option_strings or d in (None, False, [], "==SUPPRESS=="):
                continue
            text = p.formatter_class(prog="x")._get_help_string(action)
            assert "default" in text, (name, action.option_strings, text)


@pytest.fixture(scope="module")
def gel_saos():
    """SAOS of a rest state with a solvent-like loss at high frequency."""
    m = ep.EPPLY.from_params("power_law", nu=2.0, eps=0.003, l0=0.6)
    w = np.geomspace(1e-2, 1e2, 21)
    g = saos(m, w * 5.0)
    rng = np.random.default_rng(3)
    gp = 200 * g.storage * np.exp(0.01 * rng.standard_normal(w.size))
    gpp = (200 * g.loss + 0.5 * w) * np.exp(0.01 * rng.standard_normal(w.size))
    return w, gp, gpp


def test_saos_compares_the_solvent_by_default_and_keeps_it(tmp_path, gel_saos):
    """`epply fit saos` with no flags compares without and with eta_s*omega in
    G'' (the help's default) and keeps the solvent a solvent-laden sweep needs;
    the JSON records the options used."""
    w, gp, gpp = gel_saos
    f = tmp_path / "s.csv"
    rows = "\n".join(f"{a:.8g},{b:.8g},{c:.8g}" for a, b, c in zip(w, gp, gpp))
    f.write_text("omega [rad/s],G' [Pa],G'' [Pa]\n" + rows + "\n")
    out = tmp_path / "s.json"
    assert main(["fit", "saos", str(f), "--json", str(out), "--starts", "2"]) == 0
    d = json.loads(out.read_text())
    assert d["options"]["solvent"] == "compare"
    assert d["options"]["command"]["solvent"] == "compare"
    mc = d["model_choice"]
    assert {"no_solvent", "solvent"} <= set(mc["variants"])
    assert mc["chosen"].startswith("solvent")
    assert abs(d["parameters"]["eta_s"]["value"] - 0.5) < 0.1
    assert d["rms_log_residual"] < 0.02


# ------------------------------------------------- what the data determine


def test_digits_follow_the_uncertainty():
    assert with_error(314.716, 5.0) == "314.7 +/- 5.0"
    assert with_error(1.29226, 0.27) == "1.29 +/- 0.27"
    assert with_error(335.252, 3200) == "300 +/- 3200"
    assert with_error(2.7e-7, 1.1e-8) == "2.70e-07 +/- 1.1e-08"


@pytest.fixture(scope="module")
def rest_relaxation():
    """G(t) of a rest state over 4 decades, 1 % noise: it sees the modulus and
    tau0/eps, neither the yield stress nor tau0 and eps apart."""
    m = ep.EPPLY.from_params("power_law", nu=2.0, eps=0.01, l0=0.6)
    t = np.geomspace(0.3, 3e3, 30)
    G = 300 * rest_response(m, t / 20.0)
    return t, G * np.exp(0.01 * np.random.default_rng(5).standard_normal(t.size))


def test_a_relaxation_prints_the_yield_stress_as_undetermined(rest_relaxation):
    t, G = rest_relaxation
    res = fit_relaxation(t, G, options=FitOptions(starts=2, screen=8))
    sy = res.derived["sigma_y"]
    assert not sy.determined and "S/s" in sy.why
    text = res.summary()
    line = next(ln for ln in text.splitlines() if "sigma_y" in ln)
    assert "undetermined" in line and "+/-" not in line
    d = res.to_dict()["derived"]["sigma_y"]
    assert d["value"] is None and d["why"] and d["optimum"] == pytest.approx(sy.value)
    # what the data do see is a number with the digits its error allows
    mod = res.derived["modulus"]
    assert mod.determined and abs(mod.value - 300) < 3 * mod.error
    assert with_error(mod.value, mod.error) in text
    # a parameter whose relative error passes 100 % is undetermined, never digits
    for p in res.parameters.values():
        if p.error is not None and abs(p.error) > abs(p.value):
            assert not p.determined, p


# ------------------------------------------------- bounds that mean it


def test_a_bound_too_narrow_is_widened_and_said_so():
    """l0 = 4 lies beyond the default box (l0 <= 3): the fit presses against the
    bound, refits with it widened to the physics' limit, finds l0 inside the
    wider box, and says the box was too narrow."""
    m = ep.EPPLY.from_params("power_law", nu=2.0, eps=0.01, l0=4.0)
    w = np.geomspace(1e-3, 1e2, 26)
    g = saos(m, w * 10.0)
    rng = np.random.default_rng(8)
    gp = 100 * g.storage * np.exp(0.005 * rng.standard_normal(w.size))
    gpp = 100 * g.loss * np.exp(0.005 * rng.standard_normal(w.size))
    res = fit_saos(w, gp, gpp, options=FitOptions(starts=2, solvent=False))
    l0 = res.parameters["l0"]
    assert l0.determined and abs(l0.value - 4.0) < 3 * l0.error
    assert any("too narrow" in n and n.startswith("bound: l0") for n in res.notes)
    bare = fit_saos(w, gp, gpp, options=FitOptions(starts=2, solvent=False,
                                                   widen_bounds=False))  # fmt: skip
    assert bare.parameters["l0"].at_bound and not bare.parameters["l0"].determined
    assert bare.rms_log_residual > res.rms_log_residual


def test_a_bound_the_data_do_not_see_is_said_so():
    """A flow curve of eps = 0 (a true yield stress) with no low-rate bend: eps
    runs to its lower bound; widened, the fit does not improve, so the data do
    not determine eps, and it is printed as undetermined."""
    m = ep.EPPLY.from_params("power_law", nu=2.0, eps=0.0, l0=0.6)
    g = np.geomspace(1e-2, 1e2, 16)
    noise = np.exp(0.01 * np.random.default_rng(2).standard_normal(16))
    s = 10 * ep.flow_curve(m, g) * noise
    res = ep.fitting.fit_flow_curve(g, s, options=FitOptions(starts=2, solvent=False))
    eps = res.parameters["eps"]
    assert not eps.determined, eps
    assert "bound" in eps.why or "relative error" in eps.why
    assert res.to_dict()["parameters"]["eps"]["value"] is None


# ------------------------------------------- the plotted model is converged


def test_the_reported_startup_curve_is_converged():
    """A sharp overshoot (narrow rebirth, no background fluidity) checked at a
    coarse accuracy: the reported curve (what the plot draws, and the rms) is
    refined until a finer solve confirms it, and it agrees with an accurate run."""
    m = ep.EPPLY.from_params("power_law", nu=2.0, eps=0.0, l0=0.2)
    tau0, S, s = 1.0, 10.0, 0.1
    t = np.geomspace(0.05, 30.0, 40)
    run = StartUp(1.0 * tau0 / s, 30.0 * 1.0 / s).run(m, accuracy="accurate")
    tt, st = run.step_table("shear")["step_time"], run.step_table("shear")["stress"]
    data = S * np.interp(t / tau0, tt, st)
    data = data * np.exp(0.003 * np.random.default_rng(4).standard_normal(t.size))
    curve = StartUpCurve(t, data, 1.0)
    res = fit([curve], FitOptions(starts=1, screen=6, check_accuracy="fast",
                                  fixed={"eps": 0.0}, solvent=False))  # fmt: skip
    pred = res.predictions["startup"]
    truth = curve.predict(res.model, res.scaling, 0.0, "accurate")
    note = next(n for n in res.notes if "reported model curve" in n)
    tol = float(re.search(r"tolerance of ([0-9.e+-]+)", note).group(1))
    assert np.max(np.abs(np.log(pred / truth))) < 2 * tol
    r = curve.residuals_of(pred)
    assert res.rms_by_curve["startup"] == pytest.approx(math.sqrt(np.mean(r**2)))


# ------------------------------------------------- every row accounted for


def test_a_negative_loss_is_dropped_with_its_reason_and_the_fit_goes_on(
    tmp_path, gel_saos
):
    w, gp, gpp = gel_saos
    gpp = gpp.copy()
    gpp[-1] = -0.0012  # instrument noise at the highest frequency
    f = tmp_path / "s.csv"
    rows = "\n".join(f"{a:.8g},{b:.8g},{c:.8g}" for a, b, c in zip(w, gp, gpp))
    f.write_text("omega [rad/s],G' [Pa],G'' [Pa]\n" + rows + "\n")
    out = tmp_path / "s.json"
    assert main(["fit", "saos", str(f), "--json", str(out), "--starts", "2",
                 "--solvent", "yes"]) == 0  # fmt: skip
    d = json.loads(out.read_text())
    rows = d["rows"]["saos"]
    assert rows["read"] == w.size and rows["used"] == w.size - 1
    (dropped,) = rows["dropped"]
    assert dropped["line"] == w.size + 1 and "G''" in dropped["reason"]


def test_used_plus_dropped_is_every_row_read_for_every_kind(tmp_path):
    """Each kind's rows: the fit's rows account for every row its reader kept."""
    from epply_pde import datafiles as df
    from epply_pde.fitting import curve_from

    t = np.geomspace(0.1, 100, 12)
    files = {
        "saos": ("omega [rad/s],G' [Pa],G'' [Pa]", np.c_[t, 10 + 0 * t, t],
                 df.read_saos),
        "startup": ("time [s],stress [Pa]", np.c_[t, 10 + 0 * t],
                    lambda f: df.read_startup(f, rate=1.0)),
    }  # fmt: skip
    for name, (head, arr, reader) in files.items():
        arr = arr.copy()
        arr[3, 1] = -1.0  # one unusable value
        f = tmp_path / f"{name}.csv"
        f.write_text(head + "\n" + "\n".join(",".join(f"{v:g}" for v in row)
                                             for row in arr) + "\n")  # fmt: skip
        record = reader(f)
        curve = curve_from(record)
        # the reader's own drops and the fit's, each row once: every row of the file
        gone = [n for n, _ in curve.dropped]
        assert len(set(gone)) == len(gone), name
        assert curve.x.size + len(gone) == len(arr), name
        assert 5 in gone, name  # the header is line 1: the 4th row is line 5


# ------------------------------------------- figures that mean something


def test_progress_says_what_each_rms_is_and_times_show(rest_relaxation):
    t, G = rest_relaxation
    lines = []
    res = fit_relaxation(t, G, options=FitOptions(starts=2, screen=6,
                                                  progress=lines.append))  # fmt: skip
    starts = [ln for ln in lines if "start " in ln]
    assert starts and all("at 'fast'" in ln for ln in starts)
    assert not any(re.search(r" in 0\.0 s", ln) for ln in lines)
    assert any("on all rows" in ln for ln in lines)
    final = next(ln for ln in res.summary().splitlines()
                 if ln.startswith("  rms log residual"))  # fmt: skip
    assert "on every row" in final and "the reported fit" in final
    for s in res.to_dict()["starts"]:
        assert s["rms_at"] in ("fast", "default") and s["seconds"] >= 0
