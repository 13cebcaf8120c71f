"""JSON Schemas generated from the pydantic models (``ppc-verify schema``)."""

from __future__ import annotations

from typing import Any

SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"


def schema_of(which: str) -> dict[str, Any]:
    """The JSON Schema of ``design`` (input), ``report`` (``check --format json`` output) or
    ``certificate`` (the block ``synthesize`` writes)."""
    if which == "design":
        from ._design import Design

        schema = Design.model_json_schema(by_alias=True, mode="validation")
        schema["title"] = "ppc-verify design file (schema_version 1)"
    elif which == "report":
        from ._report import CheckReport

        schema = CheckReport.model_json_schema(mode="serialization")
        schema["title"] = "ppc-verify check report"
    elif which == "certificate":
        from ._certificate import CertificateRecord

        schema = CertificateRecord.model_json_schema(mode="validation")
        schema["title"] = "ppc-verify certificate block"
    else:
        raise ValueError(f"unknown schema {which!r}")
    return {"$schema": SCHEMA_DIALECT, **schema}
