# pre-commit hook: verify changed design files against Theorem 1 (Hou & Cheng 2024).
# Design files are matched by name: `*.ppc.json` (override `files:` in your config to change it).
- id: ppc-verify
  name: ppc-verify check
  description: Exact verification of consensus design files (Theorem 1 of Hou & Cheng 2024)
  entry: ppc-verify check
  language: python
  files: '\.ppc\.json$'
  types: [file]
  pass_filenames: true
  require_serial: true
