"""Add-on preferences: where the `flip` binary is."""

import bpy

ADDON_ID = __package__


class FLIP_AP_preferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_ID

    flip_binary: bpy.props.StringProperty(
        name="flip binary",
        description="Path of the flip engine binary, or a name looked up on PATH",
        default="flip",
        subtype="FILE_PATH",
    )

    def draw(self, context):
        self.layout.prop(self, "flip_binary")


def get_flip_binary(context=None):
    context = context or bpy.context
    addon = context.preferences.addons.get(ADDON_ID)
    if addon is not None and addon.preferences is not None:
        value = addon.preferences.flip_binary.strip()
        if value:
            return bpy.path.abspath(value) if value.startswith("//") else value
    return "flip"


def register():
    bpy.utils.register_class(FLIP_AP_preferences)


def unregister():
    bpy.utils.unregister_class(FLIP_AP_preferences)
