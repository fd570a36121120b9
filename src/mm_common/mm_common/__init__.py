"""Shared models (PUMA 560, frames, small math) and ROS helpers for the mm_control stack"""
