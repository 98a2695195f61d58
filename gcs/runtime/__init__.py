"""The station runtime, built in one place: ``deckhand log``, ``bridge``, ``console`` and
``demo`` are front ends over it.

- ``core``: ``RuntimeConfig`` (links, station, recording, pilot; each consumer optional),
  ``build_runtime(config, engine)`` and ``Runtime`` (one start, ``run_until``, one ``aclose``
  that closes the pilot, MAVSDK, the station and the recording in that order).
- ``options``: the bridge's and the console's command line turned into a ``RuntimeConfig``
  (light to import).
- ``recording``: ``MissionRecording``, the session the runtime records (mission events too).
- ``headless``: ``run_headless``, a runtime going on without a front end.
- ``report``: ``mission_report``, the mission's own figures at its end (the console's summary,
  the start of the demo's report).

Nothing here imports the command line or Textual; this module imports nothing, so the
command line's ``--help`` stays light.
"""
