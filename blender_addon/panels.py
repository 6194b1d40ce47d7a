"""Properties-editor panels: the physics role and its settings (Physics tab, like
Mantaflow's Fluid panel), cache info and options (Object tab), bake of a scene
file (Scene tab)."""

import bpy

from . import cache, compat, shot, shot_ops
from .preferences import find_flip_binary
from .io import shot as shot_io


class OBJECT_PT_flip_cache(bpy.types.Panel):
    bl_label = "FLIP Cache"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "object"

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == "MESH" and obj.flip_cache.is_cache

    def draw(self, context):
        layout = self.layout
        obj = context.object
        s = obj.flip_cache
        layout.prop(s, "cache_dir")
        try:
            m = cache.object_manifest(obj)
        except cache.CacheError as exc:
            m = None
            layout.label(text=str(exc), icon="ERROR")
        if m is not None:
            box = layout.box()
            col = box.column(align=True)
            n = len(m.frames)
            col.label(text="Frames: %d listed (%s..%s) of %d%s" % (
                n, m.first_frame, m.last_frame, m.frame_end,
                "" if m.complete else "  - bake not complete"),
                icon="CHECKMARK" if m.complete else "TIME")
            counts = [e.count for e in m.frames.values()]
            if counts:
                col.label(text="Particles per frame: %d..%d" % (min(counts), max(counts)))
            col.label(text="Domain: (%.3g, %.3g, %.3g) to (%.3g, %.3g, %.3g) m"
                      % (tuple(m.domain_min) + tuple(m.domain_max)))
            col.label(text="fps %.3g, cell %.4g m, radius %.4g m" % (m.fps, m.cell_size,
                                                                     m.particle_radius))
            col.label(text="Surface meshes: %s; written by %s" % ("yes" if m.has_mesh else "no",
                                                                 m.generator))
            col.label(text="Showing cache frame %s (%d points)" % (
                s.loaded_frame if s.loaded_frame else "-", s.loaded_count)
                if s.load_mode == "PYTHON" else "Loaded by Geometry Nodes per frame")
            if m.has_whitewater:
                shown = m.whitewater_count(s.loaded_frame) if s.loaded_frame else None
                col.label(text="Whitewater: radius %.4g m%s" % (
                    m.whitewater_radius or 0.0,
                    "; frame %d: spray %d, foam %d, bubbles %d" % ((s.loaded_frame,) + shown)
                    if shown else ""))
            else:
                col.label(text="Whitewater: none in this cache")
        if s.status:
            layout.label(text=s.status, icon="ERROR")
        layout.prop(s, "display_mode", expand=True)
        if compat.has_import_ply_node():
            layout.prop(s, "load_mode")
        col = layout.column(align=True)
        col.prop(s, "frame_offset")
        col.prop(s, "speed")
        row = layout.row(align=True)
        row.prop(s, "hold_start")
        row.prop(s, "hold_end")
        row = layout.row(align=True)
        row.prop(s, "use_preview")
        sub = row.row()
        sub.enabled = s.use_preview
        sub.prop(s, "preview_step")
        layout.prop(s, "particle_radius")
        if m is not None and m.has_whitewater:
            row = layout.row(align=True)
            row.prop(s, "show_whitewater")
            sub = row.row()
            sub.enabled = s.show_whitewater
            sub.prop(s, "whitewater_radius", text="Radius")
        row = layout.row(align=True)
        row.operator("flip.reload", icon="FILE_REFRESH")
        row.operator("flip.check", icon="VIEWZOOM")


class OBJECT_PT_flip_whitewater(bpy.types.Panel):
    """On a whitewater child: what it shows; its settings live on the cache object."""
    bl_label = "FLIP Whitewater"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "object"

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == "MESH" and obj.flip_cache.whitewater_kind != "NONE"

    def draw(self, context):
        layout = self.layout
        obj = context.object
        s = obj.flip_cache
        what = {"SPRAY": "Spray", "FOAM": "Foam", "BUBBLE": "Bubbles"}[s.whitewater_kind]
        parent = obj.parent if obj.parent is not None and obj.parent.flip_cache.is_cache else None
        if parent is None:
            layout.label(text="%s: not the child of a FLIP cache object (nothing loads)" % what,
                         icon="ERROR")
            return
        layout.label(text="%s of %s" % (what, parent.name))
        if parent.flip_cache.load_mode == "PYTHON":
            layout.label(text="Showing cache frame %s (%d particles)" % (
                s.loaded_frame if s.loaded_frame else "-", s.loaded_count))
        else:
            layout.label(text="Loaded by Geometry Nodes per frame")
        layout.label(text="Point attributes: velocity, id, life (shaders: Attribute node)")
        layout.prop(parent.flip_cache, "show_whitewater")
        layout.prop(parent.flip_cache, "whitewater_radius")


