"""Fuzzing the scene loader (issue 21): any TOML text gives a Scene or a one-line
SceneError, never another exception.

Three generators: arbitrary text; scene-shaped tables whose keys come from the
real vocabulary (and a few strangers) and whose values are of any TOML type; and
the shipped materials with one value replaced. Whatever comes out must be a
Scene (which then reports itself: labels, TOML, fingerprint, and holds nothing
the run would refuse later, such as a live plot in no image format) or a
SceneError whose message is one line.
"""

import math

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from epply_pde.io import figure_format
from epply_pde.scenes import Scene, SceneError, dumps_toml, load_scene, material_text

SETTINGS = settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)

KEYS = {
    "scene": ["name", "description", "source", "stranger"],
    "material": [
        "well",
        "nu",
        "eps",
        "tau",
        "width",
        "l0",
        "l_y",
        "modulus",
        "tau0",
        "sigma_y",
        "stress_scale",
        "strain_scale",
        "alpha",
        "stranger",
    ],
    "protocol": ["initial", "steps", "stranger"],
    "run": ["accuracy", "preset", "rtol", "progress", "live_plot", "stranger"],
    "output": ["folder", "csv", "png", "kymograph", "stranger"],
}
WORDS = [
    "power_law", "top_hat", "smoothed", "rest", "post_hop", "fast", "default",
    "22 s", "12 Pa", "1 %", "-1 Pa", "0 s", "1e400 s", "nan Pa", "inf", "1 1/s",
    "live.png", "live.xyz", "out", "", "../x", ".hidden", "a/b",
]  # fmt: skip
STEPS = [
    "shear at 0.1 1/s until steady", "shear at 0 1/s until steady",
    "shear at 0.5 1/s for 2 s", "hold stress 0 Pa for 1 s", "hold stress 5 Pa for -1 s",
    "step 1 %", "step 1e308", "relax for 10 s", "relax for 1e300 s",
    "relax for 1e-320 s", "oscillate 1 % at 1 rad/s for 2 cycles",
    "oscillate 1 % at 1 rad/s for 1e9 cycles", "jump to 3", "relax",
]  # fmt: skip

scalars = st.one_of(
    st.booleans(),
    st.integers(-(10**20), 10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(WORDS),
    st.text(max_size=12),
)
step_tables = st.dictionaries(
    st.sampled_from(
        [
            "kind",
            "step",
            "rate",
            "duration",
            "stress",
            "strain",
            "amplitude",
            "omega",
            "cycles",
            "record",
            "shortcut",
            "steady_tol",
            "stranger",
        ]
    ),
    st.one_of(
        scalars,
        st.sampled_from(STEPS),
        st.dictionaries(
            st.sampled_from(["spacing", "points", "first", "times", "x"]),
            st.one_of(scalars, st.lists(scalars, max_size=4)),
            max_size=3,
        ),
    ),
    max_size=4,
)
values = st.one_of(
    scalars,
    st.lists(st.one_of(st.sampled_from(STEPS), scalars, step_tables), max_size=5),
)


@st.composite
def scenes(draw):
    data = {}
    for section in draw(st.lists(st.sampled_from(list(KEYS)), unique=True)):
        keys = draw(st.lists(st.sampled_from(KEYS[section]), unique=True, max_size=8))
        data[section] = {k: draw(values) for k in keys}
    return data


def loads_or_refuses(text: str):
    """The property: a Scene, or a SceneError of one line."""
    try:
        scene = load_scene(text)
    except SceneError as err:
        msg = str(err)
        assert msg and "\n" not in msg, msg
        return None
    assert isinstance(scene, Scene)
    scene.labels(), scene.fingerprint(), scene.to_toml()
    live = scene.run_options["live_plot"]
    if live:  # what the run would refuse, the loader refuses (not found late)
        figure_format(live)
    return scene


@SETTINGS
@given(st.text(max_size=300))
def test_any_text(text):
    loads_or_refuses("[scene]\n" + text)  # a leading table: read as TOML text


@SETTINGS
@given(scenes())
def test_scene_shaped_tables(data):
    try:
        text = dumps_toml(data)
    except TypeError:  # a value our writer has no TOML for: not a case
        return
    loads_or_refuses(text + "\n")


@st.composite
def one_change(draw):
    section = draw(st.sampled_from(["material", "run", "output"]))
    key = draw(st.sampled_from([k for k in KEYS[section] if k != "stranger"]))
    value = draw(st.one_of(TYPICAL.get(key, scalars), scalars))
    return section, key, value


# values a person would type for some keys (file names, levels, quantities)
TYPICAL = {
    "live_plot": st.sampled_from(
        ["live.png", "live.xyz", "live", "live.PDF", "x.svg", "", " ", "a/b.png"]
    ),
    "accuracy": st.sampled_from(["fast", "default", "accurate", "quick", ""]),
    "folder": st.sampled_from(["out", "", "a/b", "..", ".hidden", "x" * 300]),
    "tau0": st.sampled_from(["22 s", "0 s", "-1 s", "1 Pa", "1e-320 s", "1e308 s"]),
    "sigma_y": st.sampled_from(["12 Pa", "0 Pa", "1 s", "1e308 Pa", "nan Pa"]),
}


def _literal(value) -> str:
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return dumps_toml({"x": {"v": value}}).splitlines()[1][4:]


@settings(SETTINGS, max_examples=400)
@given(st.sampled_from(["young_foam", "old_foam", "carbopol"]), one_change())
@example("young_foam", ("run", "live_plot", "live.xyz"))  # the example
@example("carbopol", ("material", "alpha", 0.1))  # noise: sigma_y has no closed form
def test_a_material_with_one_value_changed(name, change):
    """A shipped material with one key of [material], [run] or [output] set to
    any value (or added)."""
    section, key, value = change
    lines = material_text(name).splitlines()
    at = lines.index(f"[{section}]")
    end = next((i for i in range(at + 1, len(lines)) if lines[i].startswith("[")), None)
    end = len(lines) if end is None else end
    body = [ln for ln in lines[at + 1 : end] if not ln.startswith(f"{key} =")]
    lines[at + 1 : end] = [f"{key} = {_literal(value)}", *body]
    loads_or_refuses("\n".join(lines) + "\n")


@pytest.mark.parametrize(
    "text",
    [
        "[material]\nl0 = 0.8\ntau0 = '1e-320 s'\nstress_scale = '1 Pa'\n"
        "[protocol]\nsteps = ['relax for 1 s']\n",
        "[material]\nl0 = 0.8\ntau0 = '1 s'\nstress_scale = '1e308 Pa'\n"
        "[protocol]\nsteps = ['hold stress 1e308 Pa for 1 s']\n",
        "[material]\nl0 = 1e300\ntau0 = '1 s'\nsigma_y = '1 Pa'\n"
        "[protocol]\nsteps = ['step 1 %']\n",
        "[protocol]\nsteps = [{record = {points = 0}}]\n",
    ],
)
def test_extreme_values_found_by_the_fuzzer(text):
    loads_or_refuses(text)
