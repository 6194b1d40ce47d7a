"""Settings stored on objects (the imported cache) and on scenes (bake)."""

import bpy

from . import objects
from .io import shot as shot_io

# the engine's whitewater defaults, defined once (io/shot.py: the export omits them)
_WW = shot_io.WHITEWATER_DEFAULTS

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


WHITEWATER_KIND_ITEMS = (
    ("NONE", "None", "Not a whitewater object"),
    ("SPRAY", "Spray", "Spray: diffuse particles flying in the air"),
    ("FOAM", "Foam", "Foam: diffuse particles floating on the liquid surface"),
    ("BUBBLE", "Bubbles", "Bubbles: diffuse particles under the liquid surface"),
)


def _refresh(self, context):
    obj = self.id_data
    if isinstance(obj, bpy.types.Object) and self.is_cache:
        objects.settings_changed(obj, context.scene if context else None)


def _refresh_whitewater(self, context):
    """Show whitewater turned on: a child missing (none made yet) is created."""
    obj = self.id_data
    if isinstance(obj, bpy.types.Object) and self.is_cache:
        objects.settings_changed(obj, context.scene if context else None,
                                 create_whitewater=self.show_whitewater)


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
    show_whitewater: bpy.props.BoolProperty(
        name="Whitewater", default=True,
        description="Show the cache's whitewater (spray, foam, bubbles) in the three child "
                    "objects (off: they are left empty)", update=_refresh_whitewater)
    whitewater_radius: bpy.props.FloatProperty(
        name="Whitewater radius", default=0.005, min=0.0, subtype="DISTANCE", precision=5,
        description="Sphere radius of a whitewater particle (from the manifest's whitewater "
                    "radius)", update=_refresh)
    # set on the three whitewater children (NONE on every other object)
    whitewater_kind: bpy.props.EnumProperty(name="Whitewater type", items=WHITEWATER_KIND_ITEMS,
                                            default="NONE")
    # runtime information, written by the loader
    loaded_frame: bpy.props.IntProperty(name="Loaded cache frame", default=0,
                                        description="Cache frame in the mesh (0: none)")
    loaded_count: bpy.props.IntProperty(name="Loaded points", default=0)
    status: bpy.props.StringProperty(name="Status", default="")


class FlipBakeSettings(bpy.types.PropertyGroup):
    scene_path: bpy.props.StringProperty(name="Scene file", subtype="FILE_PATH",
                                         description="flip scene description (scene.json)",
                                         options=PATH_OPTIONS)
    output_dir: bpy.props.StringProperty(
        name="Output folder", subtype="DIR_PATH", options=PATH_OPTIONS,
        description="Cache folder the bake writes (only the cache's own files are replaced; "
                    "a folder holding other files and no cache is refused)")
    frames: bpy.props.IntProperty(name="Frames", default=0, min=0,
                                  description="Number of frames to bake (0: as the scene says)")


# -- physics roles (the Physics tab) -------------------------------------------
# The identifiers are the scripting interface (obj.flip_physics.role = "LIQUID"):
# keep them stable.
ROLE_ITEMS = (
    ("NONE", "None", "Not part of the FLIP shot", "X", 0),
    ("DOMAIN", "Domain", "The simulation box: its world bounding box; holds the shot's "
     "settings and its cache", "CUBE", 1),
    ("LIQUID", "Liquid", "Liquid at the first frame: the inside of this closed mesh",
     "MOD_FLUIDSIM", 2),
    ("OBSTACLE", "Obstacle", "A static solid: the inside of this closed mesh",
     "MOD_PHYSICS", 3),
    ("INFLOW", "Inflow", "Emits liquid inside this mesh at a discharge (m^3/s)",
     "FORCE_FORCE", 4),
    ("OUTFLOW", "Outflow", "Removes the liquid that enters this mesh (counted as leaving)",
     "TRASH", 5),
)

