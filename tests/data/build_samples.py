"""Build the constructed vendor samples of tests/data (see README.md there).

No public export of these formats with a licence that allows copying was found,
so these files follow the layout each program writes -- its title lines, header,
qualifier and units rows, separators, decimal marks, encodings, invalid-point
markers and column names -- with numbers made here from closed forms and a
seeded noise. Run from the repository root: ``python tests/data/build_samples.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
RNG = np.random.default_rng(20240514)


def comma(x: float, digits: int = 5) -> str:
    """A number as a comma-decimal locale writes it: 0,5 / 2,21E+04 / 12,25."""
    if x == 0:
        return "0"
    if abs(x) >= 1e4 or abs(x) < 1e-3:
        m, e = f"{x:.{digits - 1}E}".split("E")
        return f"{m.replace('.', ',')}E{int(e):+03d}"
    return f"{x:.{digits}g}".replace(".", ",")


def hb(rate, sy=12.0, k=4.0, n=0.45):
    """A Herschel-Bulkley stress [Pa] (a yield-stress fluid)."""
    return sy + k * np.abs(rate) ** n


def noisy(x, rel=0.01):
    return x * (1 + rel * RNG.standard_normal(np.shape(x)))


def gel(omega):
    """G', G'' [Pa] of a soft gel: a plateau and a weak loss minimum."""
    g1 = 120.0 * (1 + 0.15 * (omega / 10) ** 0.25)
    g2 = 9.0 * ((omega / 1.0) ** -0.2 + 0.3 * (omega / 10) ** 0.5)
    return g1, g2


# ------------------------------------------------------------- RheoCompass


def _rc_interval(lines, n, header, units, rows, quals=None):
    lines.append(f"Intervalle et points de données:\t{n}\t{len(rows)}")
    lines.append("Interval données:\t" + "\t".join(header))
    lines.append("\t" + "\t".join(quals or [""] * len(header)))
    lines.append("\t\t" + "\t".join(units))
    lines += ["\t" + "\t".join(r) for r in rows]


def rheocompass_french() -> str:
    """A French RheoCompass export: a result with a pre-shear, a rest whose points
    are all invalid and a flow curve down (two invalid points), then a frequency
    sweep; decimal commas, UTF-16 with a BOM, CRLF."""
    lines = ["Projet:\tCarbopol 0,2 % - émulsion", "", "Test:\tCarbopol 2024-05-14", ""]
    lines += ["Résultat:\tCourbe d'écoulement 1", ""]
    head = ["Point No.", "Temps", "Intervalle Temps", "Contrainte de Cisaillement",
            "Gradient de Cisaillement", "Viscosité", "Couple", "Etat"]  # fmt: skip
    units = ["[s]", "[s]", "[Pa]", "[1/s]", "[Pa·s]", "[mN·m]", ""]
    t = np.arange(1, 21, dtype=float)
    rate = 100.0 * (1 - np.exp(-3 * t))
    stress = noisy(hb(rate) * (1 + 0.6 * np.exp(-t / 3)))
    rows = [[str(k + 1), comma(t[k]), comma(t[k]), comma(stress[k]), comma(rate[k]),
             comma(stress[k] / rate[k]), comma(stress[k] * 0.0327), "Dy_auto"]
            for k in range(20)]  # fmt: skip
    quals = ["", "", "Composante constante", "", "", "", "", ""]
    _rc_interval(lines, 1, head, units, rows, quals)
    rest = [[f"{k + 1}  (invalide)"] + [""] * 7 for k in range(10)]
    _rc_interval(lines, 2, head, units, rest)
    rates = np.geomspace(100, 0.01, 21)
    stress = noisy(hb(rates))
    rows = []
    for k in range(21):
        t0 = 30 + 5 * (k + 1)
        if k in (6, 13):
            cells = [f"{k + 1}  (invalide)", comma(t0), comma(5.0 * (k + 1))]
            rows.append([*cells, "", "", "", "", "ME-"])
            continue
        rows.append([str(k + 1), comma(t0), comma(5.0 * (k + 1)), comma(stress[k]),
                     comma(rates[k]), comma(stress[k] / rates[k]),
                     comma(stress[k] * 0.0327), "Dy_auto"])  # fmt: skip
    _rc_interval(lines, 3, head, units, rows)
    lines += ["", "Résultat:\tBalayage en fréquence 1", ""]
    head = ["Point No.", "Temps", "Intervalle Temps", "Fréquence Angulaire",
            "Module de Stockage", "Module de Perte", "Déformation de Cisaillement",
            "Contrainte de Cisaillement", "Etat"]  # fmt: skip
    units = ["[s]", "[s]", "[rad/s]", "[Pa]", "[Pa]", "[%]", "[Pa]", ""]
    w = np.geomspace(100, 0.1, 16)
    g1, g2 = gel(w)
    g1, g2 = noisy(g1), noisy(g2)
    rows = [[str(k + 1), comma(200 + 10.0 * k), comma(10.0 * (k + 1)), comma(w[k]),
             comma(g1[k]), comma(g2[k]), "0,5", comma(0.005 * np.hypot(g1[k], g2[k])),
             "Dy_auto"] for k in range(16)]  # fmt: skip
    _rc_interval(lines, 1, head, units, rows)
    return "\r\n".join(lines) + "\r\n"


