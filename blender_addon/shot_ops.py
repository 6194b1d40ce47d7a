"""Operators of a shot set up in Blender: export, bake, resume, cancel, re-mesh, free.

    bpy.ops.flip.export_shot(filepath="/tmp/shot/scene.json")
    bpy.ops.flip.bake_shot()        # modal with a window; blocking in background mode
    bpy.ops.flip.resume_shot()      # flip bake --resume from the last checkpoint
    bpy.ops.flip.cancel_bake()      # stop after the current frame (the panel's Cancel)
    bpy.ops.flip.remesh_shot()      # flip mesh on the existing cache
    bpy.ops.flip.free_shot()        # delete exactly the cache's own files

Each takes ``domain`` (an object name); empty: the active object when it is a
domain, else the scene's only domain.
"""

import os
import shutil
import tempfile
import time

import bpy

from . import cache, engine, jobui, objects
from . import shot as shot_mod
from .io import cachefiles
from .io import manifest as mf
from .io import shot as shot_io
from .preferences import get_flip_binary

SCENE_FILE = "scene.json"


def cache_dir_of(dom):
    """Absolute cache folder of a domain; raises ShotError when none is set."""
    d = dom.flip_physics.cache_dir.strip()
    if not d:
        raise shot_io.ShotError("%s: no cache folder set (Domain > Cache)" % dom.name)
    if d.startswith("//") and not bpy.data.filepath:
        raise shot_io.ShotError("%s: the cache folder %s is relative to the .blend: save the "
                                "file first, or give an absolute folder" % (dom.name, d))
    return os.path.normpath(os.path.abspath(bpy.path.abspath(d)))


def _domain(op, context):
    try:
        return shot_mod.find_domain(context, op.domain)
    except shot_io.ShotError as exc:
        op.report({"ERROR"}, str(exc))
        return None


def _domain_and_cache(op, context):
    """(domain, its absolute cache folder), or (None, None) with the problem reported."""
    dom = _domain(op, context)
    if dom is None:
        return None, None
    try:
        return dom, cache_dir_of(dom)
    except shot_io.ShotError as exc:
        op.report({"ERROR"}, str(exc))
        return None, None


def _tag_redraw(context):
    wm = context.window_manager
    for win in wm.windows:
        for area in win.screen.areas:
            if area.type in ("PROPERTIES", "VIEW_3D"):
                area.tag_redraw()


def show_result(context, dom, out_dir):
    """Import the domain's cache, or bring its result object up to date.

    The result keeps its material slots; the scene's frame range and fps are left
    alone.  Cache frame 1 shows at the scene's start frame.  Returns the object."""
    s = dom.flip_physics
    m = cache.get_manifest(out_dir)
    display = "SURFACE" if (m.has_mesh and s.use_mesh) else "POINTS"
    offset = context.scene.frame_start - 1
    obj = s.result
    if obj is not None and (obj.name not in bpy.data.objects or not obj.flip_cache.is_cache):
        obj = None
    if obj is None:
        # an object already showing this cache (imported by hand) is reused
        obj = next(iter(cache.objects_showing(out_dir, context.scene)), None)
    if obj is None:
        obj = objects.create_object(context, out_dir, display, "PYTHON", frame_offset=offset,
                                    name="FLIP " + dom.name)
        s.result = obj
        return obj
    fc = obj.flip_cache
    with objects.building(obj):
        objects.point_at_cache(obj, out_dir, m)
        if display == "SURFACE" or (fc.display_mode == "SURFACE" and not m.has_mesh):
            fc.display_mode = display
    s.result = obj
    objects.forget_all()
    objects.configure_object(obj, create_whitewater=obj.flip_cache.show_whitewater,
                             collection=context.collection)
    objects.update_object(obj, context.scene, force=True)
    return obj


class _DomainOp:
    domain: bpy.props.StringProperty(
        name="Domain", default="",
        description="Domain object (empty: the active object when it is a domain, else the "
                    "scene's only domain)")


