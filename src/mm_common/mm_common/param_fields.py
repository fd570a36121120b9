"""Dataclass fields for node parameters, ROS-free.

A parameter dataclass (``<package>/params.py``) declares each field with :func:`float_field` or
:func:`field`: the default, a description with the unit, and optionally a range and
``read_only``. :mod:`mm_common.ros.params` turns this metadata into ROS parameter descriptors;
the dataclasses themselves import no rclpy, so the cores, tests and benches use them directly.
"""
from __future__ import annotations

import dataclasses
from typing import Any


def float_field(default: float, description: str, lo: float | None = None,
                hi: float | None = None, read_only: bool = False):
    """A float field with a ROS descriptor (description with unit, optional range)."""
    md: dict = {'description': description, 'read_only': read_only}
    if lo is not None and hi is not None:
        md['range'] = (lo, hi)
    return dataclasses.field(default=float(default), metadata=md)


def field(default: Any, description: str, read_only: bool = False, **extra):
    """Any field with a ROS descriptor; tuples become ROS arrays."""
    md: dict = {'description': description, 'read_only': read_only, **extra}
    return dataclasses.field(default=default, metadata=md)
