"""The suite's graphs made from checkpoints (``recognition.deploy.inference``) go to a cache of
its own, shared by every test and the processes they start, never to the user's."""

import os

import pytest


@pytest.fixture(scope="session", autouse=True)
def graph_cache(tmp_path_factory):
    previous = os.environ.get("SIMGESTURE_CACHE")
    os.environ["SIMGESTURE_CACHE"] = str(tmp_path_factory.mktemp("cache"))
    yield
    if previous is None:
        os.environ.pop("SIMGESTURE_CACHE", None)
    else:
        os.environ["SIMGESTURE_CACHE"] = previous