class SCENE_PT_flip_bake(bpy.types.Panel):
    bl_label = "FLIP Bake"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "scene"

    def draw(self, context):
        layout = self.layout
        st = context.scene.flip_bake
        layout.prop(st, "scene_path")
        layout.prop(st, "output_dir")
        layout.prop(st, "frames")
        layout.operator("flip.bake", icon="PHYSICS")
        layout.operator("import_scene.flip_cache", icon="IMPORT")


def _physics_poll(context):
    obj = context.object
    return obj is not None and obj.type == "MESH" and not obj.flip_cache.is_cache


class PHYSICS_PT_flip(bpy.types.Panel):
    """FLIP Fluid in the Physics tab: the object's role in the shot."""

    bl_label = "FLIP Fluid"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "physics"

    @classmethod
    def poll(cls, context):
        return _physics_poll(context)

    def draw(self, context):
        layout = self.layout
        s = context.object.flip_physics
        layout.prop(s, "role")
        role = s.role
        if role == "LIQUID":
            layout.prop(s, "velocity", text="Initial velocity")
        elif role == "INFLOW":
            layout.prop(s, "discharge")
            layout.prop(s, "velocity")
        elif role == "OBSTACLE":
            layout.prop(s, "manning_n")
        elif role == "OUTFLOW":
            layout.label(text="Liquid entering this mesh is removed (and counted)", icon="INFO")


class _DomainPanel:
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "physics"
    bl_parent_id = "PHYSICS_PT_flip"

    @classmethod
    def poll(cls, context):
        return _physics_poll(context) and context.object.flip_physics.role == "DOMAIN"


class PHYSICS_PT_flip_domain_bake(_DomainPanel, bpy.types.Panel):
    bl_label = "Bake"

    def draw(self, context):
        layout = self.layout
        dom = context.object
        s = dom.flip_physics
        layout.prop(s, "cache_dir")
        job = shot_ops.domain_job(dom)
        if job is not None:
            text = job.status_text()
            if compat.has_layout_progress():
                layout.progress(factor=job.fraction(), type="BAR", text=text)
            else:
                layout.label(text="%s (%d%%)" % (text, round(100 * job.fraction())), icon="TIME")
            layout.operator("flip.cancel_bake", icon="CANCEL").domain = dom.name
            return
        layout.prop(s, "allow_other_files")
        layout.label(text=shot_ops.cache_summary(dom))
        if s.bake_status:
            layout.label(text=s.bake_status)
        row = layout.row(align=True)
        row.scale_y = 1.4
        row.operator("flip.bake_shot", icon="PHYSICS").domain = dom.name
        row.operator("flip.resume_shot", icon="PLAY").domain = dom.name
        row = layout.row(align=True)
        row.operator("flip.remesh_shot", icon="MOD_REMESH").domain = dom.name
        row.operator("flip.free_shot", icon="TRASH").domain = dom.name
        layout.operator("flip.export_shot", icon="EXPORT").domain = dom.name
        binary, where = find_flip_binary(context)
        layout.label(text="Engine: %s (%s)" % (binary if where != "bundled" else "bundled flip",
                                               where))