PPC_ITEMS = (
    ("1", "1", "1 particle per cell (coarse, fast)"),
    ("8", "8", "8 particles per cell (the default)"),
    ("27", "27", "27 particles per cell"),
    ("64", "64", "64 particles per cell (fine, slow)"),
)


def _role_changed(self, context):
    obj = self.id_data
    if not isinstance(obj, bpy.types.Object):
        return
    # helpers (domain, liquid, inflow, outflow) show as wireframes and do not render,
    # as Mantaflow's domain does; obstacles stay as they are
    helper = self.role in ("DOMAIN", "LIQUID", "INFLOW", "OUTFLOW")
    if helper:
        if "flip_display_before" not in obj:
            obj["flip_display_before"] = {"display_type": obj.display_type,
                                          "hide_render": int(obj.hide_render)}
        obj.display_type = "WIRE"
        obj.hide_render = True
    elif "flip_display_before" in obj:
        before = obj["flip_display_before"]
        try:
            obj.display_type = before["display_type"]
            obj.hide_render = bool(before["hide_render"])
        except (TypeError, ValueError, KeyError):
            pass
        del obj["flip_display_before"]


class FlipPhysicsSettings(bpy.types.PropertyGroup):
    role: bpy.props.EnumProperty(name="Type", items=ROLE_ITEMS, default="NONE",
                                 update=_role_changed,
                                 description="What this object is in the FLIP shot")
    # domain
    resolution: bpy.props.IntProperty(
        name="Resolution", default=64, min=2, soft_max=512, max=512,
        description="Cells along the domain's longest side (the other sides get whole cells "
                    "of the same size)")
    cache_dir: bpy.props.StringProperty(
        name="Cache", default="//flip_cache/", subtype="DIR_PATH", options=PATH_OPTIONS,
        description="Folder the bake writes (relative to the .blend when it starts with //). "
                    "Only the cache's own files are ever replaced or freed there")
    particles_per_cell: bpy.props.EnumProperty(name="Particles per cell", items=PPC_ITEMS,
                                               default="8")
    flip_ratio: bpy.props.FloatProperty(
        name="FLIP ratio", default=0.97, min=0.0, max=1.0,
        description="FLIP/PIC blend: 1 pure FLIP (lively, noisy), 0 pure PIC (damped)")
    cfl: bpy.props.FloatProperty(
        name="CFL", default=1.0, min=0.05, max=10.0,
        description="Cells a particle may travel per substep")
    open_x_min: bpy.props.BoolProperty(name="-X", description="Water leaves through the -X face")
    open_x_max: bpy.props.BoolProperty(name="+X", description="Water leaves through the +X face")
    open_y_min: bpy.props.BoolProperty(name="-Y", description="Water leaves through the -Y face")
    open_y_max: bpy.props.BoolProperty(name="+Y", description="Water leaves through the +Y face")
    open_z_min: bpy.props.BoolProperty(name="-Z", description="Water leaves through the -Z face")
    open_z_max: bpy.props.BoolProperty(name="+Z", description="Water leaves through the +Z face")
    use_mesh: bpy.props.BoolProperty(
        name="Mesh", default=False,
        description="Mesh the liquid surface each frame (the result shows the surface)")
    mesh_resolution: bpy.props.FloatProperty(
        name="Mesh resolution", default=2.0, min=0.25, max=16.0,
        description="Surface samples per simulation cell along each axis")
    mesh_smoothing: bpy.props.IntProperty(name="Smoothing", default=2, min=0, max=100,
                                          description="Smoothing passes of the surface")
    use_whitewater: bpy.props.BoolProperty(
        name="Whitewater", default=False,
        description="Simulate whitewater: spray, foam and bubbles made by the liquid's own "
                    "flow (the result gets three child objects showing them)")
    whitewater_max_particles: bpy.props.IntProperty(
        name="Max particles", default=_WW["max_particles"], min=1,
        max=shot_io.WHITEWATER_MAX_PARTICLES, soft_max=10000000,
        description="Whitewater particles alive at once, 48 bytes each (emission is thinned "
                    "evenly in every cell beyond it). Raise it when a violent shot reaches it")
    whitewater_emission_rate: bpy.props.FloatProperty(
        name="Emission rate", default=_WW["emission_rate"], min=0.0, soft_max=1.0e10,
        precision=0,
        description="Particles emitted per m^3 of surface cells per second where every "
                    "potential is at its maximum (at most 8 per cell per substep). Raise it "
                    "for more whitewater wherever the flow is violent: the look scales with "
                    "it, not the physics")
    whitewater_trapped_air_min: bpy.props.FloatProperty(
        name="Trapped air min", default=_WW["trapped_air"][0], min=0.0, soft_max=10.0,
        precision=3, unit="VELOCITY",
        description="Trapped air, m/s: the relative velocity of neighbouring cells closing "
                    "in on or shearing past each other. Below this nothing is emitted for "
                    "it. Lower it for more bubbles and foam in a churning flow")
    whitewater_trapped_air_max: bpy.props.FloatProperty(
        name="Trapped air max", default=_WW["trapped_air"][1], min=0.0, soft_max=10.0,
        precision=3, unit="VELOCITY",
        description="Trapped air, m/s: from this relative velocity up it counts fully "
                    "(above the min). Lower it for more bubbles and foam in a churning flow")
    whitewater_wave_crest_min: bpy.props.FloatProperty(
        name="Wave crest min", default=_WW["wave_crest"][0], min=0.0, soft_max=5.0,
        precision=3,
        description="Wave crest: the surface's convexity where the liquid moves outward "
                    "(0 on a flat surface). Below this nothing is emitted for it. Lower it "
                    "for more spray and foam off crests and jets")
    whitewater_wave_crest_max: bpy.props.FloatProperty(
        name="Wave crest max", default=_WW["wave_crest"][1], min=0.0, soft_max=5.0,
        precision=3,
        description="Wave crest: from this convexity up it counts fully (above the min). "
                    "Lower it for more spray and foam off crests and jets")
    whitewater_kinetic_energy_min: bpy.props.FloatProperty(
        name="Kinetic energy min", default=_WW["kinetic_energy"][0], min=0.0, soft_max=50.0,
        precision=3,
        description="Kinetic energy, J/kg (speed^2 / 2): liquid below it (slower than "
                    "sqrt(2 min) m/s, 1 m/s by default) emits nothing whatever its shape, "
                    "which keeps a resting or slowly sloshing tank clean. Lower it to let "
                    "slow flows foam")
    whitewater_kinetic_energy_max: bpy.props.FloatProperty(
        name="Kinetic energy max", default=_WW["kinetic_energy"][1], min=0.0, soft_max=50.0,
        precision=3,
        description="Kinetic energy, J/kg (speed^2 / 2): from this up it counts fully "
                    "(above the min). Lower it for more whitewater from moderate flows")
    whitewater_lifetime_min: bpy.props.FloatProperty(
        name="Lifetime min", default=_WW["lifetime"][0], min=shot_io.WHITEWATER_MIN_LIFETIME,
        soft_max=10.0, precision=2,
        description="Shortest lifetime, seconds: each particle draws one uniformly between "
                    "min and max and is removed when it runs out. Longer leaves more foam "
                    "lying on the water")
    whitewater_lifetime_max: bpy.props.FloatProperty(
        name="Lifetime max", default=_WW["lifetime"][1], min=shot_io.WHITEWATER_MIN_LIFETIME,
        soft_max=10.0, precision=2,
        description="Longest lifetime, seconds (at least the min). Longer leaves more foam "
                    "lying on the water")
    whitewater_drag: bpy.props.FloatProperty(
        name="Spray drag", default=_WW["drag"], min=0.0, soft_max=10.0, precision=3,
        description="Air drag on spray, 1/s: dv/dt = g - drag v (terminal speed g / drag); "
                    "0 is ballistic. Raise it for spray that slows down and falls sooner")
    whitewater_bubble_drag: bpy.props.FloatProperty(
        name="Bubble drag", default=_WW["bubble_drag"], min=0.0, soft_max=100.0, precision=3,
        description="How fast a bubble takes the liquid's velocity, 1/s. Raise it for "
                    "bubbles carried more tightly by the liquid (rising slower relative to "
                    "it: buoyancy g / bubble drag)")
    whitewater_buoyancy: bpy.props.FloatProperty(
        name="Buoyancy", default=_WW["buoyancy"], min=0.0, soft_max=5.0, precision=3,
        description="A bubble's buoyancy, as a multiple of -gravity: it rises relative to "
                    "the liquid at buoyancy g / bubble drag (0.25 m/s by default). Raise it "
                    "for bubbles that rise faster")
    whitewater_radius: bpy.props.FloatProperty(
        name="Radius", default=_WW["radius"], min=0.0, soft_max=0.05, precision=5,
        subtype="DISTANCE",
        description="Display radius of a whitewater particle, written to the cache "
                    "(0: the engine's default, half the liquid's particle radius). Raise it "
                    "for larger spheres; the simulation is unchanged")
    frames: bpy.props.IntProperty(
        name="Frames", default=0, min=0,
        description="Frames to bake from the scene's start frame (0: the scene's frame range)")
    fps: bpy.props.FloatProperty(
        name="FPS", default=0.0, min=0.0,
        description="Frames per second of the bake (0: the scene's frame rate)")
    checkpoint_every: bpy.props.IntProperty(
        name="Checkpoint every", default=10, min=0,
        description="Frames between resumable checkpoints (0: none, a cancelled bake restarts)")
    allow_other_files: bpy.props.BoolProperty(
        name="Bake beside other files", default=False,
        description="Bake into a folder that holds files of yours and no cache yet (flip bake "
                    "--force: the engine writes the cache beside them and never deletes or "
                    "overwrites them). Off: such a folder is refused")
    result: bpy.props.PointerProperty(
        name="Result", type=bpy.types.Object,
        description="The object showing this domain's cache (made by the first bake)")
    bake_status: bpy.props.StringProperty(name="Last bake", default="",
                                          description="How the last bake, re-mesh or free ended")
    # liquid, inflow
    velocity: bpy.props.FloatVectorProperty(
        name="Velocity", size=3, subtype="VELOCITY", unit="VELOCITY",
        description="Initial velocity of the liquid, or velocity of the emitted liquid (m/s)")
    # inflow
    discharge: bpy.props.FloatProperty(
        name="Discharge", default=0.01, min=0.0, soft_max=10.0, precision=4,
        description="Volume emitted per second, m^3/s (key it for a hydrograph: sampled each "
                    "frame)")
    # obstacle
    manning_n: bpy.props.FloatProperty(
        name="Manning n", default=0.0, min=0.0, max=0.99, precision=3,
        description="Bed roughness the obstacle's surface gives the water on it, s/m^(1/3) "
                    "(0: free slip; 0.012 concrete, 0.03 earth channel)")


_classes = (FlipCacheSettings, FlipBakeSettings, FlipPhysicsSettings)


def register():
    for c in _classes:
        bpy.utils.register_class(c)
    bpy.types.Object.flip_cache = bpy.props.PointerProperty(type=FlipCacheSettings)
    bpy.types.Object.flip_physics = bpy.props.PointerProperty(type=FlipPhysicsSettings)
    bpy.types.Scene.flip_bake = bpy.props.PointerProperty(type=FlipBakeSettings)


def unregister():
    del bpy.types.Scene.flip_bake
    del bpy.types.Object.flip_physics
    del bpy.types.Object.flip_cache
    for c in reversed(_classes):
        bpy.utils.unregister_class(c)