class FLIP_OT_export_shot(bpy.types.Operator, _DomainOp):
    """Write the shot as a flip scene (JSON), with its STL and motion files beside it"""

    bl_idname = "flip.export_shot"
    bl_label = "Export FLIP shot"
    bl_options = {"REGISTER"}

    filepath: bpy.props.StringProperty(name="Scene file", subtype="FILE_PATH",
                                       description="Scene JSON to write (STLs go beside it)")
    filter_glob: bpy.props.StringProperty(default="*.json", options={"HIDDEN"})

    def invoke(self, context, event):
        if not self.filepath:
            self.filepath = bpy.path.abspath("//flip_shot/" + SCENE_FILE) \
                if bpy.data.filepath else SCENE_FILE
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        dom = _domain(self, context)
        if dom is None:
            return {"CANCELLED"}
        if not self.filepath:
            self.report({"ERROR"}, "no file path given")
            return {"CANCELLED"}
        path = os.path.abspath(bpy.path.abspath(self.filepath))
        try:
            scene, written, warnings, _names = shot_mod.export(context, dom, path)
        except (shot_io.ShotError, OSError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        for w in warnings:
            self.report({"WARNING"}, w)
        moving = sum(1 for w in written if w.endswith(".json"))
        self.report({"INFO"}, "Wrote %s and %d STL file(s)%s" % (
            path, len(written) - moving,
            ", %d motion file(s)" % moving if moving else ""))
        return {"FINISHED"}


class _BakeBase(_DomainOp):
    blocking: bpy.props.BoolProperty(
        name="Blocking", default=False,
        description="Wait for the bake to finish (always so in background mode)")
    import_result: bpy.props.BoolProperty(name="Import result", default=True)

    resume = False
    _job = None
    _timer = None
    _export_dir = None
    _domain_name = ""

    def _start(self, context):
        dom, out_dir = _domain_and_cache(self, context)
        if dom is None:
            return None
        if engine.running_job(out_dir) is not None:
            self.report({"ERROR"}, "a bake is already running into %s (cancel it first)" % out_dir)
            return None
        export_dir = tempfile.mkdtemp(prefix="flip-shot-")
        scene_path = os.path.join(export_dir, SCENE_FILE)
        try:
            scene, _written, warnings, names = shot_mod.export(context, dom, scene_path)
        except (shot_io.ShotError, OSError) as exc:
            shutil.rmtree(export_dir, ignore_errors=True)
            self.report({"ERROR"}, str(exc))
            return None
        for w in warnings:
            self.report({"WARNING"}, w)
        frames = scene["output"]["frames"]
        binary = get_flip_binary(context)
        force = dom.flip_physics.allow_other_files and not cachefiles.is_cache(out_dir) \
            and os.path.isdir(out_dir) and bool(os.listdir(out_dir))
        job = engine.Job(binary, engine.bake_args(scene_path, out_dir, frames, self.resume,
                                                  force), out_dir, "bake", frames)
        job.domain_name = dom.name
        job.names = names
        try:
            os.makedirs(out_dir, exist_ok=True)
            job.start()
        except (engine.EngineError, OSError) as exc:
            shutil.rmtree(export_dir, ignore_errors=True)
            self.report({"ERROR"}, str(exc))
            return None
        self._export_dir = export_dir
        self._domain_name = dom.name
        return job

    def execute(self, context):
        job = self._start(context)
        if job is None:
            return {"CANCELLED"}
        if self.blocking or context.window is None or bpy.app.background:
            job.wait()
            return self._finish(context, job)
        self._job = job
        jobui.start_modal(self, context, 0.25)
        self.report({"INFO"}, "flip bake started into %s" % job.out_dir)
        return {"RUNNING_MODAL"}

    def _stop_ui(self, context):
        jobui.stop_modal(self, context)
        _tag_redraw(context)

    def modal(self, context, event):
        job = self._job
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        rc = job.poll()
        text = job.status_text()
        context.window_manager.progress_update(int(1000 * job.fraction()))
        if context.workspace is not None:
            context.workspace.status_text_set("FLIP: " + text + "  (Cancel in the domain's panel)")
        _tag_redraw(context)
        if rc is None:
            return {"PASS_THROUGH"}
        self._stop_ui(context)
        return self._finish(context, job)

    def cancel(self, context):  # Blender ends the modal operator (file load, quit)
        if self._job is not None:
            self._job.cancel()
            self._job.cleanup()
        if self._export_dir:
            shutil.rmtree(self._export_dir, ignore_errors=True)
        self._stop_ui(context)

    def _finish(self, context, job):
        try:
            dom = context.scene.objects.get(self._domain_name)
            for note in job.output_lines("resume:"):
                self.report({"INFO"}, note)
            listed = job.listed()
            if job.returncode != 0:
                if job.cancel_requested:
                    msg = "flip bake cancelled: %d frame(s) in %s; Resume continues it" % (
                        listed, job.out_dir)
                    self.report({"WARNING"}, msg)
                    if dom is not None:
                        dom.flip_physics.bake_status = msg
                    if listed and self.import_result and dom is not None:
                        self._import(context, dom, job)
                    return {"CANCELLED"}
                msg = shot_io.name_objects(job.error_message(), getattr(job, "names", {}))
                if "not a flip cache" in msg:
                    msg += " (choose an empty folder, or tick Bake beside other files)"
                self.report({"ERROR"}, msg)
                if dom is not None:
                    dom.flip_physics.bake_status = msg[:500]
                return {"CANCELLED"}
            msg = "flip bake finished: %d frames in %s" % (listed, job.out_dir)
            if dom is not None:
                dom.flip_physics.bake_status = msg
            if self.import_result and dom is not None:
                if self._import(context, dom, job) is None:
                    return {"CANCELLED"}
            self.report({"INFO"}, msg)
            return {"FINISHED"}
        finally:
            job.cleanup()
            if self._export_dir:
                shutil.rmtree(self._export_dir, ignore_errors=True)
                self._export_dir = None

    def _import(self, context, dom, job):
        try:
            return show_result(context, dom, job.out_dir)
        except cache.CacheError as exc:
            self.report({"ERROR"}, str(exc))
            return None


class FLIP_OT_bake_shot(_BakeBase, bpy.types.Operator):
    """Export the shot, bake the domain's cache with the flip engine and import it"""

    bl_idname = "flip.bake_shot"
    bl_label = "Bake"
    bl_options = {"REGISTER"}
    resume = False


class FLIP_OT_resume_shot(_BakeBase, bpy.types.Operator):
    """Continue a cancelled or crashed bake from its last checkpoint (flip bake --resume)"""

    bl_idname = "flip.resume_shot"
    bl_label = "Resume"
    bl_options = {"REGISTER"}
    resume = True


class FLIP_OT_cancel_bake(bpy.types.Operator, _DomainOp):
    """Stop the running bake after the frame it is on (press again to stop at once)"""

    bl_idname = "flip.cancel_bake"
    bl_label = "Cancel"
    bl_options = {"REGISTER"}

    def execute(self, context):
        dom = _domain(self, context)
        if dom is None:
            return {"CANCELLED"}
        try:
            job = engine.running_job(cache_dir_of(dom))
        except shot_io.ShotError:
            job = None
        if job is None:
            self.report({"WARNING"}, "no bake is running for %s" % dom.name)
            return {"CANCELLED"}
        job.request_cancel()
        self.report({"INFO"}, "cancelling the bake of %s after the current frame" % dom.name)
        return {"FINISHED"}


class FLIP_OT_remesh_shot(bpy.types.Operator, _DomainOp):
    """Mesh the liquid surface of the domain's cache again with the domain's mesh settings
    (flip mesh; no re-simulation)"""

    bl_idname = "flip.remesh_shot"
    bl_label = "Re-mesh"
    bl_options = {"REGISTER"}

    def execute(self, context):
        dom, out_dir = _domain_and_cache(self, context)
        if dom is None:
            return {"CANCELLED"}
        s = dom.flip_physics
        if not cachefiles.is_cache(out_dir):
            self.report({"ERROR"}, "%s holds no cache to mesh: bake first" % out_dir)
            return {"CANCELLED"}
        job = engine.Job(get_flip_binary(context),
                         engine.mesh_args(out_dir, s.mesh_resolution, s.mesh_smoothing),
                         out_dir, "mesh")
        try:
            job.start()
        except engine.EngineError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        # meshing is quick next to a bake: it runs to the end here
        t0 = time.monotonic()
        job.wait()
        try:
            if job.returncode != 0:
                self.report({"ERROR"}, job.error_message())
                return {"CANCELLED"}
            s.use_mesh = True
            try:
                obj = show_result(context, dom, out_dir)
            except cache.CacheError as exc:
                self.report({"ERROR"}, str(exc))
                return {"CANCELLED"}
            if obj.flip_cache.display_mode != "SURFACE":
                obj.flip_cache.display_mode = "SURFACE"
            self.report({"INFO"}, "re-meshed %s in %.1f s" % (out_dir, time.monotonic() - t0))
            return {"FINISHED"}
        finally:
            job.cleanup()


class FLIP_OT_free_shot(bpy.types.Operator, _DomainOp):
    """Delete the cache's own files (frames, meshes, flood maps, checkpoints, scene
    bundle, manifest); any other file in the folder is kept"""

    bl_idname = "flip.free_shot"
    bl_label = "Free"
    bl_options = {"REGISTER"}

    def invoke(self, context, event):
        return context.window_manager.invoke_confirm(self, event)

    def execute(self, context):
        dom, out_dir = _domain_and_cache(self, context)
        if dom is None:
            return {"CANCELLED"}
        if engine.running_job(out_dir) is not None:
            self.report({"ERROR"}, "a bake is running into %s: cancel it first" % out_dir)
            return {"CANCELLED"}
        if not cachefiles.is_cache(out_dir):
            self.report({"WARNING"}, "%s holds no cache: nothing to free" % out_dir)
            return {"CANCELLED"}
        holder = cachefiles.lock_holder(out_dir)
        if holder is not None:
            self.report({"ERROR"}, "a bake (pid %d) is writing into %s: free it when it ended"
                        % (holder[0], out_dir))
            return {"CANCELLED"}
        try:
            deleted, left = cachefiles.free(out_dir)
        except (ValueError, OSError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        obj = dom.flip_physics.result
        if obj is not None and obj.name in bpy.data.objects and obj.type == "MESH":
            from . import mesh as mesh_mod
            for o in [obj] + list(mesh_mod.whitewater_children(obj).values()):
                mesh_mod.clear(o.data)
                mesh_mod.forget(o)
                o.flip_cache.loaded_frame = 0
                o.flip_cache.loaded_count = 0
        cache.forget_manifests()
        dom.flip_physics.bake_status = "cache freed"
        self.report({"INFO"}, "freed %d cache file(s) in %s; %d other file(s) kept"
                    % (len(deleted), out_dir, len(left)))
        return {"FINISHED"}


def domain_job(dom):
    try:
        return engine.running_job(cache_dir_of(dom))
    except shot_io.ShotError:
        return None


def cache_summary(dom):
    """One line about the domain's cache on disk, for the panel."""
    try:
        d = cache_dir_of(dom)
    except shot_io.ShotError as exc:
        return str(exc)
    try:
        m = mf.load(d)
    except mf.ManifestError:
        return "No cache baked yet"
    return "Cache: %d of %d frames%s" % (len(m.frames), m.frame_end,
                                         "" if m.complete else " (resumable)")


_classes = (FLIP_OT_export_shot, FLIP_OT_bake_shot, FLIP_OT_resume_shot, FLIP_OT_cancel_bake,
            FLIP_OT_remesh_shot, FLIP_OT_free_shot)

register, unregister = bpy.utils.register_classes_factory(_classes)
