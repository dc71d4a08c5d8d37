"""py-pde trackers for EP-PLY runs: in plain solve() calls and in protocol runs."""

import h5py
import numpy as np
import pytest
from pde.storage import FileStorage
from pde.trackers.base import TrackerBase

import epply_pde as ep
from epply_pde import trackers as T


def _setup(model, drive):
    grid = ep.make_grid((-8, 8), 400)
    state = ep.steady_state(model, 0.01, grid).field
    return ep.EPPLYPDE(model, drive), state


@pytest.mark.parametrize("solver", ["epply", "euler"])
def test_stress_tracker_in_any_solve(young_foam, solver):
    eq, state = _setup(young_foam, 0.0)
    state.data[:] = np.roll(state.data, -25)  # shifted left: P will creep back
    sigma0 = ep.observables.stress(state, young_foam)
    eq = ep.EPPLYPDE(young_foam, ep.HoldStress(sigma0))
    interrupts = T.log_interrupts(1e-3, 1.0, per_decade=5)
    st = T.StressTracker(eq, interrupts)
    kw = {"dt": 1e-4, "backend": "numba"} if solver == "euler" else {}
    eq.solve(state, t_range=1.0, solver=solver, tracker=[st], **kw)
    tab = st.table()
    assert list(tab) == list(T.COLUMNS)
    assert len(tab["time"]) == 17 and tab["time"][0] == 0
    assert np.max(np.abs(tab["mass"] - 1)) < 1e-10
    # the hold keeps the stress where it started, the strain records the recovery
    assert np.max(np.abs(tab["stress"] - tab["stress"][0])) < 1e-8
    assert tab["strain"][-1] < tab["strain"][1] < 0 or solver == "euler"


def test_geometric_interrupts_span_eight_decades(young_foam):
    eq, state = _setup(young_foam, 0.0)
    st = T.StressTracker(eq, T.log_interrupts(1e-3, 1e5, per_decade=4))
    eq.solve(state, t_range=1e5, solver="epply", tracker=[st])
    t = st.table()["time"]
    assert t[1] == pytest.approx(1e-3) and t[-1] == pytest.approx(1e5)
    assert np.allclose(np.diff(np.log10(t[1:])), 0.25)


def test_kymograph_streams_to_hdf5_and_survives_interruption(tmp_path, young_foam):
    eq, state = _setup(young_foam, 0.0)
    path = tmp_path / "kymo.h5"

    class Stop(TrackerBase):
        def handle(self, field, t):
            if t >= 10:
                raise KeyboardInterrupt  # a user pressing Ctrl-C

    times = T.log_interrupts(1e-3, 1e3, per_decade=10)
    kt = T.kymograph_tracker(times, path)
    eq.solve(state, t_range=1e3, solver="epply", tracker=[kt, Stop(interrupts=times)])
    # frames up to the interruption are on disk, in a file that opens cleanly
    with h5py.File(path, "r") as f:
        n = f["data"].shape[0]
        assert n == 42 and f["data"].shape[1] == 400
    back = FileStorage(path, write_mode="readonly")
    assert len(back) == 42 and back.times[-1] == pytest.approx(10.0)
    assert isinstance(kt.storage.data, h5py.Dataset)  # not an in-memory array


def test_log_time_derivative():
    t = np.geomspace(1e-2, 1e2, 41)
    frames = np.outer(np.log(t) ** 2, np.ones(3))
    d = T.log_time_derivative(t, frames)
    assert np.allclose(d[1:-1, 0], 2 * np.log(t[1:-1]), atol=1e-12)
    with pytest.raises(ValueError, match="positive"):
        T.log_time_derivative(np.array([0.0, 1.0]), frames[:2])


def test_live_plot_writes_files(tmp_path, young_foam):
    eq, state = _setup(young_foam, 0.0)
    st = T.StressTracker(eq, T.log_interrupts(1e-2, 100, per_decade=3))
    live = T.LivePlotTracker(
        tmp_path / "live.png", T.log_interrupts(1e-1, 100, 1), source=st
    )
    eq.solve(state, t_range=100, solver="epply", tracker=[st, live])
    assert live.frames_written == 5
    assert (tmp_path / "live.png").stat().st_size > 5000
    assert not list(tmp_path.glob(".live.png*"))  # no half-written temporaries


