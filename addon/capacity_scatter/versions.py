# SPDX-License-Identifier: GPL-2.0-or-later
"""Which Blender versions the add-on runs on, and the API differences between them.

Each switch below is taken by a Blender that the tests run (README, "Install"): 3.4 takes the
3.x side of every switch, 4.2 and newer the other. Blender 4.0 and 4.1 sit between the two (the
node-group interface of 4.x, but neither 3.x's Euler rotation nodes as 3.x has them nor 4.2's
Align Rotation to Vector), so the add-on refuses them rather than run a path nobody tested.
"""

import bpy

OLDEST = (3, 4, 0)
REFUSED = ((4, 0, 0), (4, 2, 0))   # [first, end) of the refused range


def unsupported_reason(version=None):
    """Why this Blender cannot run the add-on, or "" when it can."""
    v = tuple(bpy.app.version if version is None else version)
    if v < OLDEST or REFUSED[0] <= v < REFUSED[1]:
        return ("Capacity Scatter runs on Blender 3.4 to 3.6 and 4.2 or newer, not on "
                "Blender %d.%d.%d" % v[:3])
    return ""


def has_node_interface():
    """Node groups declare their sockets through ``NodeTree.interface`` (4.0+), not
    ``NodeTree.inputs`` / ``outputs`` (3.x)."""
    return bpy.app.version >= (4, 0, 0)


def has_rotation_sockets():
    """Rotations are their own socket type with Align Rotation to Vector, Axis Angle to Rotation
    and Rotate Rotation (4.2+), not Euler vectors with Align Euler to Vector and Rotate Euler."""
    return bpy.app.version >= (4, 2, 0)


def has_cli_commands():
    """Add-ons can register ``blender -c NAME`` commands (4.2+)."""
    return bpy.app.version >= (4, 2, 0)
