"""Fixtures for the grammar tests; the graphs themselves live in grammar_fixtures.py."""
from __future__ import annotations

import networkx as nx
import pytest
from grammar_fixtures import make_building


@pytest.fixture
def building() -> nx.DiGraph:
    return make_building()
