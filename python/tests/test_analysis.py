"""Equations, modes, frequency responses, simulations and random-road RMS, each against the command
line or an independent computation (numpy, python-control)."""

import json
import threading
import time

import numpy as np
import pandas as pd
import pytest

import qov
from conftest import read_csv_exact, require


def test_equations_are_what_qov_show_prints(cli):
    model = qov.Model.builtin("quarter-2dof")
    eqs = model.equations()
    shown = cli("show", "quarter-2dof").stdout
    block = shown.split("Newton's equations\n", 1)[1].split("\n\n", 1)[0]
    assert [line.strip() for line in block.splitlines()] == [e.text for e in eqs]
    assert [e.dof for e in eqs] == ["zsp", "zu"]
    latex = eqs._repr_latex_()
    assert latex.startswith("$$\\begin{aligned}") and latex.endswith("\\end{aligned}$$")
    assert latex.count("&=") == len(eqs) == 2
    assert eqs.latex_document == cli("show", "quarter-2dof", "--format", "latex").stdout
    assert model._repr_latex_() == latex


def test_modes_equal_qov_modes(cli):
    model = qov.Model.builtin("quarter-7dof")
    df = model.modes()
    ref = json.loads(cli("modes", "quarter-7dof", "--format", "json").stdout)
    osc = df[df["kind"] == "oscillating"]
    assert len(osc) == len(ref["modes"])
    for (_, row), m in zip(osc.iterrows(), ref["modes"]):
        assert row["frequency_hz"] == m["frequency_hz"]
        assert row["damping_ratio"] == m["damping_ratio"]
        assert row["dominant"] == m["dominant"]
        assert row["eigenvalue"] == complex(*m["eigenvalue"])
    assert df.attrs["units"]["frequency_hz"] == "Hz"


def test_to_control_poles_equal_the_modes():
    control = require("control")
    model = qov.Model.builtin("quarter-7dof")
    sys = model.to_control()
    assert isinstance(sys, control.StateSpace)
    assert list(sys.state_labels) == model.ss().states
    assert list(sys.input_labels) == model.ss().inputs
    assert list(sys.output_labels) == model.ss().outputs
    ours = np.sort_complex(model.poles())
    theirs = np.sort_complex(sys.poles())
    assert ours.shape == theirs.shape
    np.testing.assert_allclose(theirs, ours, rtol=1e-12, atol=0)


def test_freq_equals_qov_freq_csv(cli, tmp_path):
    model = qov.Model.builtin("quarter-7dof")
    f = [0.5, 1.0, 2.0, 5.0, 11.0]
    df = model.freq(f)
    csv = cli("freq", "quarter-7dof", "--at", ",".join(map(str, f)), "--format", "csv").stdout
    path = tmp_path / "f.csv"
    path.write_text(csv)
    ref = read_csv_exact(path, "frequency_hz")
    np.testing.assert_array_equal(df.index.to_numpy(), ref.index.to_numpy())
    for out in df.columns:
        np.testing.assert_allclose(np.abs(df[out]).to_numpy(), ref[out].to_numpy(), rtol=1e-14, atol=0)
        phase = np.degrees(np.angle(df[out].to_numpy()))
        phase = np.where(phase <= -180.0, phase + 360.0, phase)
        np.testing.assert_allclose(phase, ref[f"{out}_phase_deg"].to_numpy(), rtol=0, atol=1e-10)
    assert df.attrs["units"]["zsp"] == "m/m"
    assert df.attrs["input"] == "zr"


def test_freq_equals_the_transfer_function_of_the_state_space():
    model = qov.Model.builtin("quarter-2dof")
    s = model.ss()
    f = np.array([0.3, 1.0, 3.0, 12.0])
    df = model.freq(f, input="fd")
    j = s.inputs.index("fd")
    for k, hz in enumerate(f):
        jw = 2j * np.pi * hz
        h = s.C @ np.linalg.solve(jw * np.eye(len(s.states)) - s.A, s.B[:, j]) + s.D[:, j]
        np.testing.assert_allclose(df.iloc[k].to_numpy(), h, rtol=1e-10, atol=1e-14)
    assert df.attrs["units"]["zsp"] == "m/N"


def test_simulate_equals_qov_sim_out_csv_exactly(cli, tmp_path):
    model = qov.Model.builtin("quarter-7dof").set(ksp=25e3)
    run = model.simulate(road="bump:height=0.05", controller="skyhook:csky=2500", duration=2.0, dt=1e-3)
    cli("sim", "quarter-7dof", "--set", "ksp=25000", "--road", "bump:height=0.05", "--controller", "skyhook",
        "--csky", "2500", "--duration", "2", "--dt", "0.001", "--out", tmp_path)
    ref = read_csv_exact(tmp_path / "timeseries.csv", "time")
    assert list(run.df.columns) == list(ref.columns)
    np.testing.assert_array_equal(run.df.index.to_numpy(), ref.index.to_numpy())
    np.testing.assert_array_equal(run.df.to_numpy(), ref.to_numpy())
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    zsp = run.metrics["metrics"]["zsp"]
    assert zsp["rms"] == _find(metrics, "zsp")["rms"]
    assert run.df.attrs["units"]["zsp_dot"] == "m/s" and run.df.attrs["units"]["time"] == "s"
    assert run.df.attrs["units"]["fd"] == "N"


