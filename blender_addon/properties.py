"""Settings stored on objects (the imported cache) and on scenes (bake)."""

import bpy

from . import objects

DISPLAY_ITEMS = (
    ("POINTS", "Points", "Particles as spheres (Geometry Nodes Mesh to Points)"),
    ("SURFACE", "Surface", "The meshed liquid surface (caches baked with meshing)"),
)

LOAD_ITEMS = (
    ("PYTHON", "Frame handler", "A frame-change handler loads the frame's PLY into the mesh"),
    ("NODES", "Geometry Nodes",
     "The node tree imports the PLY itself (Import PLY node, Blender 4.3+): "
     "no Python runs per frame during renders"),
)


def _path_options():
    """Blender 4.5+ warns on "//" paths unless the property says it supports them;
    older versions reject that option.  Feature check through RNA, not the version."""
    if "is_path_supports_blend_relative" in bpy.types.Property.bl_rna.properties:
        return {"PATH_SUPPORTS_BLEND_RELATIVE"}
    return set()


PATH_OPTIONS = _path_options()


def _refresh(self, context):
    obj = self.id_data
    if isinstance(obj, bpy.types.Object) and self.is_cache:
        objects.settings_changed(obj, context.scene if context else None)


class FlipCacheSettings(bpy.types.PropertyGroup):
    is_cache: bpy.props.BoolProperty(name="FLIP cache", default=False)
    cache_dir: bpy.props.StringProperty(
        name="Cache folder",
        description="Folder holding cache.json (relative to the .blend when it starts with //)",
        subtype="DIR_PATH", update=_refresh, options=PATH_OPTIONS)
    cache_dir_abs: bpy.props.StringProperty(
        name="Absolute cache folder",
        description="Absolute path of the cache folder, used when the relative one is not found")
    display_mode: bpy.props.EnumProperty(name="Display", items=DISPLAY_ITEMS, default="POINTS",
                                         update=_refresh)
    load_mode: bpy.props.EnumProperty(name="Loading", items=LOAD_ITEMS, default="PYTHON",
                                      update=_refresh)
    frame_offset: bpy.props.IntProperty(
        name="Frame offset", default=0,
        description="Scene frame 1 + offset shows cache frame 1", update=_refresh)
    speed: bpy.props.FloatProperty(
        name="Speed", default=1.0, min=0.01, soft_max=4.0,
        description="Playback speed: cache frames advanced per scene frame", update=_refresh)
    hold_start: bpy.props.BoolProperty(
        name="Hold first frame", default=True,
        description="Before the cache starts, show its first frame (else nothing)", update=_refresh)
    hold_end: bpy.props.BoolProperty(
        name="Hold last frame", default=True,
        description="After the cache ends, show its last frame (else nothing)", update=_refresh)
    use_preview: bpy.props.BoolProperty(
        name="Preview", default=False,
        description="Show only every k-th particle in the viewport (renders load all)",
        update=_refresh)
    preview_step: bpy.props.IntProperty(
        name="Every k-th", default=10, min=1, soft_max=100,
        description="Keep one particle out of k in preview", update=_refresh)
    particle_radius: bpy.props.FloatProperty(
        name="Radius", default=0.01, min=0.0, subtype="DISTANCE", precision=5,
        description="Sphere radius of a particle (from the manifest's particle_radius)",
        update=_refresh)
    # runtime information, written by the loader
    loaded_frame: bpy.props.IntProperty(name="Loaded cache frame", default=0,
                                        description="Cache frame in the mesh (0: none)")
    loaded_count: bpy.props.IntProperty(name="Loaded points", default=0)
    status: bpy.props.StringProperty(name="Status", default="")


class FlipBakeSettings(bpy.types.PropertyGroup):
    scene_path: bpy.props.StringProperty(name="Scene file", subtype="FILE_PATH",
                                         description="flip scene description (scene.json)",
                                         options=PATH_OPTIONS)
    output_dir: bpy.props.StringProperty(name="Output folder", subtype="DIR_PATH",
                                         description="Cache folder the bake writes (overwritten)",
                                         options=PATH_OPTIONS)
    frames: bpy.props.IntProperty(name="Frames", default=0, min=0,
                                  description="Number of frames to bake (0: as the scene says)")


_classes = (FlipCacheSettings, FlipBakeSettings)


def register():
    for c in _classes:
        bpy.utils.register_class(c)
    bpy.types.Object.flip_cache = bpy.props.PointerProperty(type=FlipCacheSettings)
    bpy.types.Scene.flip_bake = bpy.props.PointerProperty(type=FlipBakeSettings)


def unregister():
    del bpy.types.Scene.flip_bake
    del bpy.types.Object.flip_cache
    for c in reversed(_classes):
        bpy.utils.unregister_class(c)
