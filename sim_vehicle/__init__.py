"""Simulated platform and helicopter, on a clock that can run faster than real time."""
