"""The design: pydantic models with exact numbers, loading (JSON, YAML, TOML, Python data), graph and
initial-state forms, and which performance function applies to which edge (docs/design-format.md).

This is the subpackage's face: the rest of the package and the tests import these names from
``ppc_verify.design``, never from its private modules; each loads on first use (`ppc_verify._lazy`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import lazy_getattr

if TYPE_CHECKING:  # the lazily loaded names below, for type checkers
    from .._numbers import BadNumber as BadNumber
    from .._numbers import format_exact as format_exact
    from .._numbers import parse_decimal as parse_decimal
    from .._numbers import parse_exact as parse_exact
    from ._certificate import OBJECTIVES as OBJECTIVES
    from ._certificate import AttemptRecord as AttemptRecord
    from ._certificate import CertificateRecord as CertificateRecord
    from ._certificate import Method as _CertificateMethod
    from ._certificate import Objective as Objective
    from ._certificate import Outcome as Outcome
    from ._datafiles import read_data_file as read_data_file
    from ._formats import DESIGN_SUFFIXES as DESIGN_SUFFIXES
    from ._formats import parse_toml_text as parse_toml_text
    from ._formats import parse_yaml_text as parse_yaml_text
    from ._formats import read_design_file as read_design_file
    from ._gain_names import GAIN_NAMES as GAIN_NAMES
    from ._gain_names import REQUIRED_GAINS as REQUIRED_GAINS
    from ._gain_names import UNCONDITIONED_GAINS as UNCONDITIONED_GAINS
    from ._graphs import first_occurrences as first_occurrences
    from ._graphs import union_keys as union_keys
    from ._initial import StateValues as StateValues
    from ._initial import state_from_rows as state_from_rows
    from ._jsonload import parse_json_text as parse_json_text
    from ._model import Design as Design
    from ._model import declared_name as declared_name
    from ._model import design_from_data as design_from_data
    from ._model import load_design as load_design
    from ._performance import PerformanceFunction as PerformanceFunction
    from ._performance import _rho0_ball
    from ._performance import distinct_functions as distinct_functions
    from ._performance import edge_function_codes as edge_function_codes
    from ._performance import rho_at_zero_exceeds as rho_at_zero_exceeds
    from ._performance import rho_zero_enclosure as rho_zero_enclosure
    from ._performance_models import FAMILY_TAGS as FAMILY_TAGS
    from ._performance_models import Exponential as Exponential
    from ._performance_models import ExponentialPerformance as ExponentialPerformance
    from ._performance_models import ExpressionPerformance as ExpressionPerformance
    from ._performance_models import PerformanceFamily as PerformanceFamily
    from ._performance_models import PerformanceSpec as PerformanceSpec
    from ._sampling import SpanningForest as SpanningForest
    from ._sampling import sample_initial_states as sample_initial_states
    from ._sampling import tree_sums as tree_sums
    from ._settings import DEFAULT_CONSENSUS_TOLERANCE as DEFAULT_CONSENSUS_TOLERANCE
    from ._settings import Gains as Gains
    from ._settings import Method as _SimulationMethod
    from ._signal import Segment as Segment
    from ._signal import SwitchingSignal as SwitchingSignal
    from ._signal import reached_graphs as reached_graphs
    from ._signal import signal_of as signal_of
    from ._state_models import InitialState as InitialState
    from ._transformations import TransformationName as TransformationName
    from ._writing import design_with_initial_state as design_with_initial_state
    from ._writing import write_counterexample_design as write_counterexample_design

    rho0_ball = _rho0_ball
    CertificateMethod = _CertificateMethod
    SimulationMethod = _SimulationMethod

_LAZY = {
    "DEFAULT_CONSENSUS_TOLERANCE": ("._settings", "DEFAULT_CONSENSUS_TOLERANCE"),
    "tree_sums": ("._sampling", "tree_sums"),
    "AttemptRecord": ("._certificate", "AttemptRecord"),
    "CertificateRecord": ("._certificate", "CertificateRecord"),
    "Objective": ("._certificate", "Objective"),
    "OBJECTIVES": ("._certificate", "OBJECTIVES"),
    "Outcome": ("._certificate", "Outcome"),
    "read_data_file": ("._datafiles", "read_data_file"),
    "DESIGN_SUFFIXES": ("._formats", "DESIGN_SUFFIXES"),
    "parse_toml_text": ("._formats", "parse_toml_text"),
    "parse_yaml_text": ("._formats", "parse_yaml_text"),
    "read_design_file": ("._formats", "read_design_file"),
    "GAIN_NAMES": ("._gain_names", "GAIN_NAMES"),
    "REQUIRED_GAINS": ("._gain_names", "REQUIRED_GAINS"),
    "UNCONDITIONED_GAINS": ("._gain_names", "UNCONDITIONED_GAINS"),
    "first_occurrences": ("._graphs", "first_occurrences"),
    "union_keys": ("._graphs", "union_keys"),
    "state_from_rows": ("._initial", "state_from_rows"),
    "StateValues": ("._initial", "StateValues"),
    "parse_json_text": ("._jsonload", "parse_json_text"),
    "declared_name": ("._model", "declared_name"),
    "Design": ("._model", "Design"),
    "design_from_data": ("._model", "design_from_data"),
    "load_design": ("._model", "load_design"),
    "distinct_functions": ("._performance", "distinct_functions"),
    "edge_function_codes": ("._performance", "edge_function_codes"),
    "PerformanceFunction": ("._performance", "PerformanceFunction"),
    "rho0_ball": ("._performance", "_rho0_ball"),
    "rho_at_zero_exceeds": ("._performance", "rho_at_zero_exceeds"),
    "rho_zero_enclosure": ("._performance", "rho_zero_enclosure"),
    "Exponential": ("._performance_models", "Exponential"),
    "ExponentialPerformance": ("._performance_models", "ExponentialPerformance"),
    "ExpressionPerformance": ("._performance_models", "ExpressionPerformance"),
    "FAMILY_TAGS": ("._performance_models", "FAMILY_TAGS"),
    "PerformanceFamily": ("._performance_models", "PerformanceFamily"),
    "PerformanceSpec": ("._performance_models", "PerformanceSpec"),
    "sample_initial_states": ("._sampling", "sample_initial_states"),
    "SpanningForest": ("._sampling", "SpanningForest"),
    "Gains": ("._settings", "Gains"),
    "CertificateMethod": ("._certificate", "Method"),
    "SimulationMethod": ("._settings", "Method"),
    "reached_graphs": ("._signal", "reached_graphs"),
    "Segment": ("._signal", "Segment"),
    "signal_of": ("._signal", "signal_of"),
    "SwitchingSignal": ("._signal", "SwitchingSignal"),
    "InitialState": ("._state_models", "InitialState"),
    "design_with_initial_state": ("._writing", "design_with_initial_state"),
    "write_counterexample_design": ("._writing", "write_counterexample_design"),
    "BadNumber": (".._numbers", "BadNumber"),
    "format_exact": (".._numbers", "format_exact"),
    "parse_decimal": (".._numbers", "parse_decimal"),
    "parse_exact": (".._numbers", "parse_exact"),
    "TransformationName": ("._transformations", "TransformationName"),
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_getattr(__name__, _LAZY, globals())
