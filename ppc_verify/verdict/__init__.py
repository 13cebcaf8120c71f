"""The verdict on design files: one design's analyses assembled into a `CheckReport`, many files
checked in input order and in parallel (docs/report-format.md)."""
