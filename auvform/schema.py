"""JSON Schema (draft 2020-12) of the fleet file format, version 1.

The schema is for editors (completion, hover help, early red squiggles); the loader in
`auvform.config` is the authority and checks more (follower ids against ``followers``,
Laplacian row sums, self-loops in matrices, delay min ≤ max). Every file the schema rejects, the
loader rejects too (tested on the shipped configs and on mutations of them).
"""

from __future__ import annotations

from typing import Any

from auvform.limits import (
    MAX_COORDINATE,
    MAX_DELAY,
    MAX_DWELL,
    MAX_FOLLOWERS,
    MAX_FOLLOWERS_SPARSE,
    MAX_GAIN,
    MAX_NAME,
    MAX_PERIOD,
    MAX_RUNS,
    MAX_SCHEDULE,
    MAX_SEED,
    MAX_SPEED,
    MAX_TOPOLOGIES,
)

__all__ = ["SCHEMA_ID", "fleet_schema"]

SCHEMA_ID = "https://auvform.invalid/schema/fleet-v1.json"


def _matrix(entry: dict[str, Any]) -> dict[str, Any]:
    return {
        "type": "array",
        "minItems": 1,
        "maxItems": MAX_FOLLOWERS,
        "items": {"type": "array", "minItems": 1, "maxItems": MAX_FOLLOWERS, "items": entry},
    }


def _name() -> dict[str, Any]:
    """A fleet or topology name: printable, no surrounding spaces (the loader also refuses
    other control characters)."""
    return {
        "type": "string",
        "minLength": 1,
        "maxLength": MAX_NAME,
        "pattern": "^[^\\s\\x00-\\x1f\\x7f-\\x9f]([^\\x00-\\x1f\\x7f-\\x9f]*[^\\s\\x00-\\x1f\\x7f-\\x9f])?$",
    }


def _topology() -> dict[str, Any]:
    """One entry of ``topologies``: leader links G_B and the follower graph G."""
    follower_id = {"type": "integer", "minimum": 1, "maximum": MAX_FOLLOWERS_SPARSE}
    binary = {"enum": [0, 1]}
    name = _name()
    return {
        "type": "object",
        "description": "One communication topology: leader links G_B and the follower graph G.",
        "additionalProperties": False,
        "properties": {
            "name": name,
            "leader": {
                "description": "Followers (1-based) that receive the leader's state (b_i0 = 1).",
                "type": "array",
                "items": follower_id,
                "uniqueItems": True,
            },
            "leader_links": {
                "description": "The diagonal of B: b_i0 in {0, 1} per follower.",
                "type": "array",
                "items": binary,
                "minItems": 1,
                "maxItems": MAX_FOLLOWERS,
            },
            "edges": {
                "description": "[i, j]: follower i receives from follower j (a_ij = 1).",
                "type": "array",
                "items": {"type": "array", "items": follower_id, "minItems": 2, "maxItems": 2},
                "uniqueItems": True,
            },
            "edges_file": {
                "description": "File beside the fleet file with the edges: CSV 'i,j' (i receives "
                "from j, 1-based), .npz arrays i and j, or a .mtx adjacency (row = receiver).",
                "type": "string",
                "minLength": 1,
            },
            "leader_file": {
                "description": "File beside the fleet file: one follower id per line "
                "(or an .npz array i) receiving the leader.",
                "type": "string",
                "minLength": 1,
            },
            "adjacency": {**_matrix(binary), "description": "A, n x n 0/1, row = receiver."},
            "laplacian": {
                **_matrix({"type": "number"}),
                "description": "L = D - A: zero row sums, off-diagonal 0 or -1.",
            },
        },
        "oneOf": [
            {"required": ["leader"]},
            {"required": ["leader_links"]},
            {"required": ["leader_file"]},
        ],
        "allOf": [
            {
                "oneOf": [
                    {"required": ["edges"]},
                    {"required": ["adjacency"]},
                    {"required": ["laplacian"]},
                    {"required": ["edges_file"]},
                ]
            }
        ],
    }


def fleet_schema() -> dict[str, Any]:
    """The schema as a dict (``auvform schema`` prints it as JSON)."""
    positive = {"type": "number", "exclusiveMinimum": 0}
    name = _name()
    topology = _topology()
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": SCHEMA_ID,
        "title": "auvform fleet file, version 1",
        "description": "Leader-follower AUV formation: topologies, gains, sampling period, delay.",
        "type": "object",
        "additionalProperties": False,
        "required": ["version", "followers", "topologies"],
        # above MAX_FOLLOWERS followers only when every topology gives an edges_file
        "if": {"properties": {"topologies": {"items": {"required": ["edges_file"]}}}},
        "else": {"properties": {"followers": {"maximum": MAX_FOLLOWERS}}},
        "properties": {
            "version": {"const": 1},
            "name": name,
            "followers": {"type": "integer", "minimum": 1, "maximum": MAX_FOLLOWERS_SPARSE},
            "topologies": {
                "type": "array",
                "minItems": 1,
                "maxItems": MAX_TOPOLOGIES,
                "items": topology,
            },
            "gains": {
                "type": "object",
                "additionalProperties": False,
                "properties": {
                    "alpha": {**positive, "maximum": MAX_GAIN, "description": "Position gain α."},
                    "beta": {**positive, "maximum": MAX_GAIN, "description": "Velocity gain β."},
                    "T": {**positive, "maximum": MAX_PERIOD, "description": "Sampling period (s)."},
                },
            },
            "delay": _delay(),
            "switching": {
                "type": "object",
                "additionalProperties": False,
                "properties": {"dwell": {"type": "integer", "minimum": 1, "maximum": MAX_DWELL}},
            },
            "simulation": _simulation(),
            "vehicle": {
                "type": "object",
                "additionalProperties": False,
                "required": ["plant"],
                "description": "the vehicle run a gate requires (auvform certify)",
                "properties": {
                    "plant": {"enum": ["remus100"]},
                    "params": {"enum": ["prestero", "prestero-neutral", "fossen"]},
                    "runs": {"type": "integer", "minimum": 1, "maximum": MAX_RUNS},
                    "tolerance": {"type": "number", "exclusiveMinimum": 0, "maximum": 1e9},
                },
            },
        },
    }


