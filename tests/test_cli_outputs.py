"""Issue 14: output failures are one line and exit 2, checked before the work, and the file
written is the file named."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from auvform.cli import app

from .conftest import CONFIGS, ROOT

runner = CliRunner()
EX1 = CONFIGS / "paper-example-1.yaml"


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def one_error_line(r, *needles):
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    assert r.exception is None or isinstance(r.exception, SystemExit)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    for n in needles:
        assert n in lines[0], lines[0]
    return lines[0]


def test_simulate_plot_onto_a_file_is_refused_before_the_run(tmp_path):
    f = tmp_path / "existing-file.yaml"
    f.write_text("x")
    r = invoke("simulate", EX1, "--plot", f)
    one_error_line(r, "--plot", "not a folder")
    assert r.stdout == ""  # refused before simulating: no result printed


def test_certify_output_folder_and_missing_parent(tmp_path):
    one_error_line(invoke("certify", EX1, "--no-simulate", "-o", tmp_path), "--output", "folder")
    missing = tmp_path / "nonexistent" / "dir" / "out.txt"
    one_error_line(
        invoke("certify", EX1, "--no-simulate", "-o", missing), "--output", "does not exist"
    )
    assert not missing.parent.exists()


def test_sweep_out_folder_refused_before_the_sweep(tmp_path):
    r = invoke("sweep", EX1, "--out", tmp_path, "--alpha", "0.25", "--beta", "0.92")
    one_error_line(r, "--out")
    assert r.stdout == ""


def test_sweep_plot_never_creates_a_folders_parents(tmp_path):
    target = tmp_path / "nonexistent" / "figs"
    r = invoke("sweep", EX1, "--plot", target, "--no-certify")
    one_error_line(r, "--plot", "does not exist")
    assert not target.parent.exists()


# the one rule (auvform.report.outputs): a file option's suffix chooses its format or is
# refused; a folder option (--plot, --certificates) is a folder in every command


@pytest.mark.parametrize("command", ["simulate", "sweep", "margins"])
def test_plot_is_a_folder_in_every_command_and_a_file_name_is_refused(tmp_path, command):
    target = tmp_path / "plot.png"
    r = invoke(command, EX1, "--plot", target)
    one_error_line(r, "--plot", "is a file name", "names a folder")
    assert not target.exists() and r.stdout == ""


def test_plot_folder_gets_named_figures(tmp_path):
    figs = tmp_path / "sw"
    r = invoke("sweep", EX1, "--plot", f"{figs}/", "--alpha", "0.1:0.5:5", "--beta", "0.5:1:5",
               "--T", "0.2", "--no-certify")  # fmt: skip
    assert r.exit_code == 0, r.output
    assert sorted(p.name for p in figs.iterdir()) == ["region.png", "region.svg"]
    assert f"wrote 2 figures to {figs}" in r.stderr


@pytest.mark.parametrize(
    ("name", "fmt", "start"),
    [("r.xml", None, "<?xml"), ("r.json", None, "{"), ("r.txt", None, "CERTIFIED"),
     ("r.log", "github", ""), ("r.xml", "junit", "<?xml")],
)  # fmt: skip
def test_certify_output_suffix_chooses_the_format(tmp_path, name, fmt, start):
    out = tmp_path / name
    r = invoke("certify", EX1, "--no-simulate", "-o", out, *(["-f", fmt] if fmt else []))
    assert r.exit_code == 0, r.output
    assert out.read_text().startswith(start) and r.stdout == ""


def test_certify_output_suffix_must_agree_with_the_format(tmp_path):
    out = tmp_path / "r.xml"
    one_error_line(invoke("certify", EX1, "-o", out, "-f", "text"), "--output", "junit", "-f")
    one_error_line(invoke("certify", EX1, "-o", tmp_path / "r.html"), "--output", ".xml")
    assert not out.exists()


def test_certify_output_on_github_actions_follows_the_suffix(tmp_path, monkeypatch):
    monkeypatch.setenv("GITHUB_ACTIONS", "true")
    out = tmp_path / "auvform.xml"
    r = invoke("certify", EX1, "--no-simulate", "-o", out)
    assert r.exit_code == 0 and out.read_text().startswith("<?xml")


def test_certificates_folder_never_creates_parents(tmp_path):
    store = tmp_path / "missing" / "certs"
    one_error_line(invoke("certify", EX1, "--certificates", store), "--certificates")
    assert not store.parent.exists()


def test_save_writes_exactly_the_path_named(tmp_path):
    bad = tmp_path / "out.xlsx"
    r = invoke("simulate", EX1, "--save", bad, "--duration", "5")
    one_error_line(r, "--save", ".npz", "out.xlsx")
    assert not list(tmp_path.iterdir())  # neither out.xlsx nor out.xlsx.npz
    good = tmp_path / "run.npz"
    r = invoke("simulate", EX1, "--save", good, "--duration", "5")
    assert r.exit_code in (0, 1) and good.exists() and f"wrote {good}" in r.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["run.npz"]


def test_save_certificate_to_a_folder_is_refused(tmp_path):
    r = invoke("certify", EX1, "--no-simulate", "--save-certificate", tmp_path)
    one_error_line(r, "--save-certificate")
    assert not Path(str(tmp_path) + ".npz").exists()


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_device_output_refused_one_line_exit_2():
    """An output names a file: a device (or FIFO) is refused before any work (issue 23: `-o` to
    a FIFO hung); a full device on stdout is the next test."""
    r = invoke("certify", EX1, "--no-simulate", "-o", "/dev/full")
    one_error_line(r, "--output", "is a device, not a regular file")


def test_fifo_output_refused_without_blocking(tmp_path):
    fifo = tmp_path / "out.json"
    os.mkfifo(fifo)
    r = invoke("certify", EX1, "--no-simulate", "-f", "json", "-o", fifo)
    one_error_line(r, "--output", "is a FIFO")


def _run(args, **kw):
    exe = [sys.executable, "-m", "auvform", *map(str, args)]
    return subprocess.run(exe, cwd=ROOT, capture_output=False, **kw)


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_stdout_on_full_device_one_line_exit_2():
    with open("/dev/full", "w") as full:
        p = _run(["certify", EX1, "--no-simulate"], stdout=full, stderr=subprocess.PIPE)
    err = p.stderr.decode().strip().splitlines()
    assert p.returncode == 2 and len(err) == 1 and "no space left" in err[0], err


def test_closed_pipe_one_line_exit_2():
    r, w = os.pipe()
    os.close(r)
    try:
        p = _run(
            ["certify", CONFIGS, "--no-simulate", "-f", "json", "-q"],
            stdout=w,
            stderr=subprocess.PIPE,
        )
    finally:
        os.close(w)
    err = p.stderr.decode().strip().splitlines()
    assert p.returncode == 2 and len(err) == 1 and "closed the pipe" in err[0], err


@pytest.mark.parametrize("command", ["simulate", "sweep", "topology"])
@pytest.mark.parametrize("fmt", ["github", "junit"])
def test_formats_a_command_does_not_implement_are_refused(command, fmt):
    r = invoke(command, EX1, "-f", fmt)
    line = one_error_line(r, "--format", repr(fmt))
    assert "text, json" in line and "github" not in line.split("got")[0]


def test_option_errors_in_the_projects_words():
    line = one_error_line(invoke("certify", EX1, "-f", "xml"), "--format", "'xml'")
    assert "Value error" not in line
    line = one_error_line(invoke("certify", EX1, "--alpha", "abc"), "--alpha", "'abc'")
    assert "Input should" not in line
    line = one_error_line(invoke("sweep", EX1, "--top", "0"), "--top", "'0'")
    assert "greater than or equal" not in line


def test_cli_option_blamed_on_its_flag_not_a_line_of_the_file():
    line = one_error_line(invoke("simulate", EX1, "--path", "circle"), "--path", "'circle'")
    assert "simulation.path" not in line and ".yaml:" not in line
    line = one_error_line(invoke("simulate", EX1, "--duration", "0"), "--duration", "'0'")
    assert "simulation.duration" not in line and ".yaml:" not in line


def test_json_invalid_document_for_a_bad_option():
    r = invoke("simulate", EX1, "--duration", "-3", "-f", "json")
    assert r.exit_code == 2
    doc = json.loads(r.stdout)
    assert doc["verdict"] == "invalid" and doc["key"] == "--duration"


@pytest.mark.parametrize(
    "args",
    [
        ["certify", CONFIGS, "--no-simulate"],
        ["topology", EX1],
        ["simulate", EX1, "--duration", "20"],
    ],
)
def test_reader_closing_the_pipe_midway_exits_2_with_one_line(args):
    """`auvform certify configs/ | head -1`: the reader takes one line and closes the pipe;
    the command says so on one line and exits 2 (Click's own handling exited 1, silently,
    which reads as "rejected")."""
    r, w = os.pipe()
    p = subprocess.Popen(
        [sys.executable, "-m", "auvform", *map(str, args)],
        cwd=ROOT,
        stdout=w,
        stderr=subprocess.PIPE,
    )
    os.close(w)
    os.read(r, 40)
    os.close(r)
    _out, err = p.communicate(timeout=120)
    assert p.returncode == 2
    lines = err.decode().strip().splitlines()
    assert lines == ["auvform: error: cannot write the output: the reader closed the pipe"]
