"""screening.blas: one BLAS thread inside the context, the previous count after."""

import numpy as np
import pytest
from threadpoolctl import threadpool_info

from screening.blas import one_blas_thread


def _numpy_blas_threads():
    np.ones((4, 4)) @ np.ones((4, 4))  # numpy's BLAS loaded and seen
    counts = [p["num_threads"] for p in threadpool_info()
              if p["user_api"] == "blas" and "numpy" in p["filepath"]]
    if not counts:
        pytest.skip("numpy's BLAS is not visible to threadpoolctl")
    return counts[0]


def test_one_thread_inside_and_restored_after():
    before = _numpy_blas_threads()
    if before == 1:
        pytest.skip("BLAS already runs one thread: nothing to observe")
    with one_blas_thread():
        assert _numpy_blas_threads() == 1
    assert _numpy_blas_threads() == before


def test_nested_contexts_and_exceptions_restore():
    before = _numpy_blas_threads()
    with pytest.raises(RuntimeError):
        with one_blas_thread():
            with one_blas_thread():
                pass
            assert _numpy_blas_threads() == 1
            raise RuntimeError
    assert _numpy_blas_threads() == before
