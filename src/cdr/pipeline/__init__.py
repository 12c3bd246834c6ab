"""Running the pipelines' stages in parallel: DVC says what is stale and records what ran, Ray
runs each stage's own command where there is room for it, a DVC remote carries the results.

- :mod:`cdr.pipeline.stages`: the driver's view of DVC (the plan, a stage's status, the hash of
  its deps at dispatch, recording a finished stage, pushing and pulling its outputs).
- :mod:`cdr.pipeline.resources`: what a stage reserves (CPUs from its params, measured memory).
- :mod:`cdr.pipeline.worker`: the Ray task that runs one stage's command on a node.
- :mod:`cdr.pipeline.runner`: ``cdr repro``: the scheduling loop, progress and the final table.
- :mod:`cdr.pipeline.schedule`: the list schedule behind the estimate and ``cdr bench schedule``.

None of it is a stage's code: it decides where and when a stage's command runs, never what it
computes, so no stage depends on it (an edit here stales nothing).
"""
