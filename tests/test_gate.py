"""The CI gate: formats, schema, hostile inputs, mutations. Nothing may crash or hang."""

from __future__ import annotations

import json
import os
import re
import time
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from auvform.cli import app
from auvform.config import _SIMULATION_KEYS, ConfigError, load, loads
from auvform.schema import fleet_schema

from .conftest import CONFIGS, ROOT

jsonschema = pytest.importorskip("jsonschema")
runner = CliRunner()
EX = ROOT / "examples"
VALIDATOR = jsonschema.Draft202012Validator(fleet_schema())


def invoke(*args, env=None):
    return runner.invoke(app, [str(a) for a in args], env=env)


# ----------------------------------------------------------------------------- formats


def test_github_format_escapes_and_points_at_lines(tmp_path):
    bad = tmp_path / "bad, 100%.yaml"
    bad.write_text("version: 1\nfollowers: 4\ntopologies:\n  - leader: [1]\n    edges: [[9, 1]]\n")
    r = invoke(
        "certify",
        bad,
        EX / "theorem2-counterexample.yaml",
        "--no-simulate",
        env={"GITHUB_ACTIONS": "true"},
    )
    lines = r.stdout.strip().splitlines()
    assert len(lines) == 2 and all(ln.startswith("::error file=") for ln in lines)
    assert (
        "bad%2C 100%25.yaml" in lines[0]
        and ",line=5," in lines[0]
        and "title=auvform::" in lines[0]
    )
    # the delay witness points at the delay key's line
    delay_line = next(
        i
        for i, t in enumerate((EX / "theorem2-counterexample.yaml").read_text().splitlines(), 1)
        if t.startswith("delay:")
    )
    assert f",line={delay_line}," in lines[1]
    assert r.exit_code == 2


def test_every_format_covers_parse_errors(tmp_path):
    bad = tmp_path / "broken.yaml"
    bad.write_text("version: 1\nfollowers: [\n")
    for fmt in ("text", "json", "github", "junit"):
        r = invoke("certify", bad, "-f", fmt)
        assert r.exit_code == 2 and "Traceback" not in r.output, fmt
        assert "broken.yaml" in r.stdout + r.stderr
    r = invoke("certify", bad, "-f", "junit")
    assert "<error" in r.stdout and 'errors="1"' in r.stdout


def test_summary_line_and_output_file(tmp_path):
    out = tmp_path / "r.json"
    r = invoke("certify", CONFIGS, "--no-simulate", "-f", "json", "-o", out)
    assert r.exit_code == 0 and r.stdout == ""
    assert json.loads(out.read_text())["summary"]["certified"] == 3
    assert (
        r.stderr.strip().splitlines()[-1]
        == "3 certified, 0 rejected, 0 inconclusive, 0 invalid in 3 files"
    )


def test_no_color_respected(tmp_path):
    r = invoke(
        "certify",
        CONFIGS / "paper-example-1.yaml",
        "--no-simulate",
        env={"NO_COLOR": "1", "FORCE_COLOR": "1"},
    )
    assert "\x1b[" not in r.stdout


def test_help_shows_examples_and_completion():
    r = invoke("--help")
    assert r.exit_code == 0 and "Example" in r.stdout
    for cmd in ("certify", "topology", "simulate", "sweep", "schema"):
        h = invoke(cmd, "--help")
        assert h.exit_code == 0 and "Example" in h.stdout, cmd
    assert "--install-completion" in r.stdout


def test_precommit_hook_definition():
    hooks = yaml.safe_load((ROOT / ".pre-commit-hooks.yaml").read_text())
    h = hooks[0]
    assert h["id"] == "auvform-certify" and h["entry"].startswith("auvform certify")
    assert h["types"] == ["yaml"] and re.search(h["files"], "fleets/north.yaml")


# ----------------------------------------------------------------------------- schema


def shipped():
    return sorted(CONFIGS.glob("*.yaml")) + sorted(EX.glob("*.yaml"))


def test_schema_accepts_every_shipped_config():
    for p in shipped():
        doc = yaml.safe_load(p.read_text())
        errors = list(VALIDATOR.iter_errors(doc))
        assert not errors, (p, errors[0].message if errors else None)


def test_schema_and_loader_know_the_same_simulation_keys():
    assert set(fleet_schema()["properties"]["simulation"]["properties"]) == set(_SIMULATION_KEYS)


def test_schema_print_is_valid_json_schema():
    r = invoke("schema")
    doc = json.loads(r.stdout)
    jsonschema.Draft202012Validator.check_schema(doc)


