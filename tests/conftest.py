"""Shared fixtures: the paper's reference data."""

import pytest

from gridshell.design.design import paper_reference


@pytest.fixture(scope="session")
def paper():
    return paper_reference()
