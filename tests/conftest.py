"""Shared fixtures: the paper's systems, built once per session."""

import pytest

import jaxgear as jg


@pytest.fixture(scope="session")
def train_a200():
    return jg.paper_train("A", 200.0)


@pytest.fixture(scope="session")
def train_a70():
    return jg.paper_train("A", 70.0)
