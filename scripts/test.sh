#!/usr/bin/env bash
# Every test of adjconf: Rust (unit, integration, property, doc) then Python.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace --exclude adjconf-py
python3 -m pip install --quiet ".[test]"
# Run from the tests folder so the installed package, not the source tree, is imported.
(cd tests/python && python3 -m pytest -q)