MUTATIONS = [
    ("followers", "followers", 0),
    ("followers", "followers", "four"),
    ("version", "version", 2),
    ("gains.alpha", "gains", {"alpha": -1, "beta": 0.9, "T": 0.2}),
    ("gains", "gains", {"alpha": 0.2, "beta": 0.9, "T": 0.2, "gamma": 1}),
    ("delay", "delay", {"min": 1}),
    ("extra", "colour", "red"),
    ("topologies", "topologies", []),
]


@pytest.mark.parametrize(("label", "key", "value"), MUTATIONS)
def test_schema_invalid_is_loader_invalid(label, key, value):
    doc = yaml.safe_load((CONFIGS / "paper-example-1.yaml").read_text())
    doc[key] = value
    assert list(VALIDATOR.iter_errors(doc)), label
    with pytest.raises(ConfigError):
        loads(yaml.safe_dump(doc), "m.yaml")


def test_schema_invalid_topologies_are_loader_invalid():
    base = yaml.safe_load((CONFIGS / "paper-example-2.yaml").read_text())
    variants = [
        {"leader": [1]},  # no graph
        {"leader": [1], "edges": [[1, 2]], "adjacency": [[0, 1], [1, 0]]},  # two graphs
        {"edges": [[1, 2]]},  # no leader links
        {"leader": [1], "edges": [[1, 2, 3]]},
        {"leader": [0], "edges": [[1, 2]]},
        {"leader": [1], "adjacency": [[0, 2, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0]]},
    ]
    for v in variants:
        doc = dict(base, topologies=[v])
        assert list(VALIDATOR.iter_errors(doc)), v
        with pytest.raises(ConfigError):
            loads(yaml.safe_dump(doc), "m.yaml")


# ----------------------------------------------------------------------------- hostile inputs


def hostile(tmp: Path) -> dict[str, Path]:
    good = (CONFIGS / "paper-example-1.yaml").read_bytes()
    files: dict[str, bytes] = {
        "truncated.yaml": good[: len(good) // 2] + b"[[[",
        "garbage.yaml": bytes(range(256)) * 64,
        "deep.yaml": b"a: " + b"[" * 100_000 + b"]" * 100_000,
        "deep-block.yaml": b"a:\n" + b"".join(b" " * i + b"- \n" for i in range(3000)),
        "alias-bomb.yaml": b"a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n"
        + b"".join(
            f"a{i}: &a{i} [".encode() + b", ".join([f"*a{i - 1}".encode()] * 10) + b"]\n"
            for i in range(1, 12)
        ),
        "huge-number.yaml": good.replace(b"alpha: 0.25", b"alpha: 1e400"),
        "huge-int.yaml": good.replace(b"followers: 4", b"followers: " + b"9" * 5000),
        "huge-gain.yaml": good.replace(b"alpha: 0.25", b"alpha: 1e300"),
        "million.yaml": b"version: 1\nfollowers: 4\ntopologies:\n  - leader: [1]\n    adjacency: ["
        + b",".join([b"0"] * 1_000_000)
        + b"]\n",
        "latin1.yaml": good.replace(b"ideal", b"id\xe9al"),
        "utf16.yaml": good.decode().encode("utf-16"),
        "empty.yaml": b"",
        "only-comment.yaml": b"# nothing\n",
        "list.yaml": b"- 1\n- 2\n",
        "tabs.yaml": b"version: 1\n\tfollowers: 4\n",
        "python-tag.yaml": b"!!python/object/apply:os.system ['echo hi']\n",
        "nul.yaml": good + b"\x00",
        "dup-keys.yaml": good + b"version: 1\n",
    }
    out = {}
    for name, data in files.items():
        p = tmp / name
        p.write_bytes(data)
        out[name] = p
    d = tmp / "x.yaml"
    d.mkdir()
    out["dir.yaml"] = d
    loop = tmp / "loop.yaml"
    loop.symlink_to(tmp / "loop2.yaml")
    (tmp / "loop2.yaml").symlink_to(loop)
    out["loop.yaml"] = loop
    fifo = tmp / "fifo.yaml"
    os.mkfifo(fifo)
    out["fifo.yaml"] = fifo
    locked = tmp / "locked.yaml"
    locked.write_bytes(good)
    locked.chmod(0)
    if os.geteuid() != 0:  # root reads anything: the case only exists for other users
        out["locked.yaml"] = locked
    return out


def test_hostile_corpus_exit_2_one_line_fast(tmp_path):
    for name, p in hostile(tmp_path).items():
        for fmt in ("text", "json"):
            t0 = time.perf_counter()
            r = invoke("certify", p, "--no-simulate", "-f", fmt)
            dt = time.perf_counter() - t0
            assert r.exit_code == 2, (name, r.exit_code, r.output[-300:])
            assert "Traceback" not in r.output, name
            errors = [ln for ln in r.stderr.splitlines() if ln.startswith("auvform: error:")]
            assert len(errors) == 1, (name, r.stderr)
            assert dt < 1.5, (name, dt)  # generous for a loaded CI machine; typically < 0.3 s
            if fmt == "json":
                assert json.loads(r.stdout)["results"][0]["verdict"] == "invalid"


def test_bad_file_in_folder_does_not_stop_the_others(tmp_path):
    (tmp_path / "a.yaml").write_text((CONFIGS / "paper-example-1.yaml").read_text())
    (tmp_path / "b.yml").write_bytes(b"\xff\xfe garbage")
    r = invoke("certify", tmp_path, "--no-simulate", "-f", "json")
    doc = json.loads(r.stdout)
    assert [x["verdict"] for x in doc["results"]] == ["certified", "invalid"] and r.exit_code == 2


# ----------------------------------------------------------------------------- mutations


def reformat(doc: dict, seed: int) -> str:
    """The same document with keys reordered, flow/block style swapped and comments added."""
    import random

    rnd = random.Random(seed)

    def shuffle(x):
        if isinstance(x, dict):
            items = list(x.items())
            rnd.shuffle(items)
            return {k: shuffle(v) for k, v in items}
        if isinstance(x, list):
            return [shuffle(v) for v in x]
        return x

    text = yaml.safe_dump(
        shuffle(doc), sort_keys=False, default_flow_style=rnd.choice([None, False, True])
    )
    return "# reformatted\n" + text + "\n# end\n"


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from([p.name for p in shipped()]), st.integers(0, 10**6))
def test_verdict_unchanged_by_key_order_and_formatting(name, seed):
    p = next(x for x in shipped() if x.name == name)
    from auvform.certification import CertifyOptions, certify

    a = certify(load(p), CertifyOptions(simulate=False))
    b = certify(
        loads(reformat(yaml.safe_load(p.read_text()), seed), "re.yaml"),
        CertifyOptions(simulate=False),
    )
    assert a.verdict == b.verdict
    assert a.witness == b.witness or a.witness is None or a.witness.kind == b.witness.kind