def _find(metrics, name):
    """The metrics of output `name` in the CLI's metrics.json, wherever its layout keeps them."""
    stack = [metrics]
    while stack:
        node = stack.pop()
        if isinstance(node, dict):
            if name in node and isinstance(node[name], dict) and "rms" in node[name]:
                return node[name]
            stack.extend(node.values())
        elif isinstance(node, list):
            stack.extend(node)
    raise KeyError(name)


def test_passive_simulation_agrees_with_python_control_forced_response():
    control = require("control")
    model = qov.Model.builtin("quarter-2dof")
    run = model.simulate(road="bump", controller="passive", duration=2.0, dt=1e-4)
    s = model.ss()
    t = run.df.index.to_numpy()
    u = np.zeros((len(s.inputs), len(t)))
    u[s.inputs.index("zr")] = run.df["zr"].to_numpy()
    response = control.forced_response(model.to_control(), T=t, U=u)
    zsp = response.outputs[s.outputs.index("zsp")]
    # RK4 at 1e-4 s against python-control's exact discretisation of the road sampled at the same
    # times and interpolated linearly: the 3 cm raised-cosine bump is smooth, so they agree to 1e-8 m
    # (measured 1.8e-9 m), and the road really moved the body (it rises by centimetres).
    assert np.abs(zsp).max() > 0.01
    np.testing.assert_allclose(run.df["zsp"].to_numpy(), zsp, rtol=0, atol=1e-8)


def test_roads_and_controllers_as_objects_equal_their_spec_strings():
    model = qov.Model.builtin("quarter-2dof")
    a = model.simulate(road=qov.Road("bump", height=0.05), controller=qov.Controller("skyhook", csky=2500.0, semi_active=True), duration=1.0, dt=1e-3)
    b = model.simulate(road="bump:height=0.05", controller="skyhook:csky=2500,semi_active", duration=1.0, dt=1e-3)
    assert str(qov.Controller("skyhook", csky=2500.0, semi_active=True)) == "skyhook:csky=2500.0,semi_active"
    pd.testing.assert_frame_equal(a.df, b.df)
    assert a.metrics == b.metrics
    with pytest.raises(qov.Error, match="skyhok|skyhook"):
        model.simulate(controller="skyhok")


def test_skyhook_lowers_the_body_rms_on_the_bump():
    model = qov.Model.builtin("quarter-7dof")
    passive = model.simulate(road="bump", controller="passive", duration=3.0, dt=1e-3).metrics
    skyhook = model.simulate(road="bump", controller="skyhook:csky=2500", duration=3.0, dt=1e-3).metrics
    assert skyhook["metrics"]["zsp"]["rms"] < passive["metrics"]["zsp"]["rms"]


def test_random_road_rms_equals_qov_freq_rms(cli):
    model = qov.Model.builtin("quarter-2dof")
    ours = model.random_road_rms("C", 20.0)
    ref = json.loads(cli("freq", "quarter-2dof", "--rms", "--road", "iso8608:class=C,speed=20", "--format", "json").stdout)
    assert ours == ref["rms"]


def test_a_long_simulation_releases_the_gil():
    model = qov.Model.builtin("quarter-7dof")
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    other = threading.Thread(target=count)
    started = time.perf_counter()
    other.start()
    try:
        model.simulate(road="bump", duration=5.0, dt=1e-4, every=1000)
    finally:
        done.set()
        other.join()
    elapsed = time.perf_counter() - started
    during = [t for t in ticks if t - started < elapsed]
    # With the GIL held the other thread would not run at all during the call; released, it ticks
    # about every millisecond (allow a tenth of that on a busy machine).
    assert elapsed > 0.05, "the simulation is long enough to tell"
    assert len(during) > 0.1 * elapsed / 0.001, (len(during), elapsed)


def test_freq_with_a_controller_equals_qov_freq_sine_sweep(cli, tmp_path):
    model = qov.Model.builtin("quarter-7dof")
    f = [1.0, 2.0, 5.0]
    df = model.freq(f, controller="skyhook:csky=2500")
    path = tmp_path / "sweep.csv"
    path.write_text(cli("freq", "quarter-7dof", "--controller", "skyhook", "--csky", "2500", "--at", "1,2,5", "--format", "csv").stdout)
    ref = read_csv_exact(path, "frequency_hz")
    assert df.attrs["method"] == "sine sweep"
    for out in df.columns:
        np.testing.assert_allclose(df[out].to_numpy(), ref[out].to_numpy(), rtol=1e-12, atol=0)
    # Skyhook lowers the body's resonance against the linear passive response.
    passive = np.abs(model.freq([1.0]))
    assert df.loc[1.0, "zsp"] < passive.loc[1.0, "zsp"]
