"""Enable the FLIP add-on in a headless Blender, then let Blender's own arguments render.

    blender -b scene.blend --python blender_addon/headless.py -o //render/frame_#### -a

Blender runs arguments in order: it loads scene.blend, runs this script (which
enables the add-on when it is not enabled yet, so its frame handler is
registered and the current frame is loaded), then renders the animation with
`-a` (or one frame with `-f N`): the handler loads each frame's cache before
it is rendered.  Not needed when the add-on is installed and enabled in the
saved preferences, nor for objects that use the Geometry Nodes loading mode.
"""

import importlib
import os
import sys

import addon_utils
import bpy


def enable():
    if hasattr(bpy.types.Object, "flip_cache"):
        return "already enabled"
    for name in ("bl_ext.user_default.flip_fluid", "flip_fluid"):
        try:
            mod = addon_utils.enable(name, default_set=False, handle_error=lambda exc: None)
        except Exception:
            mod = None
        if mod is not None and hasattr(bpy.types.Object, "flip_cache"):
            return name
    # not installed: register the add-on folder this script lives in
    here = os.path.dirname(os.path.abspath(__file__))
    parent, name = os.path.split(here)
    if parent not in sys.path:
        sys.path.insert(0, parent)
    mod = importlib.import_module(name)
    mod.register()
    return here


print("flip: add-on:", enable(), flush=True)
