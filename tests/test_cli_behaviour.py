"""Issue 14 and 11: streaming, progress, folder walks, exit codes, warnings, honest simulation
metrics, and a start-up that imports no numerics."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from typer.testing import CliRunner

from auvform.cli import app

from .conftest import CONFIGS, ROOT

runner = CliRunner()
EX = ROOT / "examples"
EX1 = CONFIGS / "paper-example-1.yaml"
EX2 = CONFIGS / "paper-example-2.yaml"


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def test_certify_prints_each_result_as_it_finishes(monkeypatch):
    import importlib

    mod = importlib.import_module("auvform.certification")
    real = mod.certify
    seen: list[str] = []

    def spy(fleet, options=None):
        sys.stdout.flush()
        seen.append(sys.stdout.buffer.getvalue().decode())
        return real(fleet, options)

    monkeypatch.setattr(mod, "certify", spy)
    r = invoke("certify", EX1, EX2, "--no-simulate")
    assert r.exit_code == 0, r.output
    assert seen[0] == ""  # nothing before the first file
    assert "CERTIFIED" in seen[1] and str(EX1) in seen[1]  # first result out before the second
    assert r.stdout.index(str(EX1)) < r.stdout.index(str(EX2))  # in the order given


def test_progress_only_when_asked_and_quiet():
    r = invoke("certify", EX1, "--no-simulate")
    assert "certifying" not in r.stderr  # stderr is not a terminal: no progress by default
    r = invoke("certify", EX1, "--no-simulate", "--progress")
    assert f"certifying {EX1} (1/1)" in r.stderr
    r = invoke("certify", EX1, "--no-simulate", "-q")
    assert r.exit_code == 0 and r.stderr == ""


def test_folder_walk_skips_environments_and_hidden(tmp_path):
    good = EX1.read_text()
    (tmp_path / "fleet.yaml").write_text(good)
    for junk in (".venv/lib/x.yaml", "venv/y.yaml", "node_modules/p/z.yaml", ".git/h.yaml"):
        p = tmp_path / junk
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text("version: 7\n")
    (tmp_path / ".pre-commit-hooks.yaml").write_text("- id: x\n")
    (tmp_path / "drafts").mkdir()
    (tmp_path / "drafts" / "bad.yaml").write_text("version: 7\n")
    r = invoke("certify", tmp_path, "--no-simulate", "-f", "json", "--exclude", "drafts")
    assert r.exit_code == 0, r.output
    files = [x["file"] for x in json.loads(r.stdout)["results"]]
    assert files == [str(tmp_path / "fleet.yaml")]
    r = invoke("certify", tmp_path, "--no-simulate", "-f", "json")
    assert r.exit_code == 2  # drafts/bad.yaml is walked without --exclude


def test_sweep_no_certify_exits_0_and_help_documents_exit_codes():
    r = invoke("sweep", EX1, "--alpha", "0.2:0.3:3", "--beta", "0.9", "--T", "0.2", "--no-certify")
    assert r.exit_code == 0, r.output
    for cmd in ("certify", "simulate", "sweep", "topology", "margins"):
        h = invoke(cmd, "--help")
        assert "Exit codes" in h.stdout, cmd


def test_sweep_gains_are_the_intended_decimals_and_edge_warning():
    r = invoke(
        "sweep", EX1, "--alpha", "0.1:0.5:3", "--beta", "0.5:1.5:3", "--T", "0.1:0.5:3",
        "--no-certify", "-f", "json",
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "0.30000000000000004" not in r.stdout
    doc = json.loads(r.stdout)
    assert {c["T"] for c in doc["top"]} <= {0.1, 0.3, 0.5}
    assert doc["warnings"] and "widen" in doc["warnings"][0]
    assert "warning: the best point" in r.stderr


def test_ignored_delay_schedule_warns():
    r = invoke("simulate", EX1, "--delay-schedule", "constant:9", "--duration", "5", "-f", "json")
    doc = json.loads(r.stdout)
    assert any("--delay-schedule" in w for w in doc["warnings"])
    assert "warning: --delay-schedule constant:9: ignored" in r.stderr


def test_dwell_with_one_topology_warns(write):
    text = EX1.read_text() + "switching: {dwell: 5}\n"
    r = invoke("certify", write(text), "--no-simulate", "-f", "json")
    doc = json.loads(r.stdout)
    assert any("switching.dwell" in w and "single topology" in w for w in doc["warnings"])
    assert "warning:" in r.stderr


def test_growing_error_is_never_converged_nor_settled():
    r = invoke(
        "simulate", EX / "theorem2-counterexample.yaml", "--delay-schedule", "constant:3",
        "--path", "line", "-f", "json",
    )  # fmt: skip
    assert r.exit_code == 1
    doc = json.loads(r.stdout)
    assert doc["final_error"] > 1000
    assert not doc["converged"] and doc["growing"] and doc["settling_time"] is None
    t = invoke(
        "simulate", EX / "theorem2-counterexample.yaml", "--delay-schedule", "constant:3",
        "--path", "line",
    )  # fmt: skip
    assert "DIVERGING" in t.stdout and "never" in t.stdout


def test_junit_cases_have_time_only_with_timings():
    """JUnit `time` attributes are wall-clock: only with --timings, so the default report is the
    same for the same input (issue 23)."""
    r = invoke("certify", EX1, "--no-simulate", "-f", "junit")
    assert '<testcase classname="auvform.certify"' in r.stdout and 'time="' not in r.stdout
    r = invoke("certify", EX1, "--no-simulate", "-f", "junit", "--timings")
    assert '<testcase classname="auvform.certify"' in r.stdout and 'time="' in r.stdout


def test_startup_imports_no_numerics():
    code = (
        "import sys, auvform.cli; from auvform import __version__;"
        "print(sorted(m for m in ('numpy', 'scipy', 'cvxpy', 'matplotlib', 'rich', 'yaml')"
        " if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


def test_lazy_package_keeps_the_public_api():
    import auvform

    assert callable(auvform.certify) and auvform.certify.__name__ == "certify"
    assert set(auvform.__all__) <= set(dir(auvform))
    for name in auvform.__all__:
        assert getattr(auvform, name) is not None


def test_delay_schedule_outside_the_files_range_warns():
    r = invoke(
        "simulate", EX / "theorem2-counterexample.yaml", "--delay-schedule", "constant:9",
        "--duration", "5", "-f", "json",
    )  # fmt: skip
    assert any(
        "outside the file's delay range [1, 4]" in w for w in json.loads(r.stdout)["warnings"]
    )


def test_limits_agree_with_the_loader():
    import auvform.config as config
    import auvform.limits as limits

    for name in limits.__all__:
        assert getattr(config, name) == getattr(limits, name), name


def test_schema_starts_without_numpy():
    code = (
        "import sys, io, contextlib; from auvform.cli import app;"
        "buf = io.StringIO();\n"
        "with contextlib.redirect_stdout(buf):\n"
        "    try: app(['schema'])\n"
        "    except SystemExit: pass\n"
        "print('numpy' in sys.modules, len(buf.getvalue()) > 100)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert out.stdout.strip() == "False True", out.stdout + out.stderr


def test_schema_fast_path_prints_what_the_command_prints():
    via_typer = invoke("schema").stdout
    out = subprocess.run(
        [sys.executable, "-c", "import sys; sys.argv = ['auvform', 'schema'];"
         "import auvform.cli; auvform.cli.main(); print('pydantic' in sys.modules, file=sys.stderr)"],
        capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    assert out.returncode == 0 and out.stdout == via_typer and out.stderr.strip() == "False"


# ------------------------------------------------------------------ issue 26: the first hour

THREE_MISTAKES = """
version: 1
followers: 3
topologies:
  - leader: [1]
    edges: [[2, 1], [5, 2], [3, 2]]