class PHYSICS_PT_flip_domain_settings(_DomainPanel, bpy.types.Panel):
    bl_label = "Settings"

    def draw(self, context):
        layout = self.layout
        s = context.object.flip_physics
        layout.use_property_split = True
        layout.prop(s, "resolution")
        try:
            bb = shot.bounds_of_object(context.object)
            _lo, _hi, cell, dims = shot_io.domain_grid(bb[0], bb[1], s.resolution)
            layout.label(text="%d x %d x %d cells of %.4g m" % (dims[0], dims[1], dims[2], cell))
        except Exception as exc:  # drawing must never fail
            layout.label(text=str(exc), icon="ERROR")
        layout.prop(s, "particles_per_cell")
        layout.prop(s, "flip_ratio")
        layout.prop(s, "cfl")
        first, frames, fps = shot.frame_range(context.scene, context.object)
        col = layout.column(align=True)
        col.prop(s, "frames")
        col.prop(s, "fps")
        layout.label(text="Bakes %d frames at %.4g fps from scene frame %d" % (frames, fps, first))
        layout.prop(s, "checkpoint_every")


class PHYSICS_PT_flip_domain_faces(_DomainPanel, bpy.types.Panel):
    bl_label = "Open faces"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        s = context.object.flip_physics
        layout = self.layout
        layout.label(text="Water leaves through the faces ticked (the others are walls)")
        row = layout.row(align=True)
        for f in ("x_min", "x_max", "y_min", "y_max", "z_min", "z_max"):
            row.prop(s, "open_" + f, toggle=True)


class PHYSICS_PT_flip_domain_mesh(_DomainPanel, bpy.types.Panel):
    bl_label = "Mesh"
    bl_options = {"DEFAULT_CLOSED"}

    def draw_header(self, context):
        self.layout.prop(context.object.flip_physics, "use_mesh", text="")

    def draw(self, context):
        s = context.object.flip_physics
        layout = self.layout
        layout.use_property_split = True
        layout.active = s.use_mesh
        layout.prop(s, "mesh_resolution")
        layout.prop(s, "mesh_smoothing")


class PHYSICS_PT_flip_domain_whitewater(_DomainPanel, bpy.types.Panel):
    bl_label = "Whitewater"
    bl_options = {"DEFAULT_CLOSED"}

    def draw_header(self, context):
        self.layout.prop(context.object.flip_physics, "use_whitewater", text="")

    def draw(self, context):
        s = context.object.flip_physics
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False  # the range rows have none: all fields aligned
        if not s.use_whitewater:
            layout.label(text="Off: tick Whitewater in the header for spray, foam and bubbles")
            return
        col = layout.column()
        col.prop(s, "whitewater_max_particles")
        col.prop(s, "whitewater_emission_rate")
        # the potentials: below min nothing is emitted for it, from max it counts fully
        for field, label in (("trapped_air", "Trapped air"), ("wave_crest", "Wave crest"),
                             ("kinetic_energy", "Kinetic energy"), ("lifetime", "Lifetime")):
            _range_row(layout, s, field, label, strict=field != "lifetime")
        col = layout.column()
        col.prop(s, "whitewater_drag")
        col.prop(s, "whitewater_bubble_drag")
        col.prop(s, "whitewater_buoyancy")
        col.prop(s, "whitewater_radius")
        if s.whitewater_radius == 0:
            col.label(text="Radius 0: the engine's, half the particle radius")
        layout.label(text="Spray, foam and bubbles: three children of the result object")


def _range_row(layout, s, field, label, strict):
    """A [min, max] setting as one row: its label, then Min and Max side by side (red
    when the order is wrong: the export then swaps or separates them, with a warning)."""
    lo, hi = "whitewater_%s_min" % field, "whitewater_%s_max" % field
    split = layout.split(factor=0.4, align=True)
    split.alignment = "RIGHT"
    split.label(text=label)
    row = split.row(align=True)
    row.use_property_split = False
    a, b = getattr(s, lo), getattr(s, hi)
    row.alert = a >= b if strict else a > b
    row.prop(s, lo, text="Min")
    row.prop(s, hi, text="Max")


_classes = (OBJECT_PT_flip_cache, OBJECT_PT_flip_whitewater, SCENE_PT_flip_bake, PHYSICS_PT_flip,
            PHYSICS_PT_flip_domain_bake, PHYSICS_PT_flip_domain_settings,
            PHYSICS_PT_flip_domain_faces, PHYSICS_PT_flip_domain_mesh,
            PHYSICS_PT_flip_domain_whitewater)

register, unregister = bpy.utils.register_classes_factory(_classes)
