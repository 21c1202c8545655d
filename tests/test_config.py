"""Fleet files: valid forms, and every class of bad input with file, line and key."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from auvform.config import MAX_FILE_BYTES, ConfigError, load, loads

from .conftest import CONFIGS

GOOD = """
version: 1
followers: 4
topologies:
  - name: degraded
    leader: [1]
    edges: [[1, 2], [2, 1], [3, 1], [4, 3]]
gains: {alpha: 0.25, beta: 0.92, T: 0.2}
""".lstrip("\n")


def err(text: str) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        loads(text, "f.yaml")
    return info.value


def test_shipped_configs_load():
    for p in sorted(CONFIGS.glob("*.yaml")):
        fleet = load(p)
        assert fleet.followers == 4
        assert fleet.gains.complete()


def test_three_graph_forms_agree():
    a = loads(GOOD)
    b = loads(
        GOOD.replace(
            "edges: [[1, 2], [2, 1], [3, 1], [4, 3]]",
            "adjacency: [[0,1,0,0],[1,0,0,0],[1,0,0,0],[0,0,1,0]]",
        )
    )
    c = loads(
        GOOD.replace(
            "edges: [[1, 2], [2, 1], [3, 1], [4, 3]]",
            "laplacian: [[1,-1,0,0],[-1,1,0,0],[-1,0,1,0],[0,0,-1,1]]",
        ).replace("leader: [1]", "leader_links: [1, 0, 0, 0]")
    )
    for f in (b, c):
        np.testing.assert_array_equal(a.topologies[0].adjacency, f.topologies[0].adjacency)
        np.testing.assert_array_equal(a.topologies[0].leader_links, f.topologies[0].leader_links)


def test_exponent_floats_and_defaults():
    f = loads(
        GOOD.replace("alpha: 0.25", "alpha: 25e-2").replace("T: 0.2", "T: 2e-1"), "x/my-fleet.yaml"
    )
    assert f.gains.alpha == 0.25 and f.gains.T == 0.2
    assert f.name == "my-fleet"
    f = loads(GOOD + "delay: {min: 1, max: 4}\n")
    assert f.delay is not None and f.delay.varying is True and f.delay.values == (1, 2, 3, 4)


def test_default_topology_names():
    f = loads(GOOD.replace("  - name: degraded\n    leader", "  - leader"))
    assert f.topologies[0].name == "topology-1"


@pytest.mark.parametrize(
    ("change", "line", "key", "fragment"),
    [
        (
            ("[4, 3]]", "[5, 3]]"),
            6,
            "topologies[0].edges[3]",
            "follower 5 does not exist (followers: 4)",
        ),
        (("[4, 3]]", "[4, 4]]"), 6, "topologies[0].edges[3]", "self-loop"),
        (("[4, 3]]", "[1, 2]]"), 6, "topologies[0].edges[3]", "listed twice"),
        (("alpha: 0.25", "alpha: -0.25"), 7, "gains.alpha", "must be positive"),
        (("alpha: 0.25", "alpha: 0"), 7, "gains.alpha", "must be positive"),
        (("beta: 0.92", "beta: .nan"), 7, "gains.beta", "finite"),
        (("T: 0.2", "T: .inf"), 7, "gains.T", "finite"),
        (("T: 0.2", "T: yes"), 7, "gains.T", "boolean"),
        (("T: 0.2", "T: '0.2'"), 7, "gains.T", "string"),
        (("T: 0.2", "T: 0.2, gamma: 3"), 7, "gains.gamma", "unknown key"),
        (("followers: 4", "followers: 0"), 2, "followers", "at least 1"),
        (("followers: 4", "followers: 2.5"), 2, "followers", "integer"),
        (("version: 1", "version: 2"), 1, "version", "unsupported version"),
        (("leader: [1]", "leader: [1, 1]"), 5, "topologies[0].leader[1]", "listed twice"),
        (("leader: [1]", "leader: [0]"), 5, "topologies[0].leader[0]", "does not exist"),
    ],
)
def test_bad_values(change, line, key, fragment):
    e = err(GOOD.replace(*change))
    assert (e.line, e.key) == (line, key), str(e)
    assert fragment in e.message
    assert e.column is not None
    assert str(e).startswith(f"f.yaml:{line}:{e.column}: {key}: ")


def test_duplicate_key():
    e = err(GOOD + "followers: 3\n")
    assert e.key == "followers" and "duplicate key" in e.message and e.line == 8


def test_unknown_top_key():
    e = err(GOOD + "gainz: 1\n")
    assert e.key == "gainz" and "unknown key" in e.message and e.line == 8


def test_missing_required():
    e = err("version: 1\nfollowers: 2\n")
    assert e.key == "topologies" and "required" in e.message


@pytest.mark.parametrize(
    ("graph", "key", "fragment"),
    [
        (
            "adjacency: [[0,1,0,0],[1,0,0,0],[1,0,0,0]]",
            "topologies[0].adjacency",
            "expected 4 entries",
        ),
        (
            "adjacency: [[0,1,0,0],[1,0,0,0],[1,0,0,0],[0,0,1]]",
            "topologies[0].adjacency[3]",
            "expected 4",
        ),
        (
            "adjacency: [[0,2,0,0],[1,0,0,0],[1,0,0,0],[0,0,1,0]]",
            "topologies[0].adjacency[0][1]",
            "0 or 1",
        ),
        (
            "adjacency: [[1,0,0,0],[1,0,0,0],[1,0,0,0],[0,0,1,0]]",
            "topologies[0].adjacency[0][0]",
            "self-loop",
        ),
        (
            "adjacency: [[0,yes,0,0],[1,0,0,0],[1,0,0,0],[0,0,1,0]]",
            "topologies[0].adjacency[0][1]",
            "boolean",
        ),
        (
            "laplacian: [[1,-1,0,0],[-1,1,0,0],[-1,0,2,0],[0,0,-1,1]]",
            "topologies[0].laplacian[2]",
            "row sums",
        ),
        (
            "laplacian: [[2,-2,0,0],[-1,1,0,0],[-1,0,1,0],[0,0,-1,1]]",
            "topologies[0].laplacian[0][1]",
            "0 or -1",
        ),
        ("edges: [[1, 2, 3]]", "topologies[0].edges[0]", "[receiver, sender]"),
    ],
)
def test_bad_graphs(graph, key, fragment):
    e = err(GOOD.replace("edges: [[1, 2], [2, 1], [3, 1], [4, 3]]", graph))
    assert e.key == key, str(e)
    assert fragment in e.message
    assert e.line == 6


def test_two_graph_forms_is_an_error():
    e = err(
        GOOD.replace("edges:", "adjacency: [[0,0,0,0],[0,0,0,0],[0,0,0,0],[0,0,0,0]]\n    edges:")
    )
    assert e.key == "topologies[0]" and "exactly one" in e.message


def test_leader_and_leader_links_is_an_error():
    e = err(GOOD.replace("leader: [1]", "leader: [1]\n    leader_links: [1, 0, 0, 0]"))
    assert e.key == "topologies[0]" and "not both" in e.message


@pytest.mark.parametrize(
    ("delay", "key", "fragment"),
    [
        ("{min: 3, max: 1}", "delay.min", "greater than max"),
        ("{min: -1, max: 1}", "delay.min", "at least 0"),
        ("{min: 1}", "delay", "'max' is required"),
        ("{min: 1, max: 2, varying: maybe}", "delay.varying", "true or false"),
    ],
)
def test_bad_delay(delay, key, fragment):
    e = err(GOOD + f"delay: {delay}\n")
    assert e.key == key and fragment in e.message and e.line == 8


def test_yaml_syntax_error_has_line():
    e = err(GOOD.replace("gains: {alpha: 0.25, beta: 0.92, T: 0.2}", "gains: {alpha: 0.25, beta"))
    assert e.line is not None and "invalid YAML" in e.message


def test_alias_bomb_is_bounded():
    bomb = ["a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    for i in range(1, 10):
        bomb.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    e = err("\n".join(bomb) + "\n")
    assert "too large" in e.message or "alias" in e.message


def test_top_level_not_mapping_and_empty():
    assert "top level" in err("- 1\n- 2\n").message
    assert "empty" in err("").message
    assert "empty" in err("# nothing\n").message


def test_tags_rejected():
    e = err(GOOD.replace("T: 0.2", "T: !!python/object:os.system 0.2"))
    assert "tag" in e.message


def test_file_errors(tmp_path):
    with pytest.raises(ConfigError, match="no such file"):
        load(tmp_path / "missing.yaml")
    d = tmp_path / "x.yaml"
    d.mkdir()
    with pytest.raises(ConfigError, match="directory"):
        load(d)
    big = tmp_path / "big.yaml"
    big.write_bytes(b"#" * (MAX_FILE_BYTES + 10))
    with pytest.raises(ConfigError, match="larger than"):
        load(big)
    bad = tmp_path / "latin1.yaml"
    bad.write_bytes(b"version: 1\nname: caf\xe9\n")
    with pytest.raises(ConfigError, match="UTF-8") as info:
        load(bad)
    assert info.value.line == 2
    nul = tmp_path / "nul.yaml"
    nul.write_bytes(b"version: 1\x00\x01\x02")
    with pytest.raises(ConfigError, match="binary"):
        load(nul)


def test_gains_partial_then_override():
    f = loads(GOOD.replace("gains: {alpha: 0.25, beta: 0.92, T: 0.2}", "gains: {alpha: 0.25}"))
    assert not f.gains.complete()
    g = f.with_gains(beta=0.92, T=0.2)
    assert g.gains.complete() and g.gains.alpha == 0.25


def test_lifted_dimension_is_capped():
    text = GOOD.replace("followers: 4", "followers: 4") + "delay: {min: 1, max: 50}\n"
    assert loads(text).delay.max == 50  # 2·4·51 = 408
    big = "version: 1\nfollowers: 64\ntopologies:\n  - leader: [1]\n    edges: [[2, 1]]\ndelay: {min: 1, max: 40}\n"
    e = err(big)
    assert e.key == "delay.max" and "dimension" in e.message


def test_simulation_section_checked_at_load():
    e = err(GOOD + "simulation: {path: spiral}\n")
    assert e.key == "simulation.path" and e.line == 8
    e = err(GOOD + "simulation:\n  offsets: [[1, 2], [3, 4]]\n")
    assert e.key == "simulation.offsets" and "4 points" in e.message


# ------------------------------------------------------------------ every error in one run

THREE = """
version: 1
followers: 3
topologies:
  - leader: [1]
    edges: [[2, 1], [5, 2], [3, 2]]
