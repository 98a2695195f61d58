"""The router: other ground stations on the vehicle's traffic (``deckhand ... --out URL``).

- ``endpoint``: ``EndpointSpec`` and ``parse_endpoint(text, name)``, an endpoint URL with its
  options (``types=``, ``readonly=1``, ``control=1``, ``name=``); light to import.
- ``routing``: mavlink-router's rules, sans-IO (who has been seen where, who gets what).
- ``safety``: what an endpoint's message would do to the helicopter (move it, disarm it, change
  its mode) while the mission flies.
- ``router``: ``Router``, the station consumer that forwards both ways.

This module imports nothing, so the command line can read an endpoint cheaply.
"""
