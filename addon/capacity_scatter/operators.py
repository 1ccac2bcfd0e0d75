# SPDX-License-Identifier: GPL-2.0-or-later
"""Operators: Scatter / Re-scatter (modal, worker thread), Clear, Make Real, group list edits,
Export Surface / Import Samples (sampling elsewhere: exchange.py)."""

import threading

import bpy
from bpy.props import BoolProperty, EnumProperty, StringProperty
from bpy_extras.io_utils import ExportHelper, ImportHelper

from . import api, exchange, features, instancing, mask_settings, result_info
from .ownership import is_result, owned_results, surface_object
from .properties import group_specs, rebuild_node_tree, viewport_settings


def _specs_from_settings(st):
    """The panel's groups as GroupSpecs, their instances checked."""
    specs = group_specs(st)
    for k, spec in enumerate(specs if len(st.groups) else ()):
        spec.instance = api.resolve_instance(spec.instance, "group %d ('%s')" % (k, spec.name))
    return specs


def job_from_settings(context, obj, warm):
    """Validate the object's settings and read its surface (raises api.ScatterError)."""
    st = obj.capacity_scatter
    specs = _specs_from_settings(st)
    per_group = st.count_mode != "TOTAL" and len(st.groups) > 0
    return api.prepare(
        obj, depsgraph=context.evaluated_depsgraph_get(),
        counts_total=None if per_group else st.count, specs=specs,
        settings=api.SamplerSettings(seed=st.seed, tolerance=st.tolerance,
                                     max_rounds=None if st.max_rounds_auto else st.max_rounds,
                                     randomness=st.randomness),
        density=mask_settings.density_from_settings(st),
        features=features.spec_from_settings(st),
        display=st.display, viewport=viewport_settings(st), warm=warm,
        surfaces=[s.object for s in st.surfaces if s.object is not None],
        surface_collection=st.surface_collection)


def finish_job(job):
    obj = job.apply()
    api.link_results(job)
    result_info.mark_current(job.source)
    return obj


_PASS_EVENTS = {"MIDDLEMOUSE", "WHEELUPMOUSE", "WHEELDOWNMOUSE", "WHEELINMOUSE",
                "WHEELOUTMOUSE", "MOUSEMOVE", "INBETWEEN_MOUSEMOVE", "TRACKPADPAN",
                "TRACKPADZOOM", "MOUSEROTATE", "NDOF_MOTION"}


class CAPSCATTER_OT_scatter(bpy.types.Operator):
    """Place capacity-constrained blue-noise samples on the mesh and instance the groups"""
    bl_idname = "capacity_scatter.scatter"
    bl_label = "Scatter"
    # No REGISTER: the redo panel would re-run the sampler synchronously on every tweak,
    # freezing the UI for seconds; the panel's Scatter / Re-scatter run it in the worker.
    bl_options = {"UNDO"}

    warm: BoolProperty(name="Re-scatter", description="Warm start from the current result",
                       default=False, options={"SKIP_SAVE"})

    _job = None
    _thread = None
    _timer = None

    @classmethod
    def poll(cls, context):
        return surface_object(context) is not None

    @classmethod
    def description(cls, context, props):
        if props.warm:
            return "Optimize again, starting from the current result's samples"
        return cls.__doc__

    def execute(self, context):
        obj = surface_object(context)
        try:
            job = job_from_settings(context, obj, self.warm)
            job.claim()
            try:
                job.run()
                result = finish_job(job)
            finally:
                job.release()
        except api.ScatterError as ex:
            self.report({"ERROR"}, str(ex))
            return {"CANCELLED"}
        self.report({"INFO"}, "Scattered %d samples on %s" % (len(result.data.vertices),
                                                               obj.name))
        return {"FINISHED"}

    def invoke(self, context, event):
        obj = surface_object(context)
        try:
            self._job = job_from_settings(context, obj, self.warm)
            self._job.claim()
        except api.ScatterError as ex:
            self.report({"ERROR"}, str(ex))
            return {"CANCELLED"}
        self._thread = threading.Thread(target=self._job.run, name="capacity_scatter",
                                        daemon=True)
        self._thread.start()
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.progress_begin(0, 100)
        wm.modal_handler_add(self)
        self._status(context)
        return {"RUNNING_MODAL"}

    def _status(self, context):
        job = self._job
        text = "Capacity Scatter: %s %d%%   (Esc: cancel)" % (job.phase or "starting",
                                                                int(100 * job.fraction))
        if job.cancel_requested:
            text = "Capacity Scatter: cancelling..."
        if context.workspace is not None:
            context.workspace.status_text_set(text)
        context.window_manager.progress_update(int(100 * job.fraction))

    def _cleanup(self, context):
        if self._job is not None:
            self._job.release()
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        if context.workspace is not None:
            context.workspace.status_text_set(None)

    def modal(self, context, event):
        job = self._job
        if event.type == "ESC" and event.value == "PRESS":
            job.cancel_requested = True
        if event.type == "TIMER" or job.done:
            try:
                job.check_source()
            except api.ScatterError:
                job.cancel_requested = True  # its surface is gone: stop sampling it
            if job.done:
                self._thread.join()
                self._cleanup(context)
                if job.cancelled:
                    try:
                        job.check_source()
                    except api.ScatterError as ex:
                        self.report({"ERROR"}, str(ex))
                        return {"CANCELLED"}
                    self.report({"WARNING"}, "Scatter cancelled; nothing was changed")
                    return {"CANCELLED"}
                try:
                    result = finish_job(job)
                except api.ScatterError as ex:
                    self.report({"ERROR"}, str(ex))
                    return {"CANCELLED"}
                self.report({"INFO"}, "Scattered %d samples on %s"
                            % (len(result.data.vertices), job.source_name))
                return {"FINISHED"}
            self._status(context)
            return {"RUNNING_MODAL"}
        if event.type in _PASS_EVENTS:
            return {"PASS_THROUGH"}
        return {"RUNNING_MODAL"}

    def cancel(self, context):
        # Blender is closing the window or file: stop the worker and drop its result.
        if self._job is not None:
            self._job.cancel_requested = True
        if self._thread is not None:
            self._thread.join()
        self._cleanup(context)


