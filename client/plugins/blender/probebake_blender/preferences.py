"""Add-on preferences: where the server is and which `probebake` to run."""

import os
import shutil

import bpy

ADDON_ID = __package__


class ProbebakePreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_ID

    server: bpy.props.StringProperty(
        name="Server",
        description="HOST:PORT, unix:PATH or a socket path. Empty: the per-user local daemon, "
                    "started on demand by probebake",
        default="")
    probebake_path: bpy.props.StringProperty(
        name="probebake",
        description="Path of the probebake command line. Empty: $PROBEBAKE_CLI, else probebake "
                    "on PATH",
        subtype="FILE_PATH",
        default="")

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "server")
        layout.prop(self, "probebake_path")
        resolved = resolve_probebake(self.probebake_path)
        layout.label(text="Using: " + (resolved or "probebake not found"),
                     icon="CHECKMARK" if resolved else "ERROR")


def resolve_probebake(configured):
    """The probebake executable: the preference, else $PROBEBAKE_CLI, else PATH. None if none
    exists (the session then reports how to set it)."""
    for candidate in (configured, os.environ.get("PROBEBAKE_CLI", "")):
        if candidate:
            path = bpy.path.abspath(candidate)
            return path if os.path.isfile(path) and os.access(path, os.X_OK) else None
    return shutil.which("probebake")


def get(context=None):
    context = context or bpy.context
    addon = context.preferences.addons.get(ADDON_ID)
    return addon.preferences if addon else None


def register():
    bpy.utils.register_class(ProbebakePreferences)


def unregister():
    bpy.utils.unregister_class(ProbebakePreferences)