def mutate(text: str, rnd_bytes: bytes) -> str:
    lines = text.splitlines()
    ops = []
    for i in range(0, len(rnd_bytes) - 2, 3):
        op, at, val = rnd_bytes[i] % 6, rnd_bytes[i + 1] % max(1, len(lines)), rnd_bytes[i + 2]
        if op == 0 and lines:
            del lines[at]
        elif op == 1:
            lines.insert(at, lines[val % len(lines)] if lines else "")
        elif op == 2 and lines:
            line = lines[at]
            k = val % (len(line) + 1)
            lines[at] = line[:k] + line[k + 1 :]
        elif op == 3 and lines:
            line = lines[at]
            k = val % (len(line) + 1)
            lines[at] = line[:k] + chr(32 + val % 95) + line[k:]
        elif op == 4 and lines:
            lines[at] = re.sub(r"\d+(\.\d+)?", lambda m, v=val: str(v - 128), lines[at], count=1)
        elif op == 5 and lines:
            lines[at] = "  " + lines[at]
        ops.append(op)
    return "\n".join(lines) + "\n"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from([p.name for p in shipped()]), st.binary(min_size=3, max_size=30))
def test_mutated_configs_never_crash(tmp_path_factory, name, rnd):
    p = next(x for x in shipped() if x.name == name)
    f = tmp_path_factory.mktemp("mut") / "m.yaml"
    f.write_text(mutate(p.read_text(), rnd))
    r = invoke("certify", f, "--no-simulate", "--product-work", "1e8", "-f", "json")
    assert r.exit_code in (0, 1, 2), r.output
    assert r.exception is None or isinstance(r.exception, SystemExit), repr(r.exception)
    # the CLI turns a crash into an "inconclusive (internal error)" verdict: that is a failure here
    assert "internal error" not in (r.stdout + r.stderr).lower(), r.output
    assert "Traceback" not in r.output
    json.loads(r.stdout)


@settings(max_examples=150, deadline=None)
@given(st.binary(max_size=400))
def test_fuzz_bytes_loader(data):
    """Arbitrary bytes: a fleet or a ConfigError, nothing else (fuzz harness in bench/fuzz.py)."""
    from auvform.config import MAX_FILE_BYTES

    assert len(data) < MAX_FILE_BYTES
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        return
    try:
        loads(text, "fuzz.yaml")
    except ConfigError as e:
        assert "\n" not in str(e) and str(e).isprintable()
