"""The README and the pages it links (issue 26): the commands shown are run and print what is
shown, the fleet file shown is the one shipped, the CI snippets name what exists, the limits
table states the loader's limits. Nothing in them can go stale unnoticed."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
import yaml

from auvform import __version__

from .conftest import ROOT

README = ROOT / "README.md"
RUN = ["README.md", "docs/commands.md"]  # the pages whose ```console blocks are run


def blocks(text: str, lang: str) -> list[tuple[int, str]]:
    """(first line number, body) of every fenced block of ``lang``."""
    out = []
    for m in re.finditer(rf"^```{lang}\n(.*?)^```$", text, re.S | re.M):
        out.append((text.count("\n", 0, m.start()) + 1, m.group(1)))
    return out


def sessions(body: str) -> list[tuple[str, list[str]]]:
    """The ``$ command`` lines of a console block and the output shown under each."""
    out: list[tuple[str, list[str]]] = []
    for line in body.splitlines():
        if line.startswith("$ "):
            out.append((line[2:], []))
        elif out:
            out[-1][1].append(line.rstrip())
    return out


def _trimmed(lines: list[str]) -> list[str]:
    while lines and not lines[-1]:
        lines = lines[:-1]
    return lines


def test_readme_is_short_with_the_fleet_file_on_its_first_screens():
    text = README.read_text()
    lines = text.splitlines()
    assert len(lines) <= 250
    (first, body), *_ = blocks(text, "yaml")
    assert first <= 100 and body.startswith("version: 1\n")
    # the file shown is the file shipped, with two-way links and a delay in seconds
    assert body == (ROOT / "examples" / "acoustic-line.yaml").read_text()
    fleet = yaml.safe_load(body)
    assert "min_s" in fleet["delay"] and "max_s" in fleet["delay"]
    edges = {tuple(e) for t in fleet["topologies"] for e in t["edges"]}
    assert edges and all((j, i) in edges for i, j in edges)


def test_the_setup_commands_are_what_ci_runs():
    text = README.read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    first = text.splitlines()[:30]
    assert any("pip install . && .venv/bin/auvform certify configs/" in ln for ln in first)
    assert any("pip install -e '.[test]' && .venv/bin/python -m pytest" in ln for ln in first)
    assert ".venv/bin/pip install --quiet -e '.[test]'" in ci
    assert ".venv/bin/python -m pytest\n" in ci and ".venv/bin/auvform certify configs/\n" in ci
    sys.path.insert(0, str(ROOT / "bench"))
    from testtime import FAST

    assert f"python -m pytest -q {' '.join(FAST)}" in text
    assert all((ROOT / f).is_file() for f in FAST)


def test_every_link_resolves_and_every_page_is_linked():
    text = README.read_text()
    links = set(re.findall(r"\]\(([^)#]+)", text))
    for link in links:
        if "://" not in link:
            assert (ROOT / link).exists(), link
    pages = {f"docs/{p.name}" for p in (ROOT / "docs").glob("*.md")}
    assert pages <= links, pages - links
    for page in pages:  # the pages' own relative links
        body = (ROOT / page).read_text()
        for link in re.findall(r"\]\(([^)#:]+)", body):
            assert (ROOT / "docs" / link).exists(), (page, link)


def test_the_ci_snippets_name_a_release_that_is_this_version():
    text = README.read_text()
    snippets = [yaml.safe_load(b) for _, b in blocks(text, "yaml")[1:]]
    workflow = next(s for s in snippets if "jobs" in s)
    runs = [st.get("run", "") for st in workflow["jobs"]["certify"]["steps"]]
    assert f'pip install "git+https://github.com/OWNER/auvform@v{__version__}"' in runs
    assert any(r.startswith("auvform certify fleets/") for r in runs)
    hook = next(s for s in snippets if "repos" in s)["repos"][0]
    assert hook["rev"] == f"v{__version__}"
    hooks = yaml.safe_load((ROOT / ".pre-commit-hooks.yaml").read_text())
    assert hook["hooks"][0]["id"] in {h["id"] for h in hooks}
    assert f"rev: v{__version__}" in (ROOT / ".pre-commit-hooks.yaml").read_text()


def _console_cases() -> list[tuple[str, int, str, list[str]]]:
    cases = []
    for page in RUN:
        for line, body in blocks((ROOT / page).read_text(), "console"):
            for command, shown in sessions(body):
                cases.append((page, line, command, _trimmed(shown)))
    return cases


@pytest.mark.parametrize(("page", "line", "command", "shown"), _console_cases())
def test_the_commands_shown_print_what_is_shown(page, line, command, shown):
    """Each ``$ auvform …`` of a console block, run from the repository root: stdout then
    stderr, line by line (trailing spaces aside), as the page shows them."""
    args = command.split()
    assert args[0] == "auvform", (page, line)
    r = subprocess.run(
        [sys.executable, "-m", "auvform", *args[1:]], cwd=ROOT, capture_output=True, text=True
    )
    got = _trimmed([ln.rstrip() for ln in (r.stdout + r.stderr).splitlines()])
    assert got == shown, f"{page}:{line}: `{command}` prints:\n" + "\n".join(got)


_UNITS = {"MiB": 2**20}
_SUP = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹", "0123456789")


def _value(text: str) -> float:
    """``50,000`` / ``1 MiB`` / ``10⁶`` / ``2·10⁹ bytes`` / ``2⁶³ − 1``: the number stated."""
    t = text.split(" ")[0] if "−" not in text else text
    if m := re.fullmatch(r"2(\S+) − 1", t):
        return 2 ** int(m.group(1).translate(_SUP)) - 1
    mult = 1.0
    if "·" in t:
        head, t = t.split("·")
        mult = float(head)
    if (
        t.startswith("10")
        and t[2:]
        and t[2:].translate(_SUP).isdigit()
        and t[2:] != t[2:].translate(_SUP)
    ):
        return mult * 10.0 ** int(t[2:].translate(_SUP))
    unit = text.split(" ")[1] if " " in text else ""
    return mult * float(t.replace(",", "")) * _UNITS.get(unit, 1)


def test_the_limits_table_states_the_loaders_limits():
    import auvform.limits as limits

    rows = re.findall(
        r"^\| `(MAX_\w+)` \| ([^|]+) \|", (ROOT / "docs" / "limits.md").read_text(), re.M
    )
    assert len(rows) >= 19
    for name, stated in rows:
        assert _value(stated.strip()) == pytest.approx(float(getattr(limits, name))), name
