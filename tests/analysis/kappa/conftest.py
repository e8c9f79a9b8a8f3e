"""Fixtures shared by the κ tests."""

import pytest


@pytest.fixture(scope="module")
def syn():
    """Synthetic N = 45 000 binned data and a graded fitter on its bins."""
    from tests.analysis.kappa.test_kappa_graded_block import Synthetic

    return Synthetic()