def _simulation() -> dict[str, Any]:
    """The ``simulation`` section (`auvform.config.simulation_spec` checks it further)."""
    positive = {"type": "number", "exclusiveMinimum": 0}
    coordinate = {"type": "number", "minimum": -MAX_COORDINATE, "maximum": MAX_COORDINATE}
    point = {"type": "array", "minItems": 2, "maxItems": 3, "items": coordinate}
    delay_value = {"type": "integer", "minimum": 0, "maximum": MAX_DELAY}
    return {
        "type": "object",
        "additionalProperties": False,
        "properties": {
            "path": {"enum": ["paper-2d", "paper-3d", "line", "waypoints"]},
            "offsets": {"type": "array", "items": point, "maxItems": MAX_FOLLOWERS},
            "initial": {"type": "array", "items": point, "maxItems": MAX_FOLLOWERS},
            "waypoints": {"type": "array", "items": point, "minItems": 2},
            "rotate_offsets": {"type": "boolean"},
            "frame": {
                "enum": ["earth", "leader"],
                "description": "offsets fixed in the earth frame, or in the leader's path frame",
            },
            "seed": {"type": "integer", "minimum": 0, "maximum": MAX_SEED},
            "runs": {"type": "integer", "minimum": 1, "maximum": MAX_RUNS},
            "duration": positive,
            "speed": {**positive, "maximum": MAX_SPEED},
            "tolerance": positive,
            "current": {
                "type": "array",
                "minItems": 2,
                "maxItems": 3,
                "items": {"type": "number", "minimum": -5.0, "maximum": 5.0},
                "description": "ocean current (m/s) for the remus100 runs",
            },
            "current_walk": {
                "type": "number",
                "minimum": 0,
                "maximum": 1,
                "description": "Gauss-Markov current: white-noise intensity (m/s/sqrt(s))",
            },
            "current_tau": {
                **positive,
                "maximum": 1e6,
                "description": "Gauss-Markov current: correlation time (s)",
            },
            "current_max": {
                **positive,
                "maximum": 5.0,
                "description": "Gauss-Markov current: saturation of its speed (m/s)",
            },
            "current_vertical": {
                "type": "boolean",
                "description": "Gauss-Markov current: a vertical component too",
            },
            "packet_loss": {"type": "number", "minimum": 0, "exclusiveMaximum": 1},
            "delay_schedule": {
                "anyOf": [
                    {
                        "type": "string",
                        "pattern": "^(random|constant|max|witness|constant:0*([0-9]|[1-4][0-9]|50))$",
                    },
                    {
                        "type": "array",
                        "items": delay_value,
                        "minItems": 1,
                        "maxItems": MAX_SCHEDULE,
                    },
                ]
            },
            "topology_schedule": {
                "anyOf": [
                    {"enum": ["random", "witness"]},
                    {
                        "type": "array",
                        "minItems": 1,
                        "items": {
                            "type": "array",
                            "prefixItems": [
                                {"type": "string"},
                                {"type": "integer", "minimum": 1, "maximum": MAX_SCHEDULE},
                            ],
                            "minItems": 2,
                            "maxItems": 2,
                        },
                    },
                ]
            },
            "witness": {
                "type": "array",
                "minItems": 1,
                "items": {
                    "anyOf": [
                        delay_value,
                        {"type": "string"},
                        {
                            "type": "object",
                            "additionalProperties": False,
                            "minProperties": 1,
                            "properties": {
                                "delay": delay_value,
                                "topology": {"type": "string"},
                            },
                        },
                    ]
                },
            },
        },
    }


def _delay() -> dict[str, Any]:
    """The ``delay`` section: samples (min, max) or seconds (min_s, max_s), not both."""
    samples = {"type": "integer", "minimum": 0, "maximum": MAX_DELAY}
    secs = {"type": "number", "minimum": 0, "maximum": MAX_DELAY * MAX_PERIOD}
    return {
        "type": "object",
        "additionalProperties": False,
        "properties": {
            "min": {**samples, "description": "Smallest delay, in samples."},
            "max": {**samples, "description": "Largest delay, in samples."},
            "min_s": {**secs, "description": "Smallest delay in seconds (floor(min_s / T))."},
            "max_s": {**secs, "description": "Largest delay in seconds (ceil(max_s / T))."},
            "varying": {"type": "boolean"},
            "max_increase": {
                "type": "integer",
                "minimum": 1,
                "maximum": MAX_DELAY,
                "description": (
                    "The age model: with varying: true the delay grows by at most this many "
                    "samples per sample (seconds per second) and may drop freely; absent: any "
                    "jump (the paper's model)."
                ),
            },
        },
        "oneOf": [
            {
                "required": ["min", "max"],
                "not": {"anyOf": [{"required": ["min_s"]}, {"required": ["max_s"]}]},
            },
            {
                "required": ["min_s", "max_s"],
                "not": {"anyOf": [{"required": ["min"]}, {"required": ["max"]}]},
            },
        ],
    }
