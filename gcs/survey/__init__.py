"""Surveys: the guided workflow, one upload's state, and the service that saves and uploads them."""
