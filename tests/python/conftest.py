"""Shared fixtures of the Python tests."""

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
ROBOTS = ROOT / "crates" / "adjconf-core" / "data" / "robots"
SCENARIOS = ROOT / "crates" / "adjconf-core" / "data" / "scenarios"


def load_fixture(name):
    return json.loads((DATA / name).read_text())


@pytest.fixture(scope="session")
def robots_dir():
    return ROBOTS


@pytest.fixture(scope="session")
def scenarios_dir():
    return SCENARIOS
