"""Optuna studies over the same runs, run logs and metrics as suites."""