def test_protocol_kymograph_file(tmp_path, young_foam):
    from epply_pde.protocols import ResidualStressProbe

    res = ResidualStressProbe(0.01, 1.0, 0.01, 100).run(
        young_foam, kymograph=str(tmp_path / "k.h5")
    )
    files = sorted(p.name for p in tmp_path.glob("k_step*.h5"))
    assert files == ["k_step1.h5", "k_step3.h5"]  # the hold and the reading
    t, x, P = res.kymograph_data("relax")
    assert P.shape == (len(t), len(x))
    assert np.allclose(P.sum(axis=1) * (x[1] - x[0]), 1.0, atol=1e-12)


def test_live_plot_keeps_wall_time_spacing(tmp_path, young_foam):
    """Real-time interrupts: the epply solver advances geometrically, so the tracker
    itself keeps the wall-time spacing (and still draws the final state)."""
    eq, state = _setup(young_foam, 0.0)
    st = T.StressTracker(eq, T.log_interrupts(1e-2, 1e4, per_decade=20))
    live = T.LivePlotTracker(tmp_path / "live.png", "0:10:00", source=st)
    eq.solve(state, t_range=1e4, solver="epply", tracker=[st, live])
    assert live.frames_written == 2  # the first frame and the final one


# ----------------------------------------------------------- in protocol runs


def test_residual_stress_probe_drives_py_pde_trackers(tmp_path, young_foam):
    """pde.DataTracker and pde.PlotTracker(output_file=...) in the paper's probe:
    the tracker sees normalised P at exactly its interrupt times (protocol time,
    across the training, the step and the reading), and the plot file exists while
    the run is still going."""
    import pde

    from epply_pde.protocols import ResidualStressProbe

    times = [0.0, 0.5, 1.0, 2.0, 30.0, 200.0]
    data = pde.DataTracker(
        lambda P, t: (P.integral, P.grid.num_cells), interrupts=times
    )
    png = tmp_path / "P.png"
    plot = pde.PlotTracker(interrupts=[0.5, 100.0], output_file=str(png), show=False)
    seen = []
    watch = pde.trackers.CallbackTracker(
        lambda P, t: seen.append((t, png.exists())), interrupts=[0.7, 150.0]
    )
    probe = ResidualStressProbe(0.01, 1.0, 0.01, 200.0)
    res = probe.run(young_foam, accuracy="fast", tracker=[data, plot, watch])
    assert data.times == times
    mass = np.array([d[0] for d in data.data])
    assert np.allclose(mass, 1.0, rtol=0, atol=1e-12)
    assert {d[1] for d in data.data} == {res.info["cells"]}  # the run's grid
    assert seen == [(0.7, True), (150.0, True)]  # written during the run
    assert png.stat().st_size > 1000


def test_frames_are_the_state_at_their_times(tmp_path, young_foam):
    """A relaxation takes geometric steps; a frame at t must be P at t, not at the
    nearest step. Frames of FileStorage(...).tracker with GeometricInterrupts
    against the final state of the same protocol stopped at exactly t (with the same
    stops before t, so the same steps: equal to round-off)."""
    import pde
    from pde.trackers.interrupts import GeometricInterrupts

    from epply_pde.protocols import Protocol, Record, Relax

    stops = (0.3, 3.0, 30.0, 300.0)
    head = ["shear at 0.01 until steady", "step 0.05"]
    protocol = Protocol([*head, Relax(300, record=Record(times=stops))])
    grid = protocol.grid_for(young_foam, "fast")
    writer = pde.FileStorage(tmp_path / "frames.h5")  # py-pde's storage and tracker
    protocol.run(
        young_foam,
        accuracy="fast",
        grid=grid,
        tracker=writer.tracker(GeometricInterrupts(0.3, 10.0)),
    )
    writer.close()
    storage = pde.FileStorage(tmp_path / "frames.h5", write_mode="read_only")
    assert np.allclose(storage.times, stops)
    for t, frame in zip(storage.times, storage.data):
        before = tuple(x for x in stops if x < t - 1e-9)
        upto = Protocol([*head, Relax(float(t), record=Record(times=before))])
        res = upto.run(young_foam, accuracy="fast", grid=grid)
        want = res.final.values_on(res.grid.cell_coords[0, 0])
        assert np.max(np.abs(frame - want)) < 1e-13 * want.max(), t
        assert frame.sum() * grid.discretization[0] == pytest.approx(1.0, abs=1e-12)


