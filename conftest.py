"""Run every test and doctest from the repository root, so documented paths like
``examples/paper_n4.toml`` resolve as they do for a user in a checkout."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent


@pytest.fixture(autouse=True)
def _at_repository_root(monkeypatch):
    monkeypatch.chdir(ROOT)
