"""``deckhand demo``: the production station runtime with its links led to the simulators.

- ``system``: ``DemoSystem``, the simulated platform and helicopter on loopback ports around
  the runtime ``gcs.runtime.core.build_runtime`` builds, and the faults tests inject.
- ``run``: ``run_demo``, one run until the mission ends, and its JSON report.
- ``tracking``: the truth tracker (the hook's true distance from its point) for the report.
- ``console``: the console over a running demo (Textual imported only when it runs).
"""
