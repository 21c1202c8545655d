"""Lint and format gate (ruff), so CI fails on style drift like on a failing test."""

from __future__ import annotations

import subprocess
import sys

import pytest

from .conftest import ROOT


def _ruff() -> list[str]:
    try:
        import ruff  # noqa: F401
    except ImportError:
        pytest.skip("ruff not installed")
    return [sys.executable, "-m", "ruff"]


def test_ruff_check():
    r = subprocess.run(
        [*_ruff(), "check", "auvform", "tests", "bench"], cwd=ROOT, capture_output=True, text=True
    )
    assert r.returncode == 0, r.stdout + r.stderr


def test_ruff_format():
    r = subprocess.run(
        [*_ruff(), "format", "--check", "auvform", "tests", "bench"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr


def test_no_direct_click_import():
    # Typer vendors Click since 0.26: importing click directly would bind to the wrong copy
    for p in (ROOT / "auvform").rglob("*.py"):
        text = p.read_text()
        assert "import click" not in text and "typer._click" not in text, p
    assert sys.version_info >= (3, 10)
