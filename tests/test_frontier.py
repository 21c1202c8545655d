"""The sweep's search where points need the structured solver (`auvform.frontier`).

A small fleet stands in for the 6-follower line: the 3-follower two-way line with delay 0..3
(one 15-dimensional block, four modes), on grids fine enough in α that a certified point's
function proves its neighbours too, and coarse enough in β that it does not prove them all.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import auvform.frontier as frontier
import auvform.switching as switching
from auvform import sweep as sw
from auvform.cli import app
from auvform.config import load
from auvform.lmi import LyapunovGraph, verify_graph_certificate

runner = CliRunner()

LINE3 = """\
version: 1
name: line3
followers: 3
topologies:
  - name: line
    leader: [1]
    edges: [[1, 2], [2, 1], [2, 3], [3, 2]]
gains: {alpha: 0.068, beta: 0.272, T: 0.2}
delay: {min: 0, max: 3, varying: true}
"""


@pytest.fixture
def line3(tmp_path):
    f = tmp_path / "line3.yaml"
    f.write_text(LINE3)
    return f


def _search(path, alpha, beta, solves=400):
    fleet = load(str(path))
    grid = sw.Grid(np.asarray(alpha), np.asarray(beta), np.array([0.2]))
    result = sw.sweep(fleet, grid, top=200)
    return frontier.FrontierSearch(
        fleet, result, sw.ranked_candidates(result), solves, lambda: False
    )


def test_neighbours_certificates_are_re_verified_before_anything_is_solved(line3):
    """Every point of the grid in rank order: most are certified by a neighbour's certificate
    (fewer solves than points), and every certificate kept holds on the point's own modes by
    the proof `certify` uses (`auvform.switching.verify_quadratic_certificate`), while some
    neighbour's certificate does not: the re-verification is what keeps it out."""
    s = _search(line3, np.linspace(0.068, 0.0683, 4), [0.2, 0.8, 1.4])
    refuted = 0
    for ix in s._order:
        pt = s.point(ix)
        for j in s._nearest(ix, certified=True)[: frontier.REUSE_NEAREST]:
            P = s.seen[j].certs[0].P
            g = verify_graph_certificate([P], LyapunovGraph.common(pt.blocks[0]).edges, "t")
            refuted += g is None or not g.gamma < 1.0
        s.attempt(ix)
    certified = [ix for ix, x in s.seen.items() if x.verdict == "certified"]
    assert len(certified) == 12
    assert s.reused >= 6 and s.solves <= len(certified) - 6
    assert refuted > 0  # a neighbour's certificate that fails here exists
    for ix in certified:
        pt = s.point(ix)
        certs = s.seen[ix].certs
        assert len(certs) == len(pt.blocks)
        for blk, c in zip(pt.blocks, certs, strict=True):
            v = switching.verify_quadratic_certificate(c.P, blk, method="independent")
            assert v is not None and v.gamma < 1.0, ix


def test_a_solve_is_warm_started_from_a_certified_neighbours_function(line3, monkeypatch):
    import auvform.lmi as lmi

    starts = []
    real = lmi.solve_graph

    def spy(graph, **kw):
        starts.append(kw.get("start"))
        return real(graph, **kw)

    monkeypatch.setattr(lmi, "solve_graph", spy)
    s = _search(line3, [0.05, 0.1], [0.2, 0.6])
    for ix in s._order:
        s.attempt(ix)
    assert starts[0] is None  # nothing examined yet: from the preconditioner
    assert len(starts) >= 2 and all(st is not None for st in starts[1:])
    certified = [x for x in s.seen.values() if x.certs is not None]
    assert any(
        np.array_equal(st[0], x.certs[0].P) for st in starts[1:] for x in certified
    )  # the start was a certified point's own function


def _sweep_json(path, *extra, alpha="0.05:0.2:4", beta="0.2:1.4:4"):
    r = runner.invoke(
        app,
        [
            "sweep",
            str(path),
            "--alpha",
            alpha,
            "--beta",
            beta,
            "--T",
            "0.2",
            "--format",
            "json",
            *extra,
        ],
    )
    assert r.exit_code in (0, 1), r.output
    return r.exit_code, json.loads(r.stdout)


def test_the_sweep_returns_a_certified_best_point_through_the_structured_solver(line3, monkeypatch):
    monkeypatch.setattr(switching, "MAX_SDP_COST", 0.0)  # the method choice: structured only
    code, doc = _sweep_json(line3)
    assert code == 0
    best = doc["best"]
    assert best["verdict"] == "certified"
    assert "structured interior point" in best["certificate"]["method"]
    assert max(best["certificate"]["gammas"]) < 1.0
    assert any("structured solve" in n for n in doc["notes"])
    fleet = load(str(line3))
    pt = frontier.block_modes(
        fleet, frontier.switched_modes(fleet, best["alpha"], best["beta"], best["T"])
    )
    assert best["rank"] == 1 or any("better-ranked points" in n for n in doc["notes"])
    assert pt.blocks  # the best point's modes exist (its certificate was verified on them)
    row = next(c for c in doc["top"] if c["rank"] == best["rank"])
    assert row["verdict"] == "certified" and row["settling_time"] == best["settling_time"] > 0


def test_a_used_up_solve_budget_names_the_effort_that_goes_on(line3, monkeypatch):
    """Following the note's advice runs the next solve (rank 1 of this grid is not certified:
    the search goes on to the ranking's tenths)."""
    monkeypatch.setattr(switching, "MAX_SDP_COST", 0.0)
    monkeypatch.setattr(frontier, "REUSE_NEAREST", 0)  # every point needs its own solve
    _code, doc = _sweep_json(line3, "--budget", "1", alpha="0.3:0.9:3", beta="1:3:3")
    note = next(n for n in doc["notes"] if "structured solves used up" in n)
    assert "the next one needs --effort 2" in note
    examined = next(n for n in doc["notes"] if n.startswith("examined"))
    _code2, doc2 = _sweep_json(
        line3, "--budget", "1", "--effort", "2", alpha="0.3:0.9:3", beta="1:3:3"
    )
    examined2 = next(n for n in doc2["notes"] if n.startswith("examined"))
    assert "with 1 structured solve " in examined and "with 1 structured" not in examined2
    assert not any(
        "structured solves used up; the next one needs --effort 2" in n for n in doc2["notes"]
    )
