"""REMUS 100 maneuvers against the peer model and Prestero's thesis; the guidance layer's parts."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from auvform.cli import app
from auvform.control import consensus_input
from auvform.plants.guidance import Autopilot, batched_consensus, rpm_for_speed, shape_reference
from auvform.plants.maneuver import maneuver
from auvform.plants.remus100 import Remus100, params

# Fossen's PythonVehicleSimulator remus100, the values `python bench/remus.py --peer DIR --json`
# printed for the peer (PythonVehicleSimulator at commit c717e07, the bench's protocol: 60 s of
# straight running from 1 m/s, the execute, 60 s; sample time 0.02 s; means over the last 5 s).
PEER = {
    "rudder 10": (
        {"rudder": 10.0},
        {"speed": 2.5283, "yaw_rate": 5.8936, "turning_radius": 24.552,
         "tactical_diameter": 49.008, "advance": 26.104, "transfer": 22.208, "pitch": -0.60011,
         "depth_rate": 0.019729, "roll": 2.539},
    ),
    "rudder -10": (
        {"rudder": -10.0},
        {"speed": 2.5283, "yaw_rate": -5.8937, "turning_radius": 24.577,
         "tactical_diameter": 49.056, "advance": 26.121, "transfer": 22.228, "pitch": -0.22874,
         "depth_rate": 0.0088319, "roll": -0.47785},
    ),
    "stern 5": (
        {"stern_plane": 5.0},
        {"speed": 2.5496, "pitch": -20.857, "depth_rate": 0.88037, "roll": 1.0925},
    ),
    "rudder 10 stern 5": (
        {"rudder": 10.0, "stern_plane": 5.0},
        {"speed": 2.5243, "yaw_rate": 5.8737, "turning_radius": 21.667,
         "tactical_diameter": 43.39, "advance": 24.239, "transfer": 19.627, "pitch": -20.579,
         "depth_rate": 0.85597, "roll": 2.4889},
    ),
    "zigzag 10": (
        {"zigzag": 10.0},
        {"speed": 2.5349, "first_overshoot": 1.1785, "second_overshoot": 0.93083,
         "period": 6.16},
    ),
}  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(PEER))
def test_fossen_set_matches_the_peer(case):
    """Every quantity within 0.5 % of the peer (the bench measures 0.012 % at most)."""
    kw, want = PEER[case]
    res = maneuver("fossen", 1525, settle=60.0, duration=60.0, **kw)
    for q, w in want.items():
        got = getattr(res, q)
        assert got is not None and abs(got - w) <= 0.005 * abs(w), (q, got, w)


def test_straight_running_heels_to_the_propeller_torque():
    """In straight running (v = p = q = r = 0) the roll row reduces to
    −z_g W sin φ + K_prop(n, U) = 0: the heel balances the propeller torque."""
    p = params("fossen")
    res = maneuver("fossen", 1525, settle=40.0, duration=5.0)
    torque = float(p.torque(np.array([1525.0]), np.array([res.speed]))[0])
    assert res.roll == pytest.approx(math.degrees(math.asin(torque / (p.zg * p.W))), abs=1e-4)
    assert res.roll > 0.5 and res.turning_radius is None  # Fossen's propeller heels it to starboard


@pytest.mark.slow
def test_diving_turn_radius_is_the_horizontal_path():
    """In a diving turn U/|r| overstates the horizontal radius (the speed's vertical part and
    the body-axis rate): the reported radius is the circle the track draws, checked here against
    the advance and transfer geometry: transfer at 90° ≈ R, tactical diameter ≈ 2R."""
    res = maneuver("fossen", 1525, rudder=10.0, stern_plane=5.0, settle=30.0, duration=40.0)
    naive = res.speed / math.radians(abs(res.yaw_rate))
    assert res.turning_radius < 0.9 * naive
    assert res.tactical_diameter == pytest.approx(2 * res.turning_radius, rel=0.01)


def test_fin_servo_is_rate_limited_and_lift_stalls():
    from auvform.plants.maneuver import _servo

    rate = math.radians(30.0)
    d = _servo(np.array([math.radians(10.0), 0.0]), np.zeros(2), 0.1, rate)
    assert d[0] == pytest.approx(rate) and d[1] == 0.0  # the lag asks 100°/s, the servo gives 30
    m = Remus100(params("fossen"))
    nu = np.array([[2.0, 0, 0, 0, 0, 0]])
    stall = m.p.fin_stall
    f = [m.actuator_forces(nu, np.zeros(1), np.zeros(1), np.array([d]))[0, 5] for d in
         (0.5 * stall, stall, 1.5 * stall)]  # fmt: skip
    assert f[1] == pytest.approx(2 * f[0]) and f[2] == pytest.approx(f[1])


def test_prestero_thrust_and_drag_give_the_thesis_speed():
    """Prestero: 3.86 N of thrust at 1500 rpm against X_uu = −1.62 kg/m: 1.54 m/s."""
    p = params("prestero")
    n = rpm_for_speed(p, Remus100(p), np.array([math.sqrt(3.86 / 1.62)]))[0]
    assert abs(n - 1500.0) < 1e-6


def test_fin_limits_enforced():
    with pytest.raises(ValueError, match="fin limit"):
        maneuver("fossen", 1525, rudder=20.0)
    with pytest.raises(ValueError, match="fin limit"):
        maneuver("prestero", 1500, rudder=14.0)


@pytest.mark.slow
def test_cli_maneuver_json_keys_and_bad_input():
    """The test tank's JSON: every key of the issue, the zig-zag's when asked; bad input is one
    line on stderr, exit 2."""
    runner = CliRunner()
    res = runner.invoke(
        app,
        ["maneuver", "remus100", "--params", "fossen", "--rpm", "1525", "--rudder", "10",
         "--stern-plane", "5", "--settle", "30", "--duration", "40", "-f", "json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    doc = json.loads(res.stdout)
    keys = ("speed", "yaw_rate", "turning_radius", "tactical_diameter", "advance", "transfer",
            "pitch", "depth_rate", "roll", "first_overshoot", "second_overshoot", "period")  # fmt: skip
    assert all(k in doc for k in keys)
    want = PEER["rudder 10 stern 5"][1]
    assert doc["turning_radius"] == pytest.approx(want["turning_radius"], rel=0.005)
    assert doc["first_overshoot"] is None and doc["period"] is None
    res = runner.invoke(
        app,
        ["maneuver", "remus100", "--params", "fossen", "--rpm", "1525", "--zigzag", "10",
         "--settle", "20", "--duration", "25", "-f", "json"],
    )  # fmt: skip
    doc = json.loads(res.stdout)
    assert doc["period"] == pytest.approx(PEER["zigzag 10"][1]["period"], rel=0.005)
    assert doc["turning_radius"] is None and doc["first_overshoot"] > 0
    for args, flag in (
        (["--rudder", "20", "--params", "fossen"], "fin limit"),
        (["--zigzag", "0"], "--zigzag"),
        (["--fin-rate", "-1"], "--fin-rate"),
        (["--integrator", "ab2"], "--integrator"),
    ):
        res = runner.invoke(app, ["maneuver", "remus100", *args])
        assert res.exit_code == 2 and flag in res.stderr, res.output
        assert len(res.stderr.strip().splitlines()) == 1


@given(st.integers(0, 2**31))
@settings(max_examples=25, deadline=None)
def test_batched_consensus_equals_the_plain_controller(seed):
    rng = np.random.default_rng(seed)
    R, n, c = 3, 4, 3
    links = (rng.uniform(size=(R, n)) < 0.6).astype(float)
    adj = (rng.uniform(size=(R, n, n)) < 0.5).astype(float)
    adj[:, range(n), range(n)] = 0.0
    x, v, xd, vd = (rng.normal(size=(R, n, c)) for _ in range(4))
    x0d, v0d = rng.normal(size=(R, c)), rng.normal(size=(R, c))
    d = rng.integers(0, 4, size=R)
    got = batched_consensus(links, adj, 0.3, 0.9, 0.2, x, v, xd, vd, x0d, v0d, d)
    for r in range(R):
        want = consensus_input(
            links[r], adj[r], 0.3, 0.9, 0.2, x[r], v[r], xd[r], vd[r], x0d[r], v0d[r], int(d[r])
        )
        np.testing.assert_allclose(got[r], want, atol=1e-12)


@given(st.integers(0, 2**31))
@settings(max_examples=25, deadline=None)
def test_shaped_reference_is_forward_with_bounded_crab(seed):
    rng = np.random.default_rng(seed)
    ap = Autopilot()
    vraw = rng.normal(size=(2, 4, 3)) * 3
    v0 = rng.normal(size=(2, 3))
    out = shape_reference(vraw, v0, ap, 2.0)
    c = v0[:, None, :2] / np.linalg.norm(v0[:, None, :2], axis=2, keepdims=True)
    along = (out[..., :2] * c).sum(axis=2)
    cross = out[..., 0] * c[..., 1] - out[..., 1] * c[..., 0]
    lead = np.linalg.norm(v0[:, :2], axis=1)[:, None]
    floor = np.maximum(np.minimum(ap.speed_floor, ap.floor_fraction * lead), ap.speed_min)
    assert np.all(along >= floor - 1e-12) and np.all(along <= 2.0 + 1e-12)
    assert np.all(np.abs(cross) <= math.tan(ap.crab_max) * along + 1e-9)
    np.testing.assert_array_equal(out[..., 2], vraw[..., 2])


@pytest.mark.slow
def test_paper_example_1_forms_with_real_actuators_fossen(tmp_path):
    """The issue's done-when, on the Fossen set: no virtual thrust, fins and propeller within
    their limits, final error under 1 m; figures of references against vehicles."""
    runner = CliRunner()
    res = runner.invoke(
        app,
        ["simulate", "configs/paper-example-1.yaml", "--plant", "remus100", "--params", "fossen",
         "-f", "json", "--plot", str(tmp_path)],
    )  # fmt: skip
    assert res.exit_code in (0, 1), res.output
    doc = json.loads(res.stdout)
    assert doc["actuation"] == "real" and doc["virtual_inputs"] == []
    for a in doc["actuators"].values():
        assert a["peak"] <= a["limit"] * (1 + 1e-9)
    assert doc["final_error"] < 1.0
    assert "bridge" not in doc  # no bound computed from the run itself (issue 23)
    assert (tmp_path / "guidance.png").exists() and (tmp_path / "remus-actuators.png").exists()


def test_level_trim_explains_why_the_thesis_vehicle_cannot_hold_depth_at_1_m_s():
    from auvform.plants.remus100 import level_trim

    assert level_trim(params("prestero"), 1.0) is None  # needs δ_s ≈ −17°, limit ±13.6°
    _th, ds = level_trim(params("prestero"), 1.5)
    assert math.degrees(ds) == pytest.approx(-9.15, abs=0.05)
    assert level_trim(params("prestero-neutral"), 1.0) == pytest.approx((0.0, 0.0), abs=1e-9)


def test_guided_start_up_uses_real_actuators_only():
    from auvform.config import load
    from auvform.plants.guidance import simulate_guided
    from auvform.simulate import spec_from_fleet

    fleet = load("configs/paper-example-1.yaml")
    r = simulate_guided(fleet, spec_from_fleet(fleet, duration=8.0, runs=2), "prestero-neutral")
    log = r.meta["_log0"]
    assert np.all(log[0, :, 1] == 0.0)  # followers start at rest
    assert np.all(log[-1, :, 1] > 0.5)  # and have gathered speed: start-up done
    p = params("prestero-neutral")
    assert np.abs(log[:, :, 7:9]).max() <= p.delta_max + 1e-12
    assert np.abs(log[:, :, 6]).max() <= p.n_max + 1e-9
    assert r.meta["virtual_inputs"] == [] and r.error.shape[0] == 2


@pytest.mark.slow
def test_paper_example_1_forms_by_default_and_the_thesis_vehicle_says_why_not():
    runner = CliRunner()
    res = runner.invoke(
        app, ["simulate", "configs/paper-example-1.yaml", "--plant", "remus100", "-f", "json"]
    )
    doc = json.loads(res.stdout)
    assert doc["params"] == "prestero-neutral" and doc["final_straight"]["max_error"] < 1.0
    assert "bridge" not in doc and doc["tracking"]["position_peak"] > 0
    res = runner.invoke(
        app,
        ["simulate", "configs/paper-example-1.yaml", "--plant", "remus100", "--params",
         "prestero", "--duration", "30", "-f", "json"],
    )  # fmt: skip
    assert "cannot fly level" in res.stderr


def test_cli_bad_remus_flags_are_one_line():
    runner = CliRunner()
    for extra, word in (
        (["--plant", "remus100", "--actuation", "half"], "--actuation"),
        (["--scheduler", "tcp://127.0.0.1:9"], "--scheduler"),
    ):
        res = runner.invoke(app, ["simulate", "configs/paper-example-1.yaml", *extra])
        assert res.exit_code == 2 and word in res.stderr
        assert len(res.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("param_set", ["prestero", "prestero-neutral", "fossen"])
def test_one_fin_sign_convention_for_every_parameter_set(param_set):
    """Issue 26: a 10° rudder turned at −5.32 °/s with prestero and +5.89 °/s with fossen. One
    convention now: δ_r > 0 turns to starboard (r > 0), δ_s > 0 pitches the nose down (a dive)."""
    turn = maneuver(param_set, 1500, rudder=10.0, duration=20.0, settle=10.0)
    assert turn.yaw_rate > 1.0, turn
    dive = maneuver(param_set, 1500, stern_plane=5.0, duration=20.0, settle=10.0)
    assert dive.pitch < -1.0 and dive.depth_rate > 0.0, dive


def test_maneuver_defaults_to_simulates_parameter_set():
    r = CliRunner().invoke(app, ["maneuver", "remus100", "--rudder", "5", "--duration", "5",
                                 "-f", "json"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["params"] == "prestero-neutral"
