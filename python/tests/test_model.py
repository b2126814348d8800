"""Loading models, their parameters, set(), the state space and model-file errors."""

import json
import pickle

import numpy as np
import pytest

import qov


def test_builtin_models_load_and_name_themselves():
    assert "quarter-7dof" in qov.builtins()
    model = qov.Model.builtin("quarter-7dof")
    assert model.name == "quarter_7dof"
    assert "quarter-7dof" in model.source


def test_unknown_builtin_is_an_error_naming_the_builtins():
    with pytest.raises(qov.Error, match="quarter-7dof"):
        qov.Model.builtin("quarter-7dfo")


def test_parameters_have_value_unit_and_description():
    p = qov.Model.builtin("quarter-7dof").parameters
    assert p["ksp"].unit == "N/m"
    assert p["ksp"].value > 0
    assert p["m1"] == qov.Parameter(6.184, "kg", "head mass", "mass")


def test_set_returns_a_new_model_and_leaves_the_old_one():
    model = qov.Model.builtin("quarter-7dof")
    before = model["ksp"]
    stiffer = model.set(ksp=25e3)
    assert stiffer["ksp"] == 25e3
    assert model["ksp"] == before
    with pytest.raises(qov.Error, match="ksp"):
        model.set(kps=1.0)


def test_ss_equals_the_cli_json_exactly(cli):
    model = qov.Model.builtin("quarter-7dof").set(ksp=25e3)
    s = model.ss()
    ref = json.loads(cli("ss", "quarter-7dof", "--set", "ksp=25000", "--format", "json").stdout)
    assert s.states == ref["states"] and s.outputs == ref["outputs"]
    assert s.inputs[: len(ref["inputs"])] == ref["inputs"]
    np.testing.assert_array_equal(s.A, np.array(ref["A"]))
    np.testing.assert_array_equal(s.C, np.array(ref["C"]))
    np.testing.assert_array_equal(s.B[:, : len(ref["inputs"])], np.hstack([np.array(ref["Bu"]), np.array(ref["Bw"])]))
    np.testing.assert_array_equal(s.D[:, : len(ref["inputs"])], np.array(ref["D"]))
    assert s.raw == ref


def test_ss_matrices_are_the_quarter_car_by_hand():
    # The 2-DOF quarter car: A from the masses and the spring and damper constants, independently.
    model = qov.Model.builtin("quarter-2dof")
    p = {k: v.value for k, v in model.parameters.items()}
    s = model.ss()
    ms, mu = p["ms"], p["mu"]
    ks, cs, kt = p["ksp"], p["csp"], p["kt"]
    expected = np.array([
        [0, 1, 0, 0],
        [-ks / ms, -cs / ms, ks / ms, cs / ms],
        [0, 0, 0, 1],
        [ks / mu, cs / mu, -(ks + kt) / mu, -cs / mu],
    ])
    np.testing.assert_allclose(s.A, expected, rtol=1e-12, atol=0)


def test_a_broken_model_raises_model_error_with_line_and_column(tmp_path, cli):
    path = tmp_path / "broken.qov"
    path.write_text("model broken\nparam ms = 400 kg\nmass body dof = zs mass = mss\n")
    with pytest.raises(qov.ModelError) as info:
        qov.Model.from_file(path)
    err = info.value
    assert isinstance(err, qov.Error)
    assert err.diagnostics, "the diagnostics are listed"
    d = err.diagnostics[0]
    assert (d.file, d.line) == (str(path), 3)
    assert d.column == "mass body dof = zs mass = mss".index("mss") + 1
    assert f"{path}:3:{d.column}" in str(err)
    # The message is what the command line prints.
    printed = cli("check", path, check=False)
    assert printed.returncode != 0
    assert str(err).strip() == printed.stderr.strip()


def test_model_error_from_text_counts_every_error():
    text = "model two\nparam ms = 400 kgg\nparam mu = 40 kgg\n"
    with pytest.raises(qov.ModelError) as info:
        qov.Model.from_text(text, "two.qov")
    assert [(d.line, d.column) for d in info.value.diagnostics] == [(2, 16), (3, 15)]
    assert "two.qov:2:16" in str(info.value)


def test_from_text_and_from_file_give_the_same_state_space(tmp_path):
    builtin = qov.Model.builtin("quarter-2dof")
    from_text = qov.Model.from_text(_builtin_text("quarter-2dof"), "q2.qov")
    path = tmp_path / "q2.qov"
    path.write_text(_builtin_text("quarter-2dof"))
    from_file = qov.Model.from_file(path)
    np.testing.assert_array_equal(from_text.ss().A, builtin.ss().A)
    np.testing.assert_array_equal(from_file.ss().A, builtin.ss().A)


def test_models_pickle_with_their_parameters():
    model = qov.Model.builtin("quarter-7dof").set(ksp=22e3)
    back = pickle.loads(pickle.dumps(model))
    assert back["ksp"] == 22e3
    np.testing.assert_array_equal(back.ss().A, model.ss().A)


def _builtin_text(name):
    from pathlib import Path

    return (Path(__file__).resolve().parents[2] / "models" / f"{name}.qov").read_text()