def _results_of(context):
    obj = surface_object(context)
    if obj is None:
        return None, []
    return obj, owned_results(obj)


def _forget_results(obj):
    st = obj.capacity_scatter
    st.result = None
    st.parts.clear()


class _NeedsResult:
    """Operators that act on an existing scatter result."""

    @classmethod
    def poll(cls, context):
        obj, results = _results_of(context)
        return bool(results)


class CAPSCATTER_OT_clear(_NeedsResult, bpy.types.Operator):
    """Delete the scatter's results (the point objects of all its surfaces and their node
    trees)"""
    bl_idname = "capacity_scatter.clear"
    bl_label = "Clear"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        obj, results = _results_of(context)
        for res in results:
            api.remove_result(res)
        _forget_results(obj)
        return {"FINISHED"}


class CAPSCATTER_OT_make_real(_NeedsResult, bpy.types.Operator):
    """Convert the instances into real objects (linked duplicates) and delete the point
    object. Slow and heavy for many instances"""
    bl_idname = "capacity_scatter.make_real"
    bl_label = "Make Real"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        obj, results = _results_of(context)
        rebuild_node_tree(obj, context.scene, unfiltered=True)   # every instance, in full
        depsgraph = context.evaluated_depsgraph_get()
        depsgraph.update()
        made, names = 0, []
        for res in results:
            coll = bpy.data.collections.new("%s_real" % res.name)
            parent = (res.users_collection[0] if res.users_collection
                      else context.scene.collection)
            parent.children.link(coll)
            made += len(instancing.make_real(res, depsgraph, coll))
            names.append(coll.name)
        for res in results:
            api.remove_result(res)
        _forget_results(obj)
        self.report({"INFO"}, "Made %d objects real in collection%s %s"
                    % (made, "s" if len(names) > 1 else "", ", ".join(names)))
        return {"FINISHED"}


