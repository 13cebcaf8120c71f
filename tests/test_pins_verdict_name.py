"""Pin of the file name ``check`` hands on to its report (``pv.check(design, *, …, file=None, …)``,
docs/api.md; the parameter's docstring: "The file name the report names"), through the verdict's face."""

from __future__ import annotations

from ppc_verify.design import design_from_data
from ppc_verify.verdict import check
from tests.test_pins_verdict import _data  # the two-agent compatible design


def test_the_report_names_the_file_given() -> None:
    design = design_from_data(_data())
    assert check(design, simulate=False, file="designs/x.json").file == "designs/x.json"
    assert check(design, simulate=False).file is None