gains: {alpha: "0.25", beta: 0.92, T: 0.2}
swiching: {dwell: 5}
""".lstrip("\n")


def positions(e: ConfigError) -> list[tuple[int | None, int | None, str]]:
    return [(x.line, x.column, x.key) for x in e.errors]


def test_three_mistakes_three_errors_each_at_its_position():
    e = err(THREE)
    assert positions(e) == [
        (5, 21, "topologies[0].edges[1]"),
        (6, 9, "gains.alpha"),
        (7, 1, "swiching"),
    ]
    assert "follower 5 does not exist" in e.errors[0].message
    assert "remove the quotes" in e.errors[1].message
    assert "did you mean 'switching'?" in e.errors[2].message
    assert str(e) == str(e.errors[0]) and e.lines() == [str(x) for x in e.errors]
    # each fixed alone leaves the other two
    fixed = THREE.replace('"0.25"', "0.25")
    assert [k for *_, k in positions(err(fixed))] == ["topologies[0].edges[1]", "swiching"]


def test_a_bad_follower_count_does_not_cascade_into_the_ids():
    # followers is wrong: every follower id would be "wrong" too; only the count is reported,
    # beside the independent gains problem
    e = err(GOOD.replace("followers: 4", "followers: four").replace("beta: 0.92", "beta: -1"))
    assert [x.key for x in e.errors] == ["followers", "gains.beta"]


def test_a_typo_of_a_required_key_is_not_also_missing():
    e = err(GOOD.replace("followers:", "folowers:"))
    assert [x.key for x in e.errors] == ["folowers"]
    e = err(GOOD.replace("edges:", "edgse:"))
    assert [x.key for x in e.errors] == ["topologies[0].edgse"]


def test_a_bad_period_leaves_a_delay_in_seconds_unchecked():
    text = GOOD.replace("T: 0.2", "T: -0.2") + "delay: {min_s: 0.2, max_s: 0.8}\n"
    assert [x.key for x in err(text).errors] == ["gains.T"]


def test_independent_problems_in_every_section():
    text = (
        GOOD.replace("leader: [1]", "leader: [1, 1]")
        .replace("[4, 3]", "[4, 4]")
        .replace("name: degraded", "name: degraded\n    colour: red")
        + "delay: {min: 3, max: 1}\nswitching: {dwell: 0}\n"
        + "simulation: {path: paper-2e, seed: -1}\nduplicate: 1\n"
    )
    assert [x.key for x in err(text).errors] == [
        "topologies[0].colour",
        "topologies[0].leader[1]",
        "topologies[0].edges[3]",
        "delay.min",
        "switching.dwell",
        "duplicate",  # the simulation section waits for valid topologies (their names)
    ]
    text = (
        GOOD.replace("beta: 0.92", "beta: 0")
        + "delay: {min: 3, max: 1}\nsimulation: {path: paper-2e, seed: -1}\n"
    )
    assert [x.key for x in err(text).errors] == [
        "gains.beta",
        "delay.min",
        "simulation.path",
        "simulation.seed",
    ]


def test_duplicate_keys_are_collected_with_the_rest():
    text = GOOD.replace("version: 1", "version: 1\nfollowers: 4").replace("beta: 0.92", "beta: x")
    e = err(text)
    assert [x.key for x in e.errors] == ["followers", "gains.beta"]
    assert "duplicate key" in e.errors[0].message


def test_at_most_twenty_errors_then_stop():
    edges = ", ".join(f"[{9 + i}, 1]" for i in range(50))  # 50 bad follower ids
    e = err(GOOD.replace("[[1, 2], [2, 1], [3, 1], [4, 3]]", f"[{edges}]"))
    assert len(e.errors) == 20 and e.truncated
    assert e.lines()[-1] == "f.yaml: stopped after 20 errors"
    assert len({(x.line, x.column) for x in e.errors}) == 20  # each at its own item


@pytest.mark.parametrize(
    ("line", "key"),
    [
        ("gains: {alpha: 1.47500000000000019, beta: 0.92, T: 0.2}", "gains.alpha"),
        ("gains: {alpha: 0.25, beta: 0.92, T: 0.300000000000000016}", "gains.T"),
        (
            "gains: {alpha: 0.25, beta: 0.92, T: 0.2}\ndelay: {min_s: 0.2, max_s: 1.00000000000000001}",
            "delay.max_s",
        ),
    ],
)
def test_numbers_a_double_cannot_hold_exactly_are_refused(line, key):
    """Issue 23: 1.47500000000000019 was read as 59/40 (the double's shortest decimal), so a
    fleet unstable as written was proven stable as read. Every number is used exactly as
    written, or refused naming its key."""
    text = f"version: 1\nfollowers: 1\ntopologies: [{{leader: [1], edges: []}}]\n{line}\n"
    with pytest.raises(ConfigError) as e:
        loads(text, "f.yaml")
    assert e.value.key == key and "cannot be used exactly as written" in str(e.value)
    assert "write " in str(e.value)


def test_numbers_a_double_holds_exactly_read_as_written():
    fleet = loads(
        "version: 1\nfollowers: 1\ntopologies: [{leader: [1], edges: []}]\n"
        "gains: {alpha: 6.8e-2, beta: 0.2720, T: 2e-1}\n",
        "f.yaml",
    )
    from auvform.certificate import fleet_data

    d = fleet_data(fleet)
    assert (d.alpha, d.beta, d.T) == (Fraction(68, 1000), Fraction(272, 1000), Fraction(1, 5))


def test_gain_options_follow_the_same_rule():
    from auvform.options import OptionError, parse_gain

    assert parse_gain("0.068", "--alpha") == 0.068
    with pytest.raises(OptionError, match=r"--alpha: 0\.0680000000000000000001 cannot be used"):
        parse_gain("0.0680000000000000000001", "--alpha")
    with pytest.raises(OptionError, match="exponent out of range"):
        parse_gain("1e-999999999", "--T")


def test_numbers_refused_when_read_are_collected_with_the_rest():
    text = GOOD.replace("beta: 0.92", "beta: 0.920000000000000000001").replace(
        "followers: 4", "followers: 4\nname: ''"
    )
    e = err(text + "delay: {min: 1, max: 1e99999}\n")
    assert [x.key for x in e.errors] == ["name", "gains.beta", "delay.max"], e.lines()
    assert "cannot be used exactly as written" in e.errors[1].message
