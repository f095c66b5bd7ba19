"""probebake for Blender: rebakes the world's light probe through the probebake service.

The add-on drives the `probebake` command line (client/cli/README.md) as a subprocess and reads its
`--json` events; it never links or imports the engine. See client/plugins/blender/README.md.
"""

bl_info = {
    "name": "probebake",
    "author": "probebake project",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Properties > World > probebake",
    "description": "Bake image-based lighting (irradiance, SH, GGX levels) from the world's "
                   "environment texture with the probebake service",
    "category": "Lighting",
}

if "bpy" in locals():
    import importlib

    importlib.reload(core)  # noqa: F821
    importlib.reload(blender_scene)  # noqa: F821
    importlib.reload(preferences)  # noqa: F821
    importlib.reload(properties)  # noqa: F821
    importlib.reload(operators)  # noqa: F821
    importlib.reload(panel)  # noqa: F821
else:
    from . import core, blender_scene, preferences, properties, operators, panel  # noqa: F401

import bpy  # noqa: E402,F401

_MODULES = (preferences, properties, operators, panel)


def register():
    for m in _MODULES:
        m.register()


def unregister():
    for m in reversed(_MODULES):
        m.unregister()