def rheocompass_german() -> str:
    """A German RheoCompass export: a creep at a held stress (its first point at
    the load, t = 0) and an amplitude sweep; decimal commas, UTF-16, CRLF."""
    lines = ["Projekt:\tGelatine Kriechversuch", "", "Test:\tGelatine 2 %", ""]
    lines += ["Ergebnis:\tKriechen 1", ""]
    head = ["Point No.", "Zeit", "Intervallzeit", "Schubspannung", "Deformation",
            "Scherrate", "Status"]  # fmt: skip
    units = ["[s]", "[s]", "[Pa]", "[%]", "[1/s]", ""]
    t = np.concatenate([[0.0], np.geomspace(0.1, 300, 29)])
    sigma = np.full(30, 10.0)
    sigma[0] = 9.6  # the instrument reaching its set point
    strain = sigma / 250.0 * (1 + (t / 20.0) ** 0.35)
    strain[0] = 0.0
    rate = np.gradient(strain, t)
    rows = [[str(k + 1), comma(500 + t[k]), comma(t[k]), comma(sigma[k]),
             comma(100 * noisy(strain[k], 0.002)), comma(rate[k]), "Dy_auto"]
            for k in range(30)]  # fmt: skip
    _de_interval(lines, head, units, rows)
    lines += ["", "Ergebnis:\tAmplitudensweep 1", ""]
    head = ["Point No.", "Deformation", "Schubspannung", "Speichermodul",
            "Verlustmodul", "Kreisfrequenz", "Status"]  # fmt: skip
    units = ["[%]", "[Pa]", "[Pa]", "[Pa]", "[rad/s]", ""]
    gam = np.geomspace(0.01, 100, 15)
    g1 = 800 / (1 + (gam / 5) ** 1.5)
    g2 = 60 * (1 + (gam / 8) ** 0.8) / (1 + (gam / 40) ** 1.2)
    rows = [[str(k + 1), comma(gam[k]), comma(gam[k] / 100 * np.hypot(g1[k], g2[k])),
             comma(noisy(g1[k])), comma(noisy(g2[k])), "10", "Dy_auto"]
            for k in range(15)]  # fmt: skip
    _de_interval(lines, head, units, rows)
    return "\r\n".join(lines) + "\r\n"


def _de_interval(lines, head, units, rows):
    lines.append(f"Intervall und Datenpunkte:\t1\t{len(rows)}")
    lines.append("Intervalldaten:\t" + "\t".join(head))
    lines.append("\t" * len(head))
    lines.append("\t\t" + "\t".join(units))
    lines += ["\t" + "\t".join(r) for r in rows]


# ------------------------------------------------------------------ rSpace

