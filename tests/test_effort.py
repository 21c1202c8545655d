"""``--effort N``: one factor on every work budget, and skip messages whose advice is followed.

Each "skipped" message names the effort (or search depth) that would run the step. The tests
here follow that advice: they parse the value from the message, run again with it, and check
that the step then ran (and, where the message names a round value, that the next smaller
round value would not have run it: the advice is what is needed, not a guess).
"""

from __future__ import annotations

import json
import re
import threading

import numpy as np
import pytest
from typer.testing import CliRunner

import auvform.certification.deciders as deciders
import auvform.switching as switching
from auvform import effort as eff
from auvform import skipnotes
from auvform.cli import app
from auvform.options import OptionError, parse_effort
from auvform.spectra import reduced_delay_matrix
from auvform.topology import Topology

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

_EFFORT = re.compile(r"needs --effort ([0-9.e+]+)")


def _advised(text: str) -> float:
    m = _EFFORT.search(text)
    assert m, f"no --effort advice in {text!r}"
    return float(m.group(1))


def _below(f: float) -> float:
    """The round factor just below ``f`` on the ladder of `auvform.effort.needed`."""
    lower = [x for x in (eff.needed(f * 0.999999, 1.0),) if x < f]
    k = 0.999
    while not lower:
        x = eff.needed(f * k, 1.0)
        if x < f:
            lower.append(x)
        k *= 0.9
    return lower[0]


# --------------------------------------------------------------------------- the factor


@pytest.mark.parametrize("seed", range(40))
def test_needed_is_the_smallest_round_factor_that_fits(seed):
    rng = np.random.default_rng(seed)
    limit = 10.0 ** rng.uniform(0, 12)
    cost = limit * 10.0 ** rng.uniform(-1, 5)
    f = eff.needed(cost, limit)
    assert f * limit >= cost
    if cost > limit:
        assert _below(f) * limit < cost  # one round step less would not fit
    else:
        assert f == 1.0


def test_budgets_are_scaled_inside_an_effort_block_only():
    assert eff.factor() == 1.0 and eff.scaled(2.0) == 2.0
    with eff.effort(4):
        assert eff.scaled(2.0) == 8.0
        with eff.effort(None):  # None inherits
            assert eff.scaled(2.0) == 8.0
        seen = []
        t = threading.Thread(target=lambda: seen.append(eff.factor()))
        t.start()
        t.join()
        assert seen == [1.0]  # another thread does not see this block's factor
    assert eff.factor() == 1.0
    with pytest.raises(ValueError):
        with eff.effort(0.0):
            pass


def test_the_option_bounds_are_the_modules():
    assert parse_effort(str(eff.MIN_EFFORT)) == eff.MIN_EFFORT
    assert parse_effort(f"{eff.MAX_EFFORT:g}") == eff.MAX_EFFORT
    for bad in ("0", "-1", "nan", "inf", "abc", f"{eff.MAX_EFFORT * 2:g}", "0.005"):
        with pytest.raises(OptionError, match="--effort"):
            parse_effort(bad)


@pytest.mark.parametrize("command", ["certify", "sweep", "margins"])
def test_every_command_documents_and_checks_effort(command, tmp_path):
    assert "--effort" in runner.invoke(app, [command, "--help"]).output
    f = tmp_path / "line3.yaml"
    f.write_text(LINE3)
    r = runner.invoke(app, [command, str(f), "--effort", "0"])
    assert r.exit_code == 2 and "--effort" in r.output and "Traceback" not in r.output


# --------------------------------------------------------------------------- follow the advice


def _certify_json(path, *extra):
    r = runner.invoke(app, ["certify", str(path), "--no-simulate", "--format", "json", *extra])
    assert r.exit_code in (0, 1), r.output
    return json.loads(r.stdout)["results"][0]


def test_a_skipped_structured_solver_names_the_effort_that_runs_it(monkeypatch, tmp_path):
    """The 3-follower line with delay 0..3 (a 15-dimensional lift, four modes): with the dense
    SDP out of the way and the structured solver's budget lowered below one round, certify
    says it skipped the common quadratic function and which --effort runs it; at that effort
    the solver runs and certifies, at the round value below it is still skipped."""
    f = tmp_path / "line3.yaml"
    f.write_text(LINE3)
    monkeypatch.setattr(switching, "MAX_SDP_COST", 0.0)  # the method choice: structured only
    cost = switching._lmi_round_work(15, 4)
    monkeypatch.setattr(switching, "MAX_LMI_WORK", cost / 3.3)
    first = _certify_json(f)
    assert first["verdict"] == "inconclusive"
    assert "structured solver" in first["message"] and "skipped" in first["message"]
    assert "raise --search-depth or --product-work" not in first["message"]
    e = _advised(first["message"])
    assert e == 4.0  # 3.3 rounded up to the ladder
    again = _certify_json(f, "--effort", f"{e:g}")
    assert again["verdict"] == "certified", again["message"]
    sw = next(c for c in again["checks"] if c["name"] == "switching")
    assert not any("skipped" in n for n in sw["notes"])
    short = _certify_json(f, "--effort", f"{_below(e):g}")
    assert short["verdict"] == "inconclusive" and "skipped" in short["message"]


def _undecidable_pair():
    """A random pair scaled to a product growth of 0.97 whose best quadratic norm is about
    1.078: no quadratic certificate, and the product search decides nothing at small depth."""
    rng = np.random.default_rng(6)
    mats = [rng.standard_normal((3, 3)) for _ in range(2)]
    lo = switching.search_products(mats, max_depth=10).lower
    return [A * 0.97 / lo for A in mats]


