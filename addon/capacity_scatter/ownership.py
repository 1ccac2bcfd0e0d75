# SPDX-License-Identifier: GPL-2.0-or-later
"""Which result belongs to which source.

A source (the surface object) and its result (the point object) point at each other:
``source.capacity_scatter.result`` and ``result.capacity_scatter.source``. Duplicating either
object (Shift+D) copies its pointer, so one pointer alone proves nothing: a result is a source's
only when both point at each other. A result object is marked (``is_result``) so that, once its
source is deleted or when it is a copy, it is nobody's result and never taken for a surface.

A scatter on several surfaces has one result per surface, each a child of its surface: the
owner's own (``result``), and one per other surface in ``source.capacity_scatter.parts``
(surface, result) pairs, each result pointing back at the owner. The same rule holds: a part's
result is the owner's only when it points back at it."""

from . import instancing


def is_result(obj):
    """True for a scatter result object (also one whose source was deleted, or a copy)."""
    st = getattr(obj, "capacity_scatter", None)
    if st is None:
        return False
    # Results saved before the mark existed still carry the instancing modifier.
    return st.is_result or st.source is not None or instancing.modifier_tree(obj) is not None


def owned_result(source):
    """The source's result object, or None when it has none (or holds a copied pointer)."""
    st = getattr(source, "capacity_scatter", None)
    res = st.result if st is not None else None
    if res is None or res.capacity_scatter.source != source:
        return None
    return res


def owned_parts(source):
    """(surface, result) of each of the source's other surfaces that has a result (surface
    None when that surface was deleted)."""
    st = getattr(source, "capacity_scatter", None)
    if st is None:
        return []
    return [(p.surface, p.result) for p in st.parts
            if p.result is not None and p.result.capacity_scatter.source == source]


def owned_results(source):
    """Every result of the source's scatter: its own first (when it has one), then its other
    surfaces'."""
    own = owned_result(source)
    return ([own] if own is not None else []) + [r for _, r in owned_parts(source)]


def surface_objects(owner, objects=(), collection=None):
    """The surfaces of owner's scatter: the owner first, then ``objects`` in their order, then
    the mesh objects of ``collection`` (and of its children) by name, each once; results are
    never surfaces (api.scatter_surfaces checks the named ones)."""
    out = [owner]
    for obj in objects:
        if obj not in out:
            out.append(obj)
    if collection is not None:
        for obj in sorted(collection.all_objects, key=lambda o: o.name):
            if obj.type == "MESH" and not is_result(obj) and obj not in out:
                out.append(obj)
    return out


def settings_surfaces(owner):
    """surface_objects as the owner's settings name them."""
    st = owner.capacity_scatter
    return surface_objects(owner, [s.object for s in st.surfaces if s.object is not None],
                           st.surface_collection)


def surface_object_of(obj):
    """The mesh object whose settings ``obj`` edits: obj itself when it is a mesh and not a
    result; for a result, its source when the source owns it; None otherwise."""
    if obj is None:
        return None
    if is_result(obj):
        src = obj.capacity_scatter.source
        return src if src is not None and obj in owned_results(src) else None
    return obj if obj.type == "MESH" else None


def surface_object(context):
    """surface_object_of the active object."""
    return surface_object_of(context.object)


def link(source, result):
    """Make ``result`` the source's own result."""
    source.capacity_scatter.result = result
    rs = result.capacity_scatter
    rs.source = source
    rs.is_result = True


def link_parts(source, pairs):
    """Make the results of (surface, result) ``pairs`` the source's other surfaces' results
    (replacing the previous list)."""
    st = source.capacity_scatter
    st.parts.clear()
    for surface, result in pairs:
        p = st.parts.add()
        p.surface = surface
        p.result = result
        rs = result.capacity_scatter
        rs.source = source
        rs.is_result = True
