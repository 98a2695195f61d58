"""The station runtime: links in, each decoded once, typed stamped events out to consumers.

``station`` (the Station), ``events`` (what it publishes), ``subscription`` (bounded queues),
``link_spec`` (a link's name, URL, role), ``mavlink_parser`` (the vehicle link's parser),
``vehicle_state`` and ``vehicle_checks`` (the one vehicle it follows, and the values it takes).
Import from the modules: this package imports nothing, so a command line that only needs a
``LinkSpec`` does not load pymavlink.
"""
