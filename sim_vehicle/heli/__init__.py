"""The simulated helicopter: flight dynamics, a cascaded PID autopilot and a MAVLink vehicle."""
