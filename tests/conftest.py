"""Test-session settings.

Hypothesis runs derandomized by default, so the suite (and CI) is
reproducible run to run; explore new examples with
``pytest --hypothesis-profile=explore`` (random, more examples) and turn any
failure it finds into a regression test.
"""

from hypothesis import settings

settings.register_profile("default", derandomize=True, deadline=None)
settings.register_profile("explore", derandomize=False, max_examples=400, deadline=None)
settings.load_profile("default")


import pytest  # noqa: E402


@pytest.fixture(scope="session")
def reproduction():
    """``reproduce()`` computed once for the session (about 20 s): the
    reproduction report's tests and the golden test read the same one."""
    from lvhinf.studies.reproduction import reproduce

    return reproduce()
