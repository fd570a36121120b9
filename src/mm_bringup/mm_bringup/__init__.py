"""Scenario runner, MCAP recorder, composition and evaluation for the mm_control stack"""
