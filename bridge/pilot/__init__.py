"""The pilot: the cargo mission flown on a running station.

``pilot`` (the Pilot and its config), ``supervisor`` (what raises inside it becomes a safe
state), ``mavlink_side`` (commands onto the station's vehicle link), ``backend_driver`` (or
through a library backend such as MAVSDK), ``snapshot`` (what the console draws), ``options``
(the command line's backend, signing and identity options). Import from the modules: this
package imports nothing, so the command line's option parsing does not load pymavlink.
"""
