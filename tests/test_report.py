"""Renderers and writers moved out of cli.py (issue 11), tested where they live."""

from __future__ import annotations

import io
import math
import os

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from rich.console import Console

from auvform.certification import CertifyResult, Check
from auvform.report.json import tidy_decimal
from auvform.report.junit import render_junit
from auvform.report.outputs import OutputError, check_dir_target, check_file_target, save_npz
from auvform.report.simulation import render_simulation, simulation_title
from auvform.report.text import render_result
from auvform.simulate import SimulationResult


def _result(holds):
    return CertifyResult(
        file="f.yaml",
        name="n",
        verdict="inconclusive",
        checks=(Check("switching", holds, "[bold]not markup[/bold]"),),
        witness=None,
        message="m",
    )


def test_undecided_rows_and_no_markup_from_files():
    buf = io.StringIO()
    render_result(_result(None), Console(file=buf, width=120))
    text = buf.getvalue()
    assert "undecided" in text and "[bold]not markup[/bold]" in text
    xml = render_junit([_result(None)], [1.25])
    assert 'time="1.250"' in xml and "switching: undecided" in xml


@given(st.floats(1e-3, 1e3), st.floats(1e-3, 1e3), st.integers(2, 50))
def test_tidy_decimal_is_the_intended_linspace_value(a, b, n):
    lo, hi = sorted((round(a, 3), round(b, 3)))
    for x in np.linspace(lo, hi, n):
        t = tidy_decimal(float(x))
        assert abs(t - x) <= 1e-11 * abs(x)  # never moves a gain by more than rounding
        assert len(repr(t)) <= len(repr(float(x)))
    assert repr(tidy_decimal(float(np.linspace(0.1, 0.5, 3)[1]))) == "0.3"


def test_check_file_target(tmp_path):
    with pytest.raises(OutputError, match="is a folder"):
        check_file_target(tmp_path, "--x")
    with pytest.raises(OutputError, match="does not exist"):
        check_file_target(tmp_path / "no" / "f.txt", "--x")
    with pytest.raises(OutputError, match=r"\.npz"):
        check_file_target(tmp_path / "f.xlsx", "--x", (".npz",))
    assert check_file_target(tmp_path / "f.npz", "--x", (".npz",)) == tmp_path / "f.npz"
    with pytest.raises(OutputError, match="not a folder"):
        f = tmp_path / "file"
        f.write_text("")
        check_dir_target(f, "--plot")
    with pytest.raises(OutputError, match="does not exist"):
        check_dir_target(tmp_path / "a" / "b", "--plot")


def test_save_npz_writes_the_name_given(tmp_path):
    p = tmp_path / "cert.bin"
    save_npz(p, {"P": np.eye(2)}, "--x")
    assert os.listdir(tmp_path) == ["cert.bin"]
    with np.load(p) as data:
        assert np.array_equal(data["P"], np.eye(2))


def _sim(error, tol=1.0, T=1.0):
    error = np.asarray(error, dtype=float)[None, :]
    K = error.shape[1]
    return SimulationResult(
        t=np.arange(K) * T, leader=np.zeros((K, 5)), followers=np.zeros((K, 1, 5)),
        leader_velocity=np.zeros((K, 5)), follower_velocity=np.zeros((K, 1, 5)),
        follower_error=error.T, error=error, delays=None, topology=np.zeros(K - 1, int),
        topology_names=("a",), diverged_at=np.array([np.nan]), tolerance=np.array([tol]),
        T=T, offsets=np.zeros((1, 3)), path="line", dims=2,
    )  # fmt: skip


def test_settling_is_the_last_entry_into_the_band():
    r = _sim([5, 0.5, 0.5, 3.0, 2.0, 0.9, 0.8, 0.7])  # in at 1, out at 3, in for good at 5
    assert r.settling_time[0] == 5.0
    assert r.max_error_after_settling[0] <= 1.0
    assert r.converged[0]


def test_leaving_the_band_is_not_converged():
    r = _sim([5, 0.5, 0.5, 0.6, 0.9, 3.0])
    assert math.isnan(r.settling_time[0]) and not r.converged[0]


def test_growing_error_is_diverging_not_converged():
    r = _sim(list(10 * 1.02 ** np.arange(400)), tol=0.5)
    s = r.summary()
    assert r.growing[0] and not s["converged"] and s["settling_time"] is None
    s["file"] = "f.yaml"
    assert simulation_title(s) == "DIVERGING"
    buf = io.StringIO()
    render_simulation(s, Console(file=buf, width=120))
    assert "DIVERGING" in buf.getvalue() and "never" in buf.getvalue()


def test_error_axis_spans_the_useful_range():
    from auvform.plot import ERROR_DECADES, error_axis_limits

    errors = np.array([20.0, 1.0, 1e-13, 1e-47, 0.0])  # converged to rounding, and a ρᵏ line
    lo, hi = error_axis_limits(errors, tolerance=0.4)
    assert lo >= 0.4 * 10**-ERROR_DECADES / 2 and lo < 0.4 / 10
    assert 20.0 < hi <= 40.0
    lo, hi = error_axis_limits(np.array([5.0, 3.0, 2.0]), tolerance=0.4)  # never reaches it
    assert lo <= 0.2 and hi == 10.0


def test_each_check_says_its_method_in_json_and_text():
    from auvform.report.json import result_to_dict

    r = CertifyResult(
        file="f.yaml",
        name="n",
        verdict="certified",
        checks=(
            Check("switching", True, "JSR ≤ 0.99", method="common quadratic Lyapunov function"),
            Check("exact", True, "Schur stable", method="exact [rational]"),
            Check("paper", True, "holds"),
        ),
        witness=None,
        message="m",
    )
    doc = result_to_dict(r)
    assert [c["method"] for c in doc["checks"]] == [
        "common quadratic Lyapunov function",
        "exact [rational]",
        None,
    ]
    buf = io.StringIO()
    render_result(r, Console(file=buf, width=200))
    text = buf.getvalue()
    assert "[common quadratic Lyapunov function]" in text and "[exact [rational]]" in text
