"""Studies: orchestration of many designs and flights, returning typed
results whose verdicts are fields (the reproduction of the paper, the
five-controller comparison). Rendering is :mod:`lvhinf.report`'s job."""
