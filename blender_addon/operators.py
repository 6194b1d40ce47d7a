"""Operators: import a cache, reload it, check its files, bake with the flip binary."""

import os
import time

import bpy
from bpy_extras.io_utils import ImportHelper

from . import cache, compat, engine, jobui, mesh, nodes, objects, properties, whitewater
from .io import manifest as mf
from .preferences import get_flip_binary


def _load_mode_items(self, context):
    items = [properties.LOAD_ITEMS[0]]
    if compat.has_import_ply_node():
        items.append(properties.LOAD_ITEMS[1])
    return items


class IMPORT_SCENE_OT_flip_cache(bpy.types.Operator, ImportHelper):
    """Import a flip fluid cache (cache.json) as an object that follows the timeline"""

    bl_idname = "import_scene.flip_cache"
    bl_label = "Import FLIP cache"
    bl_options = {"REGISTER", "UNDO", "PRESET"}

    filename_ext = ".json"
    filter_glob: bpy.props.StringProperty(default="*.json", options={"HIDDEN"})

    display_mode: bpy.props.EnumProperty(name="Display", items=properties.DISPLAY_ITEMS,
                                         default="POINTS")
    load_mode: bpy.props.EnumProperty(name="Loading", items=_load_mode_items)
    frame_offset: bpy.props.IntProperty(name="Frame offset", default=0,
                                        description="Scene frame 1 + offset shows cache frame 1")
    speed: bpy.props.FloatProperty(name="Speed", default=1.0, min=0.01, soft_max=4.0)
    hold_start: bpy.props.BoolProperty(name="Hold first frame", default=True)
    hold_end: bpy.props.BoolProperty(name="Hold last frame", default=True)
    use_preview: bpy.props.BoolProperty(name="Preview (every k-th particle)", default=False)
    preview_step: bpy.props.IntProperty(name="Every k-th", default=10, min=1)
    show_whitewater: bpy.props.BoolProperty(
        name="Whitewater", default=True,
        description="When the cache has whitewater: three child objects show its spray, "
                    "foam and bubbles")
    set_scene_range: bpy.props.BoolProperty(
        name="Set scene frame range and fps", default=False,
        description="Match the scene's frame range and frame rate to the cache (off: the "
                    "scene's are left as they are)")

    def execute(self, context):
        path = self.filepath
        directory = path if os.path.isdir(path) else os.path.dirname(path)
        if not os.path.isdir(path) and os.path.basename(path) != mf.MANIFEST_NAME:
            self.report({"ERROR"}, "%s: pick the cache's cache.json" % path)
            return {"CANCELLED"}
        options = {k: getattr(self, k) for k in objects.IMPORT_OPTIONS}
        return import_cache(self, context, directory, set_scene_range=self.set_scene_range,
                            **options)


def import_cache(op, context, directory, display_mode="POINTS", load_mode="PYTHON", **kw):
    """Shared by the import and bake operators: reports, never raises."""
    try:
        obj = objects.create_object(context, directory, display_mode, load_mode or "PYTHON", **kw)
    except cache.CacheError as exc:
        op.report({"ERROR"}, str(exc))
        return {"CANCELLED"}
    m = cache.object_manifest(obj)
    bad = cache.check_files(m, "mesh" if display_mode == "SURFACE" else "points")
    if m.has_whitewater and obj.flip_cache.show_whitewater:
        bad += cache.check_files(m, "whitewater")
    for o in context.selected_objects:
        o.select_set(False)
    obj.select_set(True)
    context.view_layer.objects.active = obj
    if bad:
        op.report({"WARNING"}, "%d damaged frame file(s); first: %s" % (len(bad), bad[0]))
    else:
        op.report({"INFO"}, "Imported %s: %d frames%s" % (
            m.path, len(m.frames), "" if m.complete else " (bake not complete)"))
    return {"FINISHED"}


def _active_cache(context):
    obj = context.object
    if obj is not None and obj.type == "MESH" and obj.flip_cache.is_cache:
        return obj
    return None


class FLIP_OT_reload(bpy.types.Operator):
    """Re-read the cache manifest and the current frame of the active FLIP object"""

    bl_idname = "flip.reload"
    bl_label = "Reload cache"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return _active_cache(context) is not None

    def execute(self, context):
        obj = _active_cache(context)
        objects.forget_all()
        try:
            objects.configure_object(obj, create_whitewater=obj.flip_cache.show_whitewater,
                                     collection=context.collection)
            if obj.flip_cache.load_mode == "NODES":
                nodes.sync_node_tree(obj)
                whitewater.sync_node_trees(obj)
            else:
                mesh.load_into(obj, context.scene.frame_current, force=True)
            obj.flip_cache.status = ""
        except cache.CacheError as exc:
            obj.flip_cache.status = str(exc)
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self.report({"INFO"}, "Reloaded %s (cache frame %d)"
                    % (obj.name, obj.flip_cache.loaded_frame))
        return {"FINISHED"}


class FLIP_OT_check(bpy.types.Operator):
    """Check every frame file of the active FLIP object's cache (headers and sizes)"""

    bl_idname = "flip.check"
    bl_label = "Check cache files"

    @classmethod
    def poll(cls, context):
        return _active_cache(context) is not None

    def execute(self, context):
        obj = _active_cache(context)
        try:
            m = cache.object_manifest(obj)
        except cache.CacheError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        bad = cache.check_files(m, "points")
        if m.has_mesh:
            bad += cache.check_files(m, "mesh")
        if m.has_whitewater:
            bad += cache.check_files(m, "whitewater")
        if bad:
            for b in bad[:10]:
                print("flip:", b)
            self.report({"ERROR"}, "%d damaged file(s); first: %s" % (len(bad), bad[0]))
            return {"CANCELLED"}
        self.report({"INFO"}, "%d frames, all files readable" % len(m.frames))
        return {"FINISHED"}


