"""The design: pydantic models with exact numbers, loading (JSON, YAML, TOML, Python data), graph and
initial-state forms, and which performance function applies to which edge (docs/design-format.md)."""