def test_live_plot_ends_on_the_final_state(tmp_path, young_foam):
    """With a wall-time spacing longer than the run, the live plot draws the first
    frame and then the final state (not a frame thousands of time units early)."""
    from epply_pde.protocols import Creep, ResidualStressProbe

    live = T.LivePlotTracker(tmp_path / "live.png", interrupts="1:00:00")
    res = ResidualStressProbe(0.01, 1.0, 0.01, 1e4).run(
        young_foam, accuracy="fast", tracker=live
    )
    assert live.frames_written == 2
    t, P = live.last_frame
    assert t == res["time"][-1] == 1e4 + 1
    assert np.array_equal(P, res.final.values_on(res.grid.cell_coords[0, 0]))
    # the rows of a protocol run feed its stress panel; composed protocols too
    stress = T.StressTracker(interrupts=[0.0, 5.0, 10.0])
    res = Creep(0.2, 10.0).run(young_foam, accuracy="fast", tracker=[stress])
    tab = stress.table()
    assert np.allclose(tab["time"], [0, 5, 10])
    # at a jump (the load at t = 0) trackers see the state after it
    for t, s in zip(tab["time"], tab["strain"]):
        k = np.nonzero(np.abs(res["time"] - t) < 1e-12)[0]
        if k.size:
            assert s == pytest.approx(res["strain"][k[-1]], abs=1e-12)
    assert np.allclose(tab["stress"], 0.2, atol=1e-12) and tab["strain"][-1] > 0.2


# ------------------------------------------------------- one run, one answer

ONE_RUN = {
    "probe": ("ResidualStressProbe", (0.01, 1.0, 0.01, 100.0)),
    "start-up": ("StartUp", (0.1, 3.0)),
    "creep": ("Creep", (0.5, 20.0)),
    "creep to steady flow": ("Creep", (1.5, 20.0)),
}


@pytest.mark.parametrize("accuracy", ["fast", "default"])
@pytest.mark.parametrize("name", list(ONE_RUN))
def test_trackers_see_the_states_of_the_rows(young_foam, name, accuracy):
    """One run, one answer: at every time a row is recorded, a StressTracker and
    py-pde's DataTracker (the stress and the mass of the field it is handed) agree
    with the run's own rows to 1e-12: across the step of a probe (trackers see the
    state after a jump, the last row at that time), in the relaxation (whose rows
    hold the exact survivor sum), during a steady flow that is continued exactly,
    and with interrupts of their own between the rows."""
    import pde

    from epply_pde import protocols
    from epply_pde.observables import mass, stress

    kind, args = ONE_RUN[name]
    protocol = getattr(protocols, kind)(*args)
    base = protocol.run(young_foam, accuracy=accuracy)
    times = sorted(set(base["time"]))
    extra = list(times[-1] * (np.arange(22) + 0.37) / 22)  # between the rows
    if base.steps[-1].steady_from is not None:  # and where steady flow begins
        extra.append(base.steps[-1].steady_from)
    interrupts = sorted(set(times) | set(extra))
    st = T.StressTracker(interrupts=interrupts)
    data = pde.DataTracker(
        lambda P, t: (t, stress(P, young_foam), mass(P)), interrupts=interrupts
    )
    res = protocol.run(young_foam, accuracy=accuracy, tracker=[st, data])
    if name == "creep to steady flow":
        assert res.steps[-1].steady_from is not None  # the case is exercised
    tab = st.table()
    assert np.array_equal(tab["time"], interrupts)
    seen = {t: i for i, t in enumerate(tab["time"])}
    for t in times:
        last = np.nonzero(res["time"] == t)[0][-1]  # after a jump, if any
        i = seen[t]
        for c in T.COLUMNS:
            assert tab[c][i] == pytest.approx(res[c][last], rel=0, abs=1e-12), (c, t)
        assert data.data[i][0] == t
        assert data.data[i][1] == pytest.approx(res["stress"][last], abs=1e-12), t
        assert data.data[i][2] == pytest.approx(res["mass"][last], abs=1e-12), t
