# SPDX-License-Identifier: GPL-2.0-or-later
"""Tiled scatters on Dask distributed (no bpy): one scatter split into tiles and windows that
worker processes or machines solve, merged into one exact result.

    from capscatter_tiles import run_tiles
    result = run_tiles(vertices, triangles, [100000], tiles=(4, 4), scheduler=None, workers=2)

``python -m capscatter_tiles --help`` is the command line (writes the PLY of `capscatter sample`).
"""

from .runner import TiledResult, TilesCancelled, TilesError, run_tiles  # noqa: F401
