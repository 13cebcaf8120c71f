"""``ppc-verify simulate``: parser and command (see docs/cli.md, "simulate")."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ._options import terminal_of
from ._output import EXIT_FAIL, EXIT_INVALID, EXIT_PASS, output_problem, write_stdout
from ._report import add_max_file_bytes
from ._synthesize import quiet

__all__ = ["add_parser", "cmd_simulate"]


def add_parser(commands: Any, common: list[Any]) -> None:
    """Register ``simulate`` on the sub-command parsers."""
    sim = commands.add_parser(
        "simulate", parents=common, help="the closed loop of protocol (u1), with plots like the paper's Figs. 2-3",
        description="Simulate the closed loop from the design's initial_state (or, without one, "
        "the first seeded random state inside the funnels), checking Assumption 3 at every switch "
        "and the funnels throughout. Exit 0 when the funnels hold, 1 on a funnel breach, an "
        "Assumption 3 violation or an integrator error, 2 on invalid input.",
    )
    sim.add_argument("file", metavar="FILE", help="design file")
    sim.add_argument("--horizon", metavar="T", help="simulated time in seconds (default: simulation.horizon)")
    sim.add_argument("--plot", metavar="OUT.png",
                     help="draw relative errors with their funnels and the states (format by extension: "
                     "png, pdf, svg, ...)")
    sim.add_argument("--save", metavar="OUT", help="save trajectories to OUT.npz, OUT.csv or OUT.mat (MATLAB)")
    sim.add_argument("--format", choices=["text", "json"], default="text")
    add_max_file_bytes(sim)


def _simulate_outputs_problem(args: argparse.Namespace) -> str | None:
    """What is wrong with ``--save`` and ``--plot``, found before the simulation runs."""
    if args.save:
        problem = output_problem(args.save, inputs=[args.file], suffixes=(".npz", ".csv", ".mat"))
        if problem:
            return f"--save {problem}"
    if args.plot:
        from ..report import plot_format_problem

        problem = plot_format_problem(args.plot) or output_problem(args.plot, inputs=[args.file])
        if problem:
            return f"--plot {problem}"
    return None


def cmd_simulate(args: argparse.Namespace) -> int:
    from .._errors import InputError, PPCVerifyError
    from .._numbers import parse_exact
    from ..design import load_design

    written: list[tuple[str, str]] = []
    try:
        design = load_design(args.file, max_bytes=args.max_file_bytes)
        try:
            horizon = None if args.horizon is None else parse_exact(args.horizon)
        except ValueError as exc:
            raise InputError(f"--horizon: {exc}") from None
        problem = _simulate_outputs_problem(args)
        if problem:
            raise InputError(problem)
        from ..design import sample_initial_states
        from ..simulation import simulate

        initial = None
        if design.initial_state is None:
            initial = sample_initial_states(design, 1, design.simulation.seed)[0]
        with terminal_of(args).spinner("simulating"):
            result = simulate(
                design, horizon=horizon, initial_state=initial, keep_trajectories=bool(args.plot or args.save)
            )
        if result.trajectories is not None:
            if args.save:
                from ..report import save_simulation

                written.append(("trajectories", str(save_simulation(result, args.save))))
            if args.plot:
                from ..report import plot_simulation

                written.append(("plot", str(plot_simulation(result, design, args.plot))))
    except PPCVerifyError as exc:  # invalid input, an output that cannot be written, matplotlib missing
        sys.stderr.write(f"ppc-verify simulate: {exc}\n")
        return EXIT_INVALID
    if args.format == "json":
        write_stdout(json.dumps(result.to_json(), indent=2, ensure_ascii=False) + "\n")
    else:
        from ..report import render_simulation

        text = render_simulation(result)
        if initial is not None:
            text += "\n  (no initial_state in the design: simulated the first seeded sample inside the funnels)"
        if (args.plot or args.save) and result.trajectories is None:
            text += "\n  nothing to plot or save: the run stopped before its first step"
        for label, path in written:
            text += f"\n  wrote {label} to {path}"
        write_stdout(quiet(args, text))
    from ..simulation import SimulationStatus

    return EXIT_PASS if result.status is SimulationStatus.OK else EXIT_FAIL