RSPACE_COLUMNS = [
    "Action Name", "Time (sequence)(s)", "Time (action)(s)", "Shear stress(Pa)",
    "Shear rate(s-¹)", "Shear strain(%)", "Normal force(N)",
    "Complex shear strain(%)", "Frequency(Hz)", "Complex shear stress(Pa)",
    "Shear modulus (elastic component)(Pa)", "Shear modulus (viscous component)(Pa)",
    "Torque(N m)", "Temperature(°C)", "Gap(mm)",
]  # fmt: skip


def _rs_row(action, t_seq, t_act, **v):
    keys = ["stress", "rate", "strain", "normal", "cstrain", "freq", "cstress",
            "g1", "g2", "torque"]  # fmt: skip
    cells = [action, comma(t_seq, 4), comma(t_act, 4)]
    cells += ["" if v.get(k) is None else comma(v[k], 4) for k in keys]
    return ";".join([*cells, "21,00", "1,0000"])


def rspace() -> str:
    """An rSpace sequence: pre-shear at a held rate, rest, flow curve down,
    frequency table, amplitude table and a creep, one action name per row;
    ';'-separated, decimal commas, units inside the column names, UTF-8, CRLF."""
    out = [";".join(RSPACE_COLUMNS)]
    clock = 10.0

    def add(action, times, **cols):
        nonlocal clock
        for k, ta in enumerate(times):
            row = {c: (v[k] if np.ndim(v) else v) for c, v in cols.items()}
            out.append(_rs_row(action, clock + ta, ta, **row))
        clock += times[-1] + 1

    t = np.arange(1.0, 31.0)
    rate = 50.0 * (1 - np.exp(-2 * t))
    s = noisy(hb(rate) * (1 + 0.4 * np.exp(-t / 4)))
    add("Pre Shear Initial", t, stress=s, rate=rate, strain=100 * np.cumsum(rate),
        normal=0.2, torque=s * 4.2e-5)  # fmt: skip
    t = np.arange(1.0, 11.0)
    add("Rest", t, stress=0.0, rate=noisy(0.5 * np.exp(-t), 0.05), normal=0.19)
    r = np.geomspace(100, 0.01, 20)
    s = noisy(hb(r))
    add("Flow Curve Down", np.arange(5.0, 101.0, 5.0), stress=s, rate=r,
        normal=0.2, torque=s * 4.2e-5)  # fmt: skip
    f = np.geomspace(0.01, 10, 15)
    g1, g2 = gel(2 * np.pi * f)
    add("Oscillation Frequency Table", np.cumsum(3 / f), cstrain=100 / np.hypot(g1, g2),
        freq=f, cstress=1.0, g1=noisy(g1), g2=noisy(g2), normal=0.2)  # fmt: skip
    gam = np.geomspace(0.01, 100, 12)
    g1 = 800 / (1 + (gam / 5) ** 1.5)
    g2 = 60 * (1 + (gam / 8) ** 0.8) / (1 + (gam / 40) ** 1.2)
    add(
        "Oscillation Amplitude Table",
        np.arange(10.0, 121.0, 10.0),
        cstrain=gam,
        freq=1.0,
        cstress=gam / 100 * np.hypot(g1, g2),
        g1=noisy(g1),
        g2=noisy(g2),
    )
    t = np.concatenate([[0.0], np.geomspace(0.05, 600, 24)])
    strain = 20 / 250 * (1 + (t / 15) ** 0.4) * 100
    strain[0] = 0.0
    add("Creep", t, stress=20.0, strain=noisy(strain, 0.002), normal=0.2)
    return "\r\n".join(out) + "\r\n"


def main() -> None:
    (HERE / "rheocompass_french.csv").write_bytes(rheocompass_french().encode("utf-16"))
    (HERE / "rheocompass_german.txt").write_bytes(rheocompass_german().encode("utf-16"))
    (HERE / "rspace_sequence.csv").write_bytes(rspace().encode("utf-8"))


if __name__ == "__main__":
    main()