class CAPSCATTER_OT_export_surface(bpy.types.Operator, ExportHelper):
    """Write the evaluated surface (the object's frame) for capscatter sample or the tiled
    runner: ASCII OFF, or PLY with the panel's density"""
    bl_idname = "capacity_scatter.export_surface"
    bl_label = "Export Surface"
    filename_ext = ".off"
    filter_glob: StringProperty(default="*.off", options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        return surface_object(context) is not None

    def execute(self, context):
        obj = surface_object(context)
        try:
            info = exchange.export_density_spec(
                obj, self.filepath, mask_settings.density_from_settings(obj.capacity_scatter),
                depsgraph=context.evaluated_depsgraph_get())
        except api.ScatterError as ex:
            self.report({"ERROR"}, str(ex))
            return {"CANCELLED"}
        self.report({"INFO"}, "Wrote %d triangles of %s to %s"
                    % (info["triangles"], obj.name, info["path"]))
        return {"FINISHED"}


class CAPSCATTER_OT_import_samples(bpy.types.Operator, ImportHelper):
    """Make the samples of a capscatter sample / tiled runner PLY of this surface (with the
    panel's density) the result, instancing the panel's groups (group k of the file is the
    k-th group)"""
    bl_idname = "capacity_scatter.import_samples"
    bl_label = "Import Samples"
    bl_options = {"UNDO"}
    filename_ext = ".ply"
    filter_glob: StringProperty(default="*.ply", options={"HIDDEN"})

    @classmethod
    def poll(cls, context):
        return surface_object(context) is not None

    def execute(self, context):
        obj = surface_object(context)
        st = obj.capacity_scatter
        try:
            specs = _specs_from_settings(st)
            for spec in specs:        # the file gives the counts
                spec.count = None
                spec.coverage = None
            result = exchange.import_specs(
                obj, self.filepath, specs, density=mask_settings.density_from_settings(st),
                display=st.display, seed=st.seed, depsgraph=context.evaluated_depsgraph_get())
        except api.ScatterError as ex:
            self.report({"ERROR"}, str(ex))
            return {"CANCELLED"}
        self.report({"INFO"}, "Imported %d samples on %s" % (len(result.data.vertices),
                                                             obj.name))
        return {"FINISHED"}


class CAPSCATTER_OT_group_add(bpy.types.Operator):
    """Add a capacity group"""
    bl_idname = "capacity_scatter.group_add"
    bl_label = "Add Group"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return surface_object(context) is not None

    def execute(self, context):
        st = surface_object(context).capacity_scatter
        g = st.groups.add()
        g.name = "Group %d" % len(st.groups)
        sel = [o for o in context.selected_objects
               if o != surface_object(context) and o.type not in {"CAMERA", "LIGHT"}]
        if sel:
            g.instance_object = sel[0]
            g.name = sel[0].name
        st.active_group_index = len(st.groups) - 1
        return {"FINISHED"}


class _RemoveActive:
    """Remove the active item of the settings' list ``items`` (its index in ``index``)."""
    bl_options = {"REGISTER", "UNDO"}
    items = index = ""

    @classmethod
    def poll(cls, context):
        obj = surface_object(context)
        return obj is not None and len(getattr(obj.capacity_scatter, cls.items)) > 0

    def execute(self, context):
        st = surface_object(context).capacity_scatter
        items = getattr(st, self.items)
        items.remove(getattr(st, self.index))
        setattr(st, self.index, max(0, min(getattr(st, self.index), len(items) - 1)))
        return {"FINISHED"}


class CAPSCATTER_OT_group_remove(_RemoveActive, bpy.types.Operator):
    """Remove the active capacity group"""
    bl_idname = "capacity_scatter.group_remove"
    bl_label = "Remove Group"
    items, index = "groups", "active_group_index"


class CAPSCATTER_OT_group_move(bpy.types.Operator):
    """Move the active capacity group up or down"""
    bl_idname = "capacity_scatter.group_move"
    bl_label = "Move Group"
    bl_options = {"REGISTER", "UNDO"}

    direction: EnumProperty(items=[("UP", "Up", ""), ("DOWN", "Down", "")])

    @classmethod
    def poll(cls, context):
        obj = surface_object(context)
        return obj is not None and len(obj.capacity_scatter.groups) > 1

    def execute(self, context):
        st = surface_object(context).capacity_scatter
        i = st.active_group_index
        j = i - 1 if self.direction == "UP" else i + 1
        if 0 <= j < len(st.groups):
            st.groups.move(i, j)
            st.active_group_index = j
        return {"FINISHED"}


class CAPSCATTER_OT_surface_add(bpy.types.Operator):
    """Scatter also on the selected mesh objects, as one surface with this one"""
    bl_idname = "capacity_scatter.surface_add"
    bl_label = "Add Selected Surfaces"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return surface_object(context) is not None

    def execute(self, context):
        owner = surface_object(context)
        st = owner.capacity_scatter
        have = {s.object for s in st.surfaces}
        added = 0
        for o in sorted(context.selected_objects, key=lambda o: o.name):
            if o != owner and o.type == "MESH" and o not in have and not is_result(o):
                st.surfaces.add().object = o
                added += 1
        if not added:
            self.report({"WARNING"}, "Select other mesh objects to add them as surfaces")
            return {"CANCELLED"}
        st.active_surface_index = len(st.surfaces) - 1
        return {"FINISHED"}


class CAPSCATTER_OT_surface_remove(_RemoveActive, bpy.types.Operator):
    """Stop scattering on the active surface of the list (its result goes at the next
    Scatter)"""
    bl_idname = "capacity_scatter.surface_remove"
    bl_label = "Remove Surface"
    items, index = "surfaces", "active_surface_index"


classes = (CAPSCATTER_OT_scatter, CAPSCATTER_OT_clear, CAPSCATTER_OT_make_real,
           CAPSCATTER_OT_group_add, CAPSCATTER_OT_group_remove, CAPSCATTER_OT_group_move,
           CAPSCATTER_OT_surface_add, CAPSCATTER_OT_surface_remove,
           CAPSCATTER_OT_export_surface, CAPSCATTER_OT_import_samples)

register, unregister = bpy.utils.register_classes_factory(classes)
