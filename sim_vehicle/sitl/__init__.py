"""ArduPilot's own heli SITL beside deckhand: starting it, listening to it, and its truth.

``launch`` starts ``arducopter-heli`` from ``../shared/sitl`` (or ``$DECKHAND_SITL_DIR``) on a
free instance; ``watch`` records a MAVLink vehicle's second port (SERIAL1 of the SITL, or a
``deckhand sim heli`` link) in a thread; ``truth`` puts what was heard beside the platform
simulator's replayed truth: the hook against the true point, and each DO_GRIPPER against the
cargo rules.
"""