gains: {alpha: "0.25", beta: 0.92, T: 0.2}
swiching: {dwell: 5}
"""
THREE_AT = [(5, 21, "topologies[0].edges[1]"), (6, 9, "gains.alpha"), (7, 1, "swiching")]


def test_three_mistakes_three_errors_in_every_format(write):
    f = write(THREE_MISTAKES)
    for fmt in ("text", "json", "github", "junit"):
        r = invoke("certify", f, "--no-simulate", "-f", fmt)
        assert r.exit_code == 2, (fmt, r.output)
        errors = [ln for ln in r.stderr.splitlines() if ln.startswith("auvform: error: ")]
        assert [ln.split(": ", 2)[2].split(": ")[0] for ln in errors] == [
            f"{f}:{line}:{col}" for line, col, _ in THREE_AT
        ], (fmt, r.stderr)
        if fmt == "text":
            for line, col, key in THREE_AT:
                assert f"  {f}:{line}:{col}: {key}: " in r.stdout
        elif fmt == "json":
            (res,) = json.loads(r.stdout)["results"]
            assert res["verdict"] == "invalid" and res["errors_truncated"] is False
            assert [(e["line"], e["column"], e["key"]) for e in res["errors"]] == THREE_AT
        elif fmt == "github":
            ann = r.stdout.splitlines()
            assert [a.split("::")[1] for a in ann] == [
                f"error file={str(f).replace(':', '%3A')},line={line},col={col},title=auvform"
                for line, col, _ in THREE_AT
            ]
        else:
            import xml.etree.ElementTree as ET

            (case,) = ET.fromstring(r.stdout).iter("testcase")
            (el,) = case.iter("error")
            assert "(and 2 more)" in el.get("message")
            assert [ln.split(": ")[0] for ln in el.text.splitlines()] == [
                f"{f}:{line}:{col}" for line, col, _ in THREE_AT
            ]


def test_other_commands_list_every_error(write):
    f = write(THREE_MISTAKES)
    for args in (("topology", f), ("simulate", f), ("margins", f), ("sweep", f)):
        r = invoke(*args)
        assert r.exit_code == 2, (args, r.output)
        assert len([ln for ln in r.stderr.splitlines() if "auvform: error: " in ln]) == 3, args
    r = invoke("topology", f, "-f", "json")
    doc = json.loads(r.stdout)
    assert [(e["line"], e["column"], e["key"]) for e in doc["errors"]] == THREE_AT


def test_github_warnings_are_annotations_with_columns(write, monkeypatch):
    f = write(EX1.read_text() + "switching: {dwell: 5}\n")
    monkeypatch.setenv("GITHUB_ACTIONS", "true")
    r = invoke("certify", f, "--no-simulate")
    assert r.exit_code == 0
    (warning,) = [ln for ln in r.stdout.splitlines() if ln.startswith("::warning")]
    line = next(i for i, t in enumerate(f.read_text().splitlines(), 1) if t.startswith("switch"))
    # at the key `dwell` itself: `switching: {dwell: 5}` has it in column 13
    assert warning.startswith(f"::warning file={str(f).replace(':', '%3A')},line={line},col=13,")
    assert warning.endswith(
        "::switching.dwell: ignored: the file has a single topology, so nothing switches"
    )
    assert "warning" not in r.stderr  # the annotation replaces the text on stderr
    rej = invoke("certify", EX / "theorem2-counterexample.yaml", "--no-simulate")
    (err,) = rej.stdout.splitlines()
    assert err.startswith("::error file=") and ",col=" in err, err


def test_github_annotation_escapes_properties_and_data(tmp_path):
    from auvform.lint import Notice
    from auvform.report.github import render_warnings

    w = Notice("50 % off\r\nnext: line", "a,b:c.yaml", 3, 4)
    import pickle  # warnings travel from --jobs workers: text and position survive

    back = pickle.loads(pickle.dumps(w))
    assert back == w and (back.file, back.line, back.column, back.text) == (w.file, 3, 4, w.text)
    assert render_warnings([w]) == (
        "::warning file=a%2Cb%3Ac.yaml,line=3,col=4,title=auvform::50 %25 off\\r\\nnext: line"
    )


LONG_PHRASES = ("error to 2 % in about 66 samples (13.2 s)", "Schur–Cohn): ideal")


def test_piped_output_is_never_hard_wrapped(tmp_path):
    # CliRunner's stdout is not a terminal: rich used to wrap it at 80 columns
    r = invoke("certify", EX1, "--no-simulate")
    for phrase in LONG_PHRASES:
        assert phrase in r.stdout, r.stdout
    assert max(len(ln) for ln in r.stdout.splitlines()) > 100
    out = tmp_path / "r.txt"
    invoke("certify", EX1, "--no-simulate", "-o", out)
    assert all(p in out.read_text() for p in LONG_PHRASES)
    # a real pipe, through the console script
    p = subprocess.run(
        [sys.executable, "-m", "auvform", "certify", str(EX1), "--no-simulate"],
        capture_output=True,
        text=True,
        env={**os.environ, "COLUMNS": "60"},
        cwd=ROOT,
    )
    assert p.returncode == 0, p.stderr
    assert all(phrase in p.stdout for phrase in LONG_PHRASES), p.stdout
