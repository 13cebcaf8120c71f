"""JSON paths of design problems (docs/design-format.md): user-chosen keys stay in the path as
written, whatever they are called, and problems travel as objects, never as parsed messages.

White-box test: it checks the private table `design._validation_errors._USER_KEYED` against the model.
"""

from __future__ import annotations

import copy
import json
import typing
from pathlib import Path
from typing import Any

import pytest
from pydantic import BaseModel

import ppc_verify as pv
from ppc_verify import InputError
from ppc_verify.design import Design, design_from_data
from ppc_verify.design._validation_errors import _USER_KEYED

from .conftest import EXAMPLE

BASE: dict[str, Any] = json.loads(EXAMPLE.read_text())


def problems_of(data: dict[str, Any]) -> list[tuple[str, str]]:
    with pytest.raises(InputError) as info:
        design_from_data(data)
    return [(p.path, p.message) for p in info.value.problems]


def with_graph(name: str, value: Any) -> dict[str, Any]:
    data = copy.deepcopy(BASE)
    data["graphs"][name] = value
    return data


# names that look like a message separator, a union member or a pydantic validator
ODD_NAMES = ["G: x", "str", "list", "edges", "ring", "file", "int", "expression", "given"]


@pytest.mark.parametrize("name", ODD_NAMES)
def test_cross_field_problem_names_the_graph(name: str) -> None:
    # a self-loop is found by the cross-field checks (a Problem built with the path)
    assert problems_of(with_graph(name, [[1, 2], [3, 3]])) == [
        (f"graphs.{name}[1]", "self-loop [3, 3] is not allowed")
    ]


@pytest.mark.parametrize("name", ODD_NAMES)
def test_schema_problem_names_the_graph(name: str) -> None:
    # a node that is no integer is found by pydantic (a location turned into a path)
    assert problems_of(with_graph(name, [[1, "a"]])) == [(f"graphs.{name}[0][1]", "Input should be a valid integer")]


@pytest.mark.parametrize("name", ODD_NAMES)
def test_generator_problem_names_the_graph(name: str) -> None:
    expected = [(f"graphs.{name}", "Input should be greater than or equal to 3")]
    assert problems_of(with_graph(name, {"ring": 2})) == expected


def test_name_with_separator_and_newline_in_the_report(tmp_path: Path) -> None:
    """The report of the public ``check_file`` carries the real path of a graph called ``G: x``."""
    data = with_graph("G: x", [[1, 9]])
    data["graphs"]["a\nb"] = [[2, 2]]
    path = tmp_path / "design.json"
    path.write_text(json.dumps(data))
    report = pv.check_file(path, simulate=False)
    assert report.verdict == "error"
    assert [(e.path, e.message) for e in report.errors] == [
        ("graphs.G: x[0]", "node 9 is outside 1..5"),
        ('graphs["a\\nb"][0]', "self-loop [2, 2] is not allowed"),
    ]


def test_validator_message_is_the_validators_own() -> None:
    data = copy.deepcopy(BASE)
    data["simulation"] = {"rtol": 2}
    assert problems_of(data) == [("simulation", "simulation.rtol must be < 1")]


def test_user_keyed_locations_are_the_dict_fields_of_the_model() -> None:
    """``_USER_KEYED`` lists every dict field of the design model (a new one must be added)."""
    found: set[tuple[str, ...]] = set()

    def walk(model: type[BaseModel], prefix: tuple[str, ...]) -> None:
        for name, field in model.model_fields.items():
            key = (*prefix, field.alias or name)
            annotation = field.annotation
            if typing.get_origin(annotation) is dict:
                found.add(key)
            elif isinstance(annotation, type) and issubclass(annotation, BaseModel):
                walk(annotation, key)

    walk(Design, ())
    assert found == set(_USER_KEYED)
