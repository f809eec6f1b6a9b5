"""Deprecated alias module: the typed :class:`~ejecta.mission.context.MissionContext` replaced
the former ``Providers`` service locator; these names stay importable for old scripts."""

from __future__ import annotations

from ejecta.mission.context import (
    MissionContext,
    Trajectory,
    get_context,
    launch_event_from_row,
)

#: Old name of :class:`MissionContext`.
Providers = MissionContext
#: Old name of :func:`get_context`.
get_providers = get_context

__all__ = [
    "MissionContext",
    "Providers",
    "Trajectory",
    "get_context",
    "get_providers",
    "launch_event_from_row",
]
