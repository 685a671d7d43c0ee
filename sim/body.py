"""The body that is driven, and the world the plan for it is made in (issue 15).

A world's robot may be a point (Moving AI agents; a YAML robot of radius 0): it cannot be driven. Such a
robot is driven as ``DEFAULT_BODY``, the reference robot of ``sim.robot`` (a disc of radius 0.25 m
with a 0.05 m planning clearance, 0.15 m tall). Moving AI worlds are one unit per cell and are driven
with that unit read as one metre: the body is half a cell across and the controller's limits
(``controller.Limits``, 0.5 m/s) are 0.5 cells/s.

A plan made for a point agent hugs the walls (any-angle paths touch obstacle corners exactly), so
driving it with a disc would touch them. ``driven_world`` therefore gives the world the body before
planning: its C-space is inflated by the body's radius + clearance; an occupancy grid whose cells are
too coarse to leave a free cell in a one-cell corridor for that inflation is refined first (each cell
split into k x k, exactly the same occupancy), e.g. Moving AI maps are planned at 0.2 m.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from mnhs_ompl.worlds.model import Robot, World

#: the body a point robot is driven as (the reference robot)
DEFAULT_BODY = Robot(radius=0.25, clearance=0.05, height=0.15)
#: a refined occupancy grid has at most this many cells a side per original cell
MAX_REFINE = 8


def body_radius(world: World) -> float:
    """Radius of the disc that is driven for ``world``'s robot (its bounding disc, or DEFAULT_BODY's)."""
    r = world.robot.bounding_radius
    return r if r > 0 else DEFAULT_BODY.radius


def needs_default_body(world: World) -> bool:
    return not world.robot.bounding_radius > 0


def driven_world(world: World) -> tuple[World, str]:
    """(the world to plan and drive in, a note saying what changed or "")."""
    if not needs_default_body(world):
        return world, ""
    body = dataclasses.replace(DEFAULT_BODY, height=world.robot.height or DEFAULT_BODY.height)
    w = dataclasses.replace(world, robot=body)
    note = (f"the robot is a point; driving the default body, a disc of radius {body.radius:g} m with "
            f"clearance {body.clearance:g} m, and planning for it")
    res = world.resolution
    infl = body.inflation
    if world.grid_blocked is not None and res > 2 * infl:
        # a one-cell corridor leaves a free band res - 2 infl wide; a refined cell fits in it when its
        # size is at most half the band
        k = min(MAX_REFINE, math.ceil(2 * res / (res - 2 * infl)))
        fine = np.repeat(np.repeat(world.grid_blocked, k, axis=0), k, axis=1)
        w = dataclasses.replace(w, resolution=res / k, grid_blocked=fine)
        note += f" at resolution {res / k:g} m ({k} x {k} per map cell)"
    return w, note
