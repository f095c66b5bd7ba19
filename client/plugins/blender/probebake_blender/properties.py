"""Per-world settings and the last bake's state (World.probebake), saved with the .blend."""

import os

import bpy

from . import blender_scene


def _preset_items(self, context):
    items = [(path, os.path.splitext(os.path.basename(path))[0], path)
             for path in blender_scene.preset_files()]
    if not items:
        items = [("", "(no presets found)", "")]
    # Blender keeps the strings of dynamic enum items only while Python holds them.
    _preset_items.cache = items
    return items


class ProbebakeOutput(bpy.types.PropertyGroup):
    role: bpy.props.StringProperty(name="Role")
    file: bpy.props.StringProperty(name="File")
    image: bpy.props.PointerProperty(name="Image", type=bpy.types.Image)


class ProbebakeWorldSettings(bpy.types.PropertyGroup):
    spec_source: bpy.props.EnumProperty(
        name="Spec",
        items=[("SCENE", "From scene", "Derive the spec from the roughness of every material's "
                                       "Principled BSDF"),
               ("PRESET", "Preset", "A spec preset shipped with probebake (examples/)"),
               ("FILE", "File", "A spec JSON file of your own")],
        default="SCENE")
    preset: bpy.props.EnumProperty(name="Preset", items=_preset_items)
    spec_file: bpy.props.StringProperty(name="Spec file", subtype="FILE_PATH")
    scene_form: bpy.props.EnumProperty(
        name="Form",
        items=[("AUTO", "Auto", "The scene section; explicit levels if the server does not know "
                                "it yet"),
               ("SCENE", "Scene section", "The scene section only (the server plans the levels)"),
               ("LEVELS", "Explicit levels", "One GGX level per distinct roughness value")],
        default="AUTO")
    diffuse: bpy.props.EnumProperty(
        name="Diffuse",
        items=[("sh", "SH", "Spherical harmonics"), ("irradiance", "Irradiance map", ""),
               ("none", "None", "")],
        default="sh")
    sh_order: bpy.props.IntProperty(name="SH bands", min=1, max=8, default=3)
    face_size: bpy.props.IntProperty(
        name="Face size", description="Cube face size of the probe (0: derived from the image)",
        min=0, max=8192, default=0)
    pixel: bpy.props.EnumProperty(
        name="Pixel", items=[("half", "Half", ""), ("float", "Float", "")], default="half")
    error_budget: bpy.props.FloatProperty(
        name="Error budget", description="Scene planner's error budget (0: its default)",
        min=0.0, max=1.0, default=0.0, precision=4)
    memory_budget_bytes: bpy.props.IntProperty(
        name="Memory budget", description="Scene planner's memory budget in bytes (0: its default)",
        min=0, default=0)
    preview: bpy.props.BoolProperty(
        name="Preview", description="Also render the preview sphere grid (needs GGX levels and "
                                    "an OpenCL device on the server)", default=False)
    preview_sphere_size: bpy.props.IntProperty(
        name="Sphere size", description="Preview pixels per sphere (0: the server's default)",
        min=0, max=512, default=0)
    preview_truth_face_size: bpy.props.IntProperty(
        name="Truth face size", description="Face size of the preview's brute-force truth, a "
                                            "power of two in 16..512 (0: the server's default)",
        min=0, max=512, default=0)

    # State of the last (or running) bake.
    state: bpy.props.StringProperty(name="State", default="idle")
    status_text: bpy.props.StringProperty(name="Status")
    progress: bpy.props.FloatProperty(name="Progress", min=0.0, max=1.0, subtype="FACTOR")
    progress_events: bpy.props.IntProperty(name="Progress events")
    last_error: bpy.props.StringProperty(name="Error")
    notes: bpy.props.StringProperty(name="Notes")
    job_id: bpy.props.StringProperty(name="Job")
    form_used: bpy.props.StringProperty(name="Spec form used")
    spec_path: bpy.props.StringProperty(name="Spec", subtype="FILE_PATH")
    manifest_path: bpy.props.StringProperty(name="Manifest", subtype="FILE_PATH")
    outputs: bpy.props.CollectionProperty(type=ProbebakeOutput)
    preview_image: bpy.props.PointerProperty(name="Preview", type=bpy.types.Image)


_CLASSES = (ProbebakeOutput, ProbebakeWorldSettings)


def register():
    for c in _CLASSES:
        bpy.utils.register_class(c)
    bpy.types.World.probebake = bpy.props.PointerProperty(type=ProbebakeWorldSettings)


def unregister():
    del bpy.types.World.probebake
    for c in reversed(_CLASSES):
        bpy.utils.unregister_class(c)
