"""JSON Schemas generated from the pydantic models (``ppc-verify schema``)."""

from __future__ import annotations

from importlib import resources
from typing import Any

__all__ = ["SCHEMA_DIALECT", "SCHEMA_IDS", "schema_of", "shipped_schema_text"]

SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"

SCHEMA_IDS = {
    "design": "urn:ppc-verify:schema:design:1",
    "report": "urn:ppc-verify:schema:report:1",
    "certificate": "urn:ppc-verify:schema:certificate:1",
    "proof": "urn:ppc-verify:schema:proof:1",
}
"""Stable ``$id`` of each schema: it changes only with an incompatible schema version."""


def shipped_schema_text(which: str) -> str:
    """The schema file shipped in the package (``ppc_verify/schemas/WHICH.schema.json``); it is
    byte for byte what ``ppc-verify schema WHICH`` prints (the tests check it)."""
    if which not in SCHEMA_IDS:
        raise ValueError(f"unknown schema {which!r}")
    return (resources.files("ppc_verify") / "schemas" / f"{which}.schema.json").read_text(encoding="utf-8")


def schema_of(which: str) -> dict[str, Any]:
    """The JSON Schema of ``design`` (input), ``report`` (``check --format json`` output) or
    ``certificate`` (the block ``synthesize`` writes)."""
    if which == "design":
        from ..design import Design

        schema = Design.model_json_schema(by_alias=True, mode="validation")
        schema["title"] = "ppc-verify design file (schema_version 1)"
    elif which == "report":
        from .._check_report import CheckReport

        schema = CheckReport.model_json_schema(mode="serialization")
        schema["title"] = "ppc-verify check report"
    elif which == "certificate":
        from ..design import CertificateRecord

        schema = CertificateRecord.model_json_schema(mode="validation")
        schema["title"] = "ppc-verify certificate block"
    elif which == "proof":
        from ..proof import PROOF_SCHEMA

        schema = dict(PROOF_SCHEMA)
    else:
        raise ValueError(f"unknown schema {which!r}")
    return {"$schema": SCHEMA_DIALECT, "$id": SCHEMA_IDS[which], **schema}
