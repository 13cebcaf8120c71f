"""The switching signal as design data: a design's ``switching`` block reduced to *segments*
``(start, length, graph)``, all instants exact Fractions; consecutive segments with the same
graph are merged, since no switch happens between them."""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import TYPE_CHECKING

from ._switching import SequenceSwitching

if TYPE_CHECKING:
    from ._model import Design

__all__ = ["Segment", "SwitchingSignal", "reached_graphs", "signal_of"]


@dataclass(frozen=True)
class Segment:
    """Graph ``graph`` is active on ``[start, start + length)``; ``length`` None means forever."""

    start: Fraction
    length: Fraction | None
    graph: str


@dataclass(frozen=True)
class SwitchingSignal:
    """A switching signal: ``cycle`` repeats forever when ``periodic``; otherwise its last
    segment lasts forever."""

    cycle: tuple[Segment, ...]
    periodic: bool

    @property
    def period(self) -> Fraction | None:
        if not self.periodic:
            return None
        return sum((s.length or Fraction(0) for s in self.cycle), Fraction(0))

    @property
    def dwell_time(self) -> Fraction | None:
        """The shortest time any graph stays active (None: the graph never switches)."""
        if len(self.cycle) == 1:
            return None
        lengths = [s.length for s in self.cycle if s.length is not None]
        if self.periodic and self.cycle[0].graph == self.cycle[-1].graph:
            # the last segment runs on into the first one of the next period: one interval
            first, last = lengths[0], lengths[-1]
            lengths = [first + last, *lengths[1:-1]]
        return min(lengths) if lengths else None

    def switching_instants(self, horizon: Fraction) -> list[Fraction]:
        """Instants in (0, horizon) where the active graph changes."""
        instants: list[Fraction] = []
        if not self.periodic:
            return [s.start for s in self.cycle[1:] if s.start < horizon]
        period = self.period
        assert period is not None and period > 0
        k = 0
        while k * period < horizon:
            for index, seg in enumerate(self.cycle):
                t = k * period + seg.start
                if t <= 0 or t >= horizon:
                    continue
                previous = self.cycle[index - 1].graph
                if previous != seg.graph:
                    instants.append(t)
            k += 1
        return instants

    def graph_at(self, t: Fraction) -> str:
        """The graph active at instant ``t`` (right-continuous)."""
        if self.periodic:
            period = self.period
            assert period is not None
            t = t - period * (t // period)
        for segment in self.cycle:
            if segment.length is None or t < segment.start + segment.length:
                return segment.graph
        return self.cycle[-1].graph


def _merge(segments: list[Segment]) -> tuple[Segment, ...]:
    merged: list[Segment] = []
    for seg in segments:
        if merged and merged[-1].graph == seg.graph:
            last = merged[-1]
            length = None if last.length is None or seg.length is None else last.length + seg.length
            merged[-1] = Segment(last.start, length, last.graph)
        else:
            merged.append(seg)
    return tuple(merged)


def signal_of(design: Design) -> SwitchingSignal:
    """The design's switching signal as segments (exact)."""
    sw = design.switching
    if isinstance(sw, SequenceSwitching):
        tau = sw.dwell_time
        raw = [Segment(k * tau, tau, g) for k, g in enumerate(sw.sequence)]
        if not sw.repeat:
            raw[-1] = Segment(raw[-1].start, None, raw[-1].graph)
        return SwitchingSignal(_merge(raw), sw.repeat)
    entries = sw.schedule
    raw = []
    for k, entry in enumerate(entries):
        if k + 1 < len(entries):
            length: Fraction | None = entries[k + 1].at - entry.at
        elif sw.period is not None:
            length = sw.period - entry.at
        else:
            length = None
        raw.append(Segment(entry.at, length, entry.graph))
    return SwitchingSignal(_merge(raw), sw.period is not None)


def reached_graphs(signal: SwitchingSignal) -> tuple[str, ...]:
    """The graphs the signal activates, in order of first activation (every segment of a valid
    design has a positive length, so each graph of the cycle is active for some time)."""
    return tuple(dict.fromkeys(s.graph for s in signal.cycle))
