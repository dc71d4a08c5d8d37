"""Every combination of valid scene keys runs to a complete set of outputs
(issue 21, class 1: valid inputs must not fail after the work).

The options of a scene file (the wells and their parameters, noise, rebirth at 0,
the stress scale given as sigma_y or stress_scale, l_y, the modulus, the strain
scale, tau0, the initial state, every step form, string and table steps, the
[run] and [output] keys) form factors; the cases cover every pair of levels of
every two factors (a greedy pairwise design), so a failure that needs two options
together is met. Each case runs at accuracy "fast" on a short protocol and must
write one consistent set of outputs whose tables hold what the run computed
(before the fix, noise with stress_scale ran all its steps and then failed while
writing summary.json).
"""

import csv
import itertools
import json

import numpy as np
import pytest

from epply_pde.scenes import Scene, SceneError, check_outputs, run_scene

MATERIALS = {
    "power_law": {"well": "power_law", "nu": 2, "eps": 0.007, "l0": 0.8},
    "rebirth_at_0": {"well": "power_law", "nu": 1, "eps": 0.0, "l0": 0},
    "hl": {"well": "top_hat", "tau": 1, "eps": 0.0, "l0": 0, "alpha": 0.2},
    "top_hat": {"well": "top_hat", "tau": 1, "eps": 0.01, "l0": 0.5},
    "smoothed": {"well": "smoothed", "width": 0.1, "tau": 1, "eps": 0.01, "l0": 0.6},
    "noise": {"well": "power_law", "nu": 2, "eps": 0.01, "l0": 0.8, "alpha": 0.05},
}
# sigma_y has a closed form for these only; the others take stress_scale (the
# refusal of sigma_y there is tested below)
SIGMA_Y_OK = {"power_law", "rebirth_at_0", "hl", "top_hat"}
SCALES = {"sigma_y": {"sigma_y": "10 Pa"}, "stress_scale": {"stress_scale": "7 Pa"}}
GEOMETRY = {
    "plain": {},
    "l_y_modulus": {"l_y": 0.5, "modulus": 3.0},
    "strain_scale": {"strain_scale": 0.5},
    "tau0": {"tau0": "22 s"},
}
PROTOCOLS = {
    "probe": [
        "shear at 0.1 1/s until steady",
        "hold stress 0 Pa for 0.5 s",
        "step 1 %",
        "relax for 5 s",
    ],
    "shear_relax": ["shear at 0.5 1/s for 1 s", "relax for 2 s"],
    "oscillate": ["oscillate 5 % at 4 rad/s for 1 cycles"],
    "creep": ["hold stress 15 Pa for 1 s"],
    "tables": [
        {"kind": "shear", "rate": "0.3 1/s", "duration": "1 s"},
        {"step": "relax for 3 s", "record": {"points": 5}},
    ],
    "jumps_only": ["step 2 %"],
    "time_stepped_steady": [
        {"step": "shear at 1 1/s until steady", "shortcut": False, "steady_tol": 1e-4},
        "step -1 %",
        {"kind": "relax", "duration": 1, "record": {"spacing": "linear", "points": 4}},
    ],
}
INITIAL = {"rest": "rest", "post_hop": "post_hop"}
RUN = {
    "plain": {},
    "rtol": {"rtol": 1e-3},
    "progress": {"progress": True},
    "live_plot": {"live_plot": "live.png"},
}
OUTPUT = {  # the cheap levels first: the greedy design fills ties with the first
    "csv_only": {"png": False},
    "nothing_optional": {"csv": False, "png": False},
    "kymograph_only": {"csv": False, "png": False, "kymograph": True},
    "everything": {"csv": True, "png": True, "kymograph": True},
}
FACTORS = {
    "material": MATERIALS,
    "protocol": PROTOCOLS,
    "geometry": GEOMETRY,
    "run": RUN,
    "output": OUTPUT,
    "scale": SCALES,
    "initial": INITIAL,
}


