"""Everything that turns results into something read: the check report's model and its reporters
(text, JSON, JUnit, GitHub, SARIF, HTML), plots, MATLAB files and JSON Schemas (docs/report-format.md)."""
