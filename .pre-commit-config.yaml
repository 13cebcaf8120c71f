# The developers' hooks for this repository (`pre-commit install` once; see benchmarks/README.md).
# Not the user-facing hook: that one is .pre-commit-hooks.yaml (`ppc-verify check` on design files).
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: ruff check
        language: system
        types: [python]
      - id: startup-ratio
        name: start-up at most 0.5x import sympy (benchmarks/bench_startup.py --check)
        entry: python benchmarks/bench_startup.py --runs 3 --check
        language: system
        pass_filenames: false
        files: '^ppc_verify/.*\.py$'
