# What a user does, on a fresh machine: the README's set-up commands, nothing else.
# `make demo` creates .venv (pinned environment.txt + the package), fits the shipped data,
# simulates the seat and builds the report (every notebook executed); `make test` then runs
# the suite, including the check that the built index links every figure. The report is
# uploaded whatever happened, so a failing notebook's page can be read.
# tests/test_workflow.py keeps the run: steps equal to the README's block.
name: report

on:
  push:
  pull_request:
  workflow_dispatch:

jobs:
  report:
    runs-on: ubuntu-latest
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@v4

      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"

      - name: Fit, simulate and build the report
        run: make demo

      - name: Run the test suite
        run: make test
        env:
          PAMIDENT_REQUIRE_REPORT: "1"

      - name: Upload the report
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: pamident-report
          path: reports/
          if-no-files-found: error
