"""Properties-editor panels: cache info and options (Object tab), bake (Scene tab)."""

import bpy

from . import cache, compat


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
        row = layout.row(align=True)
        row.operator("flip.reload", icon="FILE_REFRESH")
        row.operator("flip.check", icon="VIEWZOOM")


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


_classes = (OBJECT_PT_flip_cache, SCENE_PT_flip_bake)


def register():
    for c in _classes:
        bpy.utils.register_class(c)


def unregister():
    for c in reversed(_classes):
        bpy.utils.unregister_class(c)