def _deep_note(notes):
    return next(n for n in notes if n.startswith("the product search"))


def test_a_product_search_stopped_by_its_budget_names_the_effort_of_the_next_depth(monkeypatch):
    mats = _undecidable_pair()
    monkeypatch.setattr(switching, "MAX_SDP_COST", 0.0)
    monkeypatch.setattr(switching, "MAX_LMI_WORK", 0.0)
    work = 27.0 * 3 * 60  # a few levels of 3 × 3 products
    r = switching.analyze_switching(mats, [0, 1], max_depth=30, max_work=work)
    note = _deep_note(r.notes)
    depth = int(re.search(r"stopped at depth (\d+) because of its work budget", note).group(1))
    assert f"depth {depth + 1} needs --effort" in note
    e = _advised(note)
    with eff.effort(e):
        deeper = switching.analyze_switching(mats, [0, 1], max_depth=30, max_work=work)
    assert deeper.search.depth >= depth + 1 or "pruned" in deeper.search.stopped_by
    with eff.effort(_below(e)):
        short = switching.analyze_switching(mats, [0, 1], max_depth=30, max_work=work)
    assert f"stopped at depth {depth} because of its work budget" in _deep_note(short.notes)


def test_a_product_search_at_its_depth_limit_names_the_depth_that_goes_on(monkeypatch):
    mats = _undecidable_pair()
    monkeypatch.setattr(switching, "MAX_SDP_COST", 0.0)
    monkeypatch.setattr(switching, "MAX_LMI_WORK", 0.0)
    r = switching.analyze_switching(mats, [0, 1], max_depth=3)
    note = _deep_note(r.notes)
    assert "reached its depth limit 3; depth 4 needs --search-depth 4" in note
    assert "--effort" not in note  # the default work budget affords depth 4
    deeper = switching.analyze_switching(mats, [0, 1], max_depth=4)
    assert deeper.search.depth == 4


def test_skipped_mode_eigenvalues_name_the_effort_that_computes_them(monkeypatch, tmp_path):
    f = tmp_path / "line3.yaml"
    f.write_text(LINE3)
    from auvform.certification.modes import eig_work
    from auvform.config import load

    work = eig_work(load(str(f)))
    monkeypatch.setattr(deciders, "MAX_EIG_WORK", work / 7.5)
    first = _certify_json(f)
    assert first["verdict"] == "inconclusive" and "skipped" in first["message"]
    e = _advised(first["message"])
    assert e == 8.0
    again = _certify_json(f, "--effort", f"{e:g}")
    assert again["verdict"] == "certified"
    assert "skipped" not in _certify_json(f, "--effort", f"{e:g}")["message"]
    assert "skipped" in _certify_json(f, "--effort", f"{_below(e):g}")["message"]


def test_a_refused_sweep_grid_names_the_effort_that_sweeps_it(monkeypatch, tmp_path):
    import auvform.sweep as sweep_mod

    f = tmp_path / "line3.yaml"
    f.write_text(LINE3)
    args = ["sweep", str(f), "--alpha", "0.05:0.1:3", "--beta", "0.2:0.3:2", "--T", "0.2"]
    from auvform.config import load

    work = sweep_mod.grid_work(load(str(f)), 6, load(str(f)).delay)
    monkeypatch.setattr(sweep_mod, "MAX_SWEEP_WORK", work / 2.2)
    r = runner.invoke(app, [*args, "--no-certify"])
    assert r.exit_code == 2 and "would cost" in r.output
    e = _advised(r.output)
    assert e == 2.5
    assert runner.invoke(app, [*args, "--no-certify", "--effort", f"{e:g}"]).exit_code == 0
    assert runner.invoke(app, [*args, "--no-certify", "--effort", "2"]).exit_code == 2


def test_a_skipped_sparse_factorization_names_the_effort_that_runs_it(monkeypatch):
    import scipy.sparse as sp

    import auvform.sparseeig as se

    n = 400
    main = np.full(n, 2.0)
    off = np.full(n - 1, -1.0)
    M = sp.diags([off, main, off], [-1, 0, 1], format="csr")  # λ_max < 4: decide against 5
    from fractions import Fraction

    ok = se.symmetric_bounds(M, Fraction(5))
    assert ok.certified
    monkeypatch.setattr(se, "FACTOR_WORK", n * 4.0 / 5.5)  # bandwidth 1: n(b + 1)² = 4n
    skipped = se.symmetric_bounds(M, Fraction(5))
    assert not skipped.certified and "would exceed its budget" in skipped.detail
    e = _advised(skipped.detail)
    with eff.effort(e):
        assert se.symmetric_bounds(M, Fraction(5)).certified
    with eff.effort(_below(e)):
        assert not se.symmetric_bounds(M, Fraction(5)).certified


def test_a_memory_bound_is_never_advised_away(monkeypatch):
    """The structured solver's Newton matrix is bounded in bytes: no --effort is advised."""
    top = Topology.from_edges("line", 3, [1], [(1, 2), (2, 1), (2, 3), (3, 2)])
    mats = [reduced_delay_matrix(top, 0.068, 0.272, 0.2, d, 3) for d in range(4)]
    monkeypatch.setattr(switching, "MAX_SDP_COST", 0.0)
    monkeypatch.setattr(skipnotes, "LMI_MEMORY", 1.0)
    r = switching.analyze_switching(mats, list(range(4)), max_depth=3)
    note = next(n for n in r.notes if "structured solver" in n)
    assert "whatever the effort" in note and "needs --effort" not in note
    with eff.effort(1e6):
        r = switching.analyze_switching(mats, list(range(4)), max_depth=3)
    assert r.certificate is None  # indeed not reached by any effort
