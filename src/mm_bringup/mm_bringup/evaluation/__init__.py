"""Scenario evaluation: checks and plots per scenario family, read back from a run's MCAP."""
