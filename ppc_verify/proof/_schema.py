"""The JSON Schema of `ProofResult.to_json()` (``ppc-verify schema proof``; the shipped file
ppc_verify/schemas/proof.schema.json is its output)."""

from __future__ import annotations

from typing import Any

__all__ = ["PROOF_SCHEMA"]

_NUM_OR_NULL: dict[str, Any] = {"type": ["number", "null"]}
_CLOSEST: dict[str, Any] = {
    "type": ["object", "null"],
    "description": "Where the certified bound of |ŝ| is largest: the bound, a time interval, the edge as written.",
    "properties": {
        "bound": {"type": "number"}, "t": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
        "edge": {"type": "array", "items": {"type": "integer"}}, "graph": {"type": "string"},
        "coordinate": {"type": "integer"},
    },
    "required": ["bound", "t", "edge", "graph", "coordinate"],
}
_BREACH: dict[str, Any] = {
    "type": ["object", "null"],
    "description": "The refutation's certificate: a breach of 1 − 1e-6 (kind breach), a funnel left by the "
                   "escape certificate (funnel-exit), or Assumption 3 failing at a switch (assumption3); "
                   "t encloses when.",
    "properties": {
        "kind": {"enum": ["breach", "funnel-exit", "assumption3"]},
        "t": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
        "edge": {"type": "array", "items": {"type": "integer"}}, "graph": {"type": "string"},
        "which": {"enum": ["y", "z"]}, "coordinate": {"type": "integer"},
    },
    "required": ["kind", "t", "edge", "graph", "which"],
}
_MARGINS: dict[str, Any] = {
    "type": "object", "properties": {"y": _NUM_OR_NULL, "z": _NUM_OR_NULL}, "required": ["y", "z"],
    "description": "Certified lower bounds of 1 − max |ŷ| and 1 − max |ẑ| over [0, T] (null unless proven).",
}
_STATUS: dict[str, Any] = {"enum": ["proven", "refuted", "undecided"]}
_CONTROL: dict[str, Any] = {
    "type": ["object", "null"],
    "description": "The certified upper bound of the peak |u_i,k(t)| (every agent and coordinate) over [0, T] for "
                   "the whole initial set, where it is attained (agent 1-based, t a step), and whether it "
                   "certifies limits.u_max (null: no limit declared); null unless the steps cover [0, T]. In a "
                   "piece: the bound over [0, until].",
    "properties": {
        "peak_upper": {"type": "number"}, "agent": {"type": "integer"}, "coordinate": {"type": "integer"},
        "t": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
        "u_max": {"type": ["string", "null"]}, "u_max_certified": {"type": ["boolean", "null"]},
        "until": {"type": "number"}, "until_exact": {"type": "string"},
    },
    "required": ["peak_upper", "agent", "coordinate", "t"],
}
_PIECE: dict[str, Any] = {
    "type": "object",
    "properties": {
        "status": _STATUS, "refutation": {"enum": ["breach", "assumption3", None]}, "reason": {"type": "string"},
        "lower": {"type": "array", "items": {"type": "string"}},
        "upper": {"type": "array", "items": {"type": "string"}},
        "share": {"type": "number"}, "depth": {"type": "integer"}, "margins": _MARGINS,
        "closest": {"type": "object", "properties": {"y": _CLOSEST, "z": _CLOSEST}},
        "breach": _BREACH, "where": {"type": ["object", "null"]}, "t_reached": {"type": "number"},
        "steps": {"type": "integer"}, "width": {"type": "number"}, "wall_time": {"type": "number"},
        "control": _CONTROL,
    },
    "required": ["status", "reason", "lower", "upper", "share", "margins", "breach", "t_reached"],
}
_REGION: dict[str, Any] = {
    "type": ["object", "null"],
    "description": "The falsifier's admissible region scaled by c (|ŷ|, |ẑ| ≤ c on the first graph at t = 0, "
                   "docs/proof.md, 'The admissible region'); null for a box.",
    "properties": {"scale": {"type": "string"}, "scale_float": {"type": "number"}},
    "required": ["scale"],
}
_TRIED: dict[str, Any] = {
    "type": "object",
    "properties": {"scale": {"type": "string"}, "scale_float": {"type": "number"}, "status": _STATUS,
                   "wall_time": {"type": "number"}},
    "required": ["scale", "status"],
}
_FIND_REGION: dict[str, Any] = {
    "type": ["object", "null"],
    "description": "--find-region: every c tried (in order) with its outcome, and the largest c proven "
                   "(always one that was proven; null when none was).",
    "properties": {
        "tried": {"type": "array", "items": _TRIED, "minItems": 1},
        "largest_proven": {"type": ["string", "null"]}, "largest_proven_float": _NUM_OR_NULL,
        "top": {"type": "string"}, "steps": {"type": "integer"},
    },
    "required": ["tried", "largest_proven"],
}
_FLOATS: dict[str, Any] = {"type": "array", "items": {"type": "number"}}
_BAND: dict[str, Any] = {
    "type": "object",
    "description": "One edge's normalized error on one piece: lo ≤ ŝ(t) ≤ hi on [t0, t1] for every state of the piece.",
    "properties": {
        "piece": {"type": "integer"}, "which": {"enum": ["y", "z"]},
        "edge": {"type": "array", "items": {"type": "integer"}}, "coordinate": {"type": "integer"},
        "t": {"type": "array", "items": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}},
        "lo": _FLOATS, "hi": _FLOATS,
    },
    "required": ["piece", "which", "edge", "coordinate", "t", "lo", "hi"],
}
PROOF_SCHEMA: dict[str, Any] = {
    "title": "ppc-verify proof result",
    "type": "object",
    "properties": {
        "schema_version": {"const": 1},
        "status": _STATUS,
        "refutation": {"enum": ["breach", "assumption3", None]},
        "reason": {"type": "string"},
        "design": {"type": "string"},
        "horizon": {"type": "number"},
        "horizon_exact": {"type": "string"},
        "initial_set": {"type": "object"},
        "margins": _MARGINS,
        "closest": {"type": "object", "properties": {"y": _CLOSEST, "z": _CLOSEST}},
        "breach": _BREACH,
        "shares": {"type": "object", "properties": {k: {"type": "number"} for k in ("proven", "refuted", "undecided")}},
        "width": {"type": "number"},
        "steps": {"type": "integer"},
        "wall_time": {"type": "number"},
        "engine": {"type": "string"},
        "pieces": {"type": "array", "items": _PIECE},
        "region": _REGION,
        "find_region": _FIND_REGION,
        "bands": {"type": ["array", "null"], "items": _BAND,
                  "description": "The enclosure bands (--plot, check --prove); null when not recorded."},
        "control": _CONTROL,
    },
    "required": ["schema_version", "status", "horizon", "margins", "closest", "breach", "pieces"],
}