# -- bake ------------------------------------------------------------------

class BakeJob(engine.Job):
    """A `flip bake` of a scene file (no --force: see engine.bake_args)."""

    def __init__(self, binary, scene_path, out_dir, frames=0, resume=False):
        super().__init__(binary, engine.bake_args(scene_path, out_dir, frames, resume),
                         out_dir, "bake", frames)
        self.scene_path = scene_path

    def start(self):
        """Start the process; raises cache.CacheError with a clear message."""
        if not os.path.isfile(self.scene_path):
            raise cache.CacheError("%s: scene file not found" % self.scene_path)
        try:
            super().start()
        except engine.EngineError as exc:
            raise cache.CacheError(str(exc))


class FLIP_OT_bake(bpy.types.Operator):
    """Bake a flip scene with the flip binary (runs in the background), then import it"""

    bl_idname = "flip.bake"
    bl_label = "Bake FLIP scene file"
    bl_options = {"REGISTER"}

    scene_path: bpy.props.StringProperty(name="Scene file", subtype="FILE_PATH",
                                         description="Empty: the scene's FLIP Bake settings")
    output_dir: bpy.props.StringProperty(name="Output folder", subtype="DIR_PATH")
    frames: bpy.props.IntProperty(name="Frames", default=-1, min=-1,
                                  description="-1: scene's FLIP Bake settings; 0: as the scene file says")
    blocking: bpy.props.BoolProperty(
        name="Blocking", default=False,
        description="Wait for the bake to finish (always so in background mode)")
    import_result: bpy.props.BoolProperty(name="Import result", default=True)
    display_mode: bpy.props.EnumProperty(name="Display", items=properties.DISPLAY_ITEMS,
                                         default="POINTS")

    _job = None
    _timer = None

    def _resolve(self, context):
        st = context.scene.flip_bake
        scene_path = bpy.path.abspath(self.scene_path or st.scene_path)
        out_dir = bpy.path.abspath(self.output_dir or st.output_dir)
        frames = st.frames if self.frames < 0 else self.frames
        return scene_path, out_dir, frames

    def execute(self, context):
        scene_path, out_dir, frames = self._resolve(context)
        if not scene_path:
            self.report({"ERROR"}, "No scene file: set FLIP Bake > Scene file")
            return {"CANCELLED"}
        if not out_dir:
            self.report({"ERROR"}, "No output folder: set FLIP Bake > Output folder")
            return {"CANCELLED"}
        out_dir = os.path.abspath(out_dir)
        job = BakeJob(get_flip_binary(context), os.path.abspath(scene_path), out_dir, frames)
        try:
            job.start()
        except cache.CacheError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        if self.blocking or context.window is None:  # background mode has no window
            job.proc.wait()
            job.poll()
            return self._finish(context, job)
        self._job = job
        jobui.start_modal(self, context, 0.5)
        self.report({"INFO"}, "flip bake started: %s -> %s" % (scene_path, out_dir))
        return {"RUNNING_MODAL"}

    def _stop_ui(self, context):
        jobui.stop_modal(self, context)

    def modal(self, context, event):
        job = self._job
        if event.type == "ESC" and getattr(event, "value", "PRESS") == "PRESS":
            job.cancel()
            job.cleanup()
            self._stop_ui(context)
            self.report({"WARNING"}, "flip bake cancelled (partial cache in %s)" % job.out_dir)
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        rc = job.poll()
        prog = job.progress()
        text = "FLIP bake: "
        if prog is not None and prog[1] > 0:
            text += "frame %d / %d" % prog
            context.window_manager.progress_update(int(1000 * prog[0] / prog[1]))
        else:
            text += "starting"
        text += "  (%.0f s, Esc to cancel)" % (time.monotonic() - job.started)
        if context.workspace is not None:
            context.workspace.status_text_set(text)
        if rc is None:
            # let an already-imported object of this cache follow the bake
            for obj in cache.objects_showing(job.out_dir, context.scene):
                objects.update_object(obj, context.scene)
            return {"PASS_THROUGH"}
        self._stop_ui(context)
        result = self._finish(context, job)
        return result

    def _finish(self, context, job):
        try:
            if job.returncode != 0:
                self.report({"ERROR"}, job.error_message())
                return {"CANCELLED"}
            if not self.import_result:
                self.report({"INFO"}, "flip bake finished: %s" % job.out_dir)
                return {"FINISHED"}
            # an object already showing this cache is refreshed instead of duplicated
            showing = cache.objects_showing(job.out_dir, context.scene)
            if showing:
                objects.forget_all()
                objects.update_object(showing[0], context.scene, force=True)
                self.report({"INFO"}, "flip bake finished; %s reloaded" % showing[0].name)
                return {"FINISHED"}
            return import_cache(self, context, job.out_dir, self.display_mode, "PYTHON")
        finally:
            job.cleanup()


def menu_import(self, context):
    self.layout.operator(IMPORT_SCENE_OT_flip_cache.bl_idname, text="FLIP cache (cache.json)")


_classes = (IMPORT_SCENE_OT_flip_cache, FLIP_OT_reload, FLIP_OT_check, FLIP_OT_bake)


def register():
    for c in _classes:
        bpy.utils.register_class(c)
    bpy.types.TOPBAR_MT_file_import.append(menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(menu_import)
    for c in reversed(_classes):
        bpy.utils.unregister_class(c)
