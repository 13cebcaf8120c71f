# ppc-verify as a GitHub Action: verify design files against Theorem 1 of Hou & Cheng (2024).
# Documented in docs/ci.md ("The ppc-verify action"); tests/test_action.py runs these steps.
name: ppc-verify
description: >-
  Prove multi-agent consensus designs against Theorem 1 of Hou & Cheng (2024): annotations on
  the files of a pull request, JUnit XML, SARIF for code scanning and an HTML report.
author: ppc-verify developers
branding:
  icon: check-circle
  color: green

inputs:
  paths:
    description: >-
      Design files, directories or globs, separated by spaces or newlines (globs are expanded by
      ppc-verify, not the shell). Empty: the paths of [tool.ppc-verify] in pyproject.toml.
    default: ""
  args:
    description: Extra options for `ppc-verify check`, for example `--jobs 4 --budget 20`.
    default: ""
  allow-f1-warning:
    description: >-
      "true" to opt out of the fail-closed default: F1 (funnel compatibility) failing after t = 0,
      or undecided, is a warning and the design can pass (`check --allow-f1-warning`). Default: such
      a design fails unless a proof covers F1's window.
    default: "false"
  junit:
    description: Write JUnit XML to this file (empty to skip).
    default: ppc-verify-junit.xml
  sarif:
    description: Write SARIF 2.1.0 to this file (empty to skip).
    default: ppc-verify.sarif
  html:
    description: >-
      Write the HTML report of the same `check` run (same paths and args) to this file, ending in
      .html or .htm (empty to skip): verdicts, conditions with slacks and fixes, assumptions; no
      funnel plots, and the page says so (`ppc-verify report` draws them in a step of your own).
    default: ""
  upload-sarif:
    description: >-
      "true" to upload the SARIF file to GitHub code scanning (the job needs
      `permissions: security-events: write`).
    default: "false"
  upload-artifact:
    description: '"true" to attach the JUnit, SARIF and HTML files to the run as an artifact.'
    default: "false"
  artifact-name:
    description: Name of that artifact.
    default: ppc-verify-reports
  install:
    description: '"false" to use the ppc-verify already installed for `python`.'
    default: "true"
  package:
    description: >-
      What pip installs (a requirement such as `ppc-verify[yaml]==0.1.0` or a URL). Empty: this
      action's own checkout with the `yaml` extra (YAML designs are read), so the version is the
      one of `uses: ...@REF`.
    default: ""
  python:
    description: The Python interpreter (3.11 or later) to install into and run with.
    default: python3

outputs:
  exit-code:
    description: "The exit code of `ppc-verify check`: 0 every design passes, 1 one fails, 2 an input is invalid."
    value: ${{ steps.check.outputs.exit-code }}
  junit:
    description: The JUnit file written (empty if none).
    value: ${{ steps.check.outputs.junit }}
  sarif:
    description: The SARIF file written (empty if none).
    value: ${{ steps.check.outputs.sarif }}
  html:
    description: The HTML report written (empty if none).
    value: ${{ steps.check.outputs.html }}

runs:
  using: composite
  steps:
    - name: Install ppc-verify
      if: inputs.install == 'true'
      shell: bash
      env:
        PPC_PYTHON: ${{ inputs.python }}
        PPC_PACKAGE: ${{ inputs.package }}
        PPC_ACTION_PATH: ${{ github.action_path }}
      run: |
        spec="${PPC_PACKAGE:-$PPC_ACTION_PATH[yaml]}"
        "$PPC_PYTHON" -m pip install --disable-pip-version-check --quiet "$spec"

    - name: Check the designs
      id: check
      shell: bash
      env:
        PPC_PYTHON: ${{ inputs.python }}
        PPC_PATHS: ${{ inputs.paths }}
        PPC_ARGS: ${{ inputs.args }}
        PPC_JUNIT: ${{ inputs.junit }}
        PPC_SARIF: ${{ inputs.sarif }}
        PPC_HTML: ${{ inputs.html }}
        PPC_ALLOW_F1_WARNING: ${{ inputs.allow-f1-warning }}
      run: |
        read -r -d '' -a paths <<< "$PPC_PATHS" || true
        read -r -d '' -a extra <<< "$PPC_ARGS" || true
        if [ "$PPC_ALLOW_F1_WARNING" = "true" ]; then extra+=(--allow-f1-warning); fi
        writes=()
        if [ -n "$PPC_JUNIT" ]; then writes+=(--write "junit=$PPC_JUNIT"); fi
        if [ -n "$PPC_SARIF" ]; then writes+=(--write "sarif=$PPC_SARIF"); fi
        if [ -n "$PPC_HTML" ]; then writes+=(--write "html=$PPC_HTML"); fi
        set +e
        "$PPC_PYTHON" -m ppc_verify check --format github "${writes[@]}" "${extra[@]}" "${paths[@]}"
        code=$?
        set -e
        {
          echo "exit-code=$code"
          echo "junit=$([ -f "$PPC_JUNIT" ] && echo "$PPC_JUNIT")"
          echo "sarif=$([ -f "$PPC_SARIF" ] && echo "$PPC_SARIF")"
          echo "html=$([ -f "$PPC_HTML" ] && echo "$PPC_HTML")"
        } >> "$GITHUB_OUTPUT"

    - name: Upload SARIF to code scanning
      if: inputs.upload-sarif == 'true' && inputs.sarif != ''
      uses: github/codeql-action/upload-sarif@v3
      with:
        sarif_file: ${{ inputs.sarif }}
        category: ppc-verify

    - name: Attach the reports
      if: inputs.upload-artifact == 'true'
      uses: actions/upload-artifact@v4
      with:
        name: ${{ inputs.artifact-name }}
        if-no-files-found: ignore
        path: |
          ${{ inputs.junit }}
          ${{ inputs.sarif }}
          ${{ inputs.html }}

    - name: Gate on the verdict
      shell: bash
      env:
        PPC_EXIT: ${{ steps.check.outputs.exit-code }}
      run: exit "${PPC_EXIT:-2}"