def pairwise(factors: dict) -> list[dict]:
    """A greedy covering design: every pair of levels of every two factors is in
    some case (deterministic: the first uncovered pair seeds the next case)."""
    names = list(factors)
    levels = {n: list(factors[n]) for n in names}
    todo = {
        (a, x, b, y)
        for a, b in itertools.combinations(names, 2)
        for x in levels[a]
        for y in levels[b]
    }

    def gain(case, n, v):
        return sum(
            (m, case[m], n, v) in todo or (n, v, m, case[m]) in todo for m in case
        )

    cases = []
    while todo:
        a, x, b, y = min(todo, key=lambda p: (names.index(p[0]), names.index(p[2]), p))
        case = {a: x, b: y}
        for n in names:
            if n not in case:
                case[n] = max(levels[n], key=lambda v, n=n: gain(case, n, v))
        for p, q in itertools.combinations(names, 2):
            todo.discard((p, case[p], q, case[q]))
            todo.discard((q, case[q], p, case[p]))
        cases.append({n: case[n] for n in names})
    return cases


CASES = pairwise(FACTORS)


def scene_data(case: dict) -> dict:
    mat = {**MATERIALS[case["material"]], "tau0": "1 s", **GEOMETRY[case["geometry"]]}
    scale = case["scale"] if case["material"] in SIGMA_Y_OK else "stress_scale"
    mat.update(SCALES[scale])
    return {
        "scene": {
            "name": "m_" + "_".join(case.values()),
            "description": "scene option matrix",
            "source": "tests/test_scene_matrix.py",
        },
        "material": mat,
        "protocol": {"initial": case["initial"], "steps": PROTOCOLS[case["protocol"]]},
        "run": {"accuracy": "fast", **RUN[case["run"]]},
        "output": OUTPUT[case["output"]],
    }


def test_the_design_covers_every_pair():
    """The covering design is what it says (and small: about the largest product
    of two factors' levels)."""
    names = list(FACTORS)
    for a, b in itertools.combinations(names, 2):
        seen = {(c[a], c[b]) for c in CASES}
        assert len(seen) == len(FACTORS[a]) * len(FACTORS[b]), (a, b)
    assert len(CASES) <= 60


@pytest.mark.parametrize("case", CASES, ids=lambda c: "-".join(c.values()))
def test_every_option_pair_runs_to_a_complete_set(case, tmp_path):
    scene = Scene.from_dict(scene_data(case))
    out = tmp_path / "out"
    res = run_scene(scene, out)
    summary = check_outputs(out)  # every listed file there, with its checksum
    listed = {*summary["files"], "summary.json"}  # summary.json lists the others
    assert listed == {p.name for p in res.files.values()}
    live = {scene.run_options["live_plot"]} - {None}
    assert {p.name for p in out.iterdir() if p.is_file()} == listed | live
    assert not (out / ".unfinished").exists()
    assert summary["steps"][-1]["index"] == len(scene.steps) - 1
    table = res.result.columns
    assert np.all(np.isfinite(table["stress"])) and np.all(np.diff(table["time"]) >= 0)
    assert np.max(np.abs(table["mass"] - 1)) < 1e-8
    if scene.output["csv"]:  # the CSV holds the run's rows, in pascals
        with open(out / "result.csv") as f:
            rows = list(csv.DictReader(f))
        assert len(rows) == len(table["stress"])
        pa = scene.scaling.stress_pa(table["stress"])
        got = np.array([float(r["stress_Pa"]) for r in rows])
        assert np.allclose(got, pa, rtol=1e-11, atol=1e-12 * np.max(np.abs(pa)))
    assert json.loads((out / "summary.json").read_text())["scene"] == scene.name


def test_sigma_y_without_a_closed_form_is_refused_before_the_run():
    """The counterpart: sigma_y where the model yield stress has no closed form
    is refused when the scene is read, in one line naming stress_scale."""
    for name in sorted(set(MATERIALS) - SIGMA_Y_OK):
        data = scene_data({**CASES[0], "material": name})
        data["material"].pop("stress_scale")
        data["material"]["sigma_y"] = "10 Pa"
        with pytest.raises(SceneError, match="give stress_scale") as err:
            Scene.from_dict(data)
        assert "\n" not in str(err.value)
