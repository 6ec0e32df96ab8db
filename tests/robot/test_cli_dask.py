"""Dask under the command line: quiet unless ``-v``, and a clear message without the extra."""

from __future__ import annotations

import logging
import sys

import pytest


def test_make_executor_without_dask_says_how_to_install_it(monkeypatch):
    from planner import make_executor

    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ImportError, match=r'pip install -e "\.\[dask\]"'):
        make_executor(1, "local")


@pytest.mark.parametrize(("root", "expected"), [(logging.WARNING, logging.WARNING),
                                                (logging.INFO, logging.INFO)])
def test_dask_logs_follow_the_root_level(monkeypatch, root, expected):
    """A Dask cluster starts without its INFO lines unless the application asked for INFO
    (``-v``).  The cluster is replaced by a stand-in: only the logging set-up is checked."""
    distributed = pytest.importorskip("distributed")
    from planner import make_executor

    class Stub:
        def __init__(self, *args, **kwargs):
            pass

        def close(self):
            pass

        def get_executor(self, **kwargs):
            return self

    monkeypatch.setattr(distributed, "LocalCluster", Stub)
    monkeypatch.setattr(distributed, "Client", Stub)
    monkeypatch.setattr(logging.getLogger(), "level", root)
    logger = logging.getLogger("distributed")
    monkeypatch.setattr(logger, "level", logging.INFO)  # as distributed's import sets it
    make_executor(1, "local")
    assert logger.getEffectiveLevel() == expected
