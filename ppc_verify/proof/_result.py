"""The result of `ppc_verify.proof.prove`: the outcome of every piece of the initial set and the
whole set's status (docs/proof.md, "Outcomes" and "JSON")."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any, Literal

from ._run import PieceOutcome

__all__ = ["ProofResult", "ProofStatus"]

ProofStatus = Literal["proven", "refuted", "undecided"]
SCHEMA_VERSION = 1


@dataclass(frozen=True)
class ProofResult:
    """``status``: proven (every piece proven), refuted (some piece refuted: its certificate
    holds for every state of that piece), or undecided. ``margins`` are certified lower bounds of
    ``1 − max |ŷ|`` and ``1 − max |ẑ|`` over the proven pieces (None unless proven)."""

    status: ProofStatus
    design: str
    horizon: float
    horizon_exact: str
    initial_set: dict[str, Any]
    pieces: tuple[PieceOutcome, ...]
    wall_time: float
    engine: str = "this process"
    refutation: str | None = None
    reason: str = ""
    margins: dict[str, float | None] = field(default_factory=lambda: {"y": None, "z": None})
    closest: dict[str, Any] = field(default_factory=lambda: {"y": None, "z": None})
    breach: dict[str, Any] | None = None
    region: dict[str, Any] | None = None
    """``{"scale": c, …}`` when the initial set is the falsifier's admissible region scaled by c."""
    find_region: dict[str, Any] | None = None
    """``{"tried": [{"scale", "status", …}], "largest_proven": c | None, …}`` of ``find_region``."""
    bands: tuple[dict[str, Any], ...] | None = None
    """The enclosure bands of ``ŷ``, ``ẑ`` per step (``prove(..., bands=True)``): per piece, the
    worst series of each kind, ``{"piece", "which", "edge", "coordinate", "t": [[t0, t1], …],
    "lo": […], "hi": […]}`` with ``lo ≤ ŝ(t) ≤ hi`` on ``[t0, t1]`` for every state of the piece."""
    control: dict[str, Any] | None = None  # the certified peak |u| over [0, T] (proof/_control.py)

    @property
    def proven(self) -> bool:
        return self.status == "proven"

    @property
    def shares(self) -> dict[str, float]:
        """The proven / refuted / undecided share of the initial set's volume."""
        out = {"proven": 0.0, "refuted": 0.0, "undecided": 0.0}
        for p in self.pieces:
            out[p.status] += p.share
        return out

    @property
    def width(self) -> float:
        """The largest enclosure width at the end of any piece."""
        return max((p.width for p in self.pieces), default=0.0)

    def to_json(self) -> dict[str, Any]:
        """The JSON form (ppc_verify/schemas/proof.schema.json)."""
        return {
            "schema_version": SCHEMA_VERSION,
            "status": self.status, "refutation": self.refutation, "reason": self.reason,
            "design": self.design, "horizon": self.horizon, "horizon_exact": self.horizon_exact,
            "initial_set": self.initial_set, "margins": dict(self.margins), "closest": dict(self.closest),
            "breach": self.breach, "shares": self.shares, "width": self.width,
            "steps": sum(p.steps for p in self.pieces), "wall_time": self.wall_time, "engine": self.engine,
            "pieces": [p.to_json() for p in self.pieces],
            "region": self.region, "find_region": self.find_region,
            "bands": list(self.bands) if self.bands is not None else None,
            "control": self.control,
        }

    def to_json_text(self) -> str:
        return json.dumps(self.to_json(), indent=2)

    def _repr_html_(self) -> str:
        """Jupyter display: the outcome, margins and pieces (rendered by report/)."""
        from .._display import View, render

        return render(View.PROOF_HTML, self)
