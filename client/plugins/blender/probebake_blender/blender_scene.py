"""What the add-on reads from and writes into the .blend: the world's probe image, the materials'
roughness, the presets, where a world's bake lives, and the outputs as Blender images."""

import glob
import os
import tempfile

import bpy

from . import core

# Formats Blender's image loader reads (other outputs, e.g. KTX2, stay files on disk).
LOADABLE = (".exr", ".hdr", ".png", ".jpg", ".jpeg", ".tif", ".tiff", ".tga", ".dds")


class SceneError(Exception):
    """A problem with the scene the user can fix (shown in the panel, never a traceback)."""


def _upstream_nodes(socket, seen):
    for link in socket.links:
        node = link.from_node
        if node.name in seen:
            continue
        seen.add(node.name)
        yield node
        for inp in node.inputs:
            yield from _upstream_nodes(inp, seen)


def environment_node(world):
    """The Environment Texture that feeds the world output's Surface (else any one with an
    image), or None."""
    if world is None or not world.use_nodes or world.node_tree is None:
        return None
    nodes = world.node_tree.nodes
    for out in (n for n in nodes if n.type == "OUTPUT_WORLD"):
        surface = out.inputs.get("Surface")
        if surface is None:
            continue
        for node in _upstream_nodes(surface, set()):
            if node.type == "TEX_ENVIRONMENT" and node.image is not None:
                return node
    for node in nodes:
        if node.type == "TEX_ENVIRONMENT" and node.image is not None:
            return node
    return None


def bake_base_dir():
    """//probebake next to the .blend; an unsaved file uses Blender's temporary folder."""
    if bpy.data.filepath:
        return bpy.path.abspath("//probebake")
    return os.path.join(bpy.app.tempdir or tempfile.gettempdir(), "probebake")


def world_dir_name(world):
    return bpy.path.clean_name(world.name)


def world_out_dir(world):
    """The world's output folder, //probebake/<world>/ (manifest.json and the files it names)."""
    return os.path.join(bake_base_dir(), world_dir_name(world))


def probe_path(world):
    """The probe file of the world's environment texture. A packed image is written out beside
    the bake folder first. Raises SceneError with what to fix."""
    node = environment_node(world)
    if node is None:
        raise SceneError("world \"%s\" has no Environment Texture with an image (add one and link "
                         "it to the Background)" % (world.name if world else "?"))
    image = node.image
    if image.packed_file is not None:
        ext = os.path.splitext(image.filepath)[1] or ".exr"
        path = os.path.join(bake_base_dir(), world_dir_name(world) + ".probe" + ext)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "wb") as f:
            f.write(image.packed_file.data)
        return path
    if image.source != "FILE":
        raise SceneError("image \"%s\" is a %s image; the probe must be an image file (OpenEXR or "
                         "Radiance HDR)" % (image.name, image.source.lower()))
    path = os.path.normpath(bpy.path.abspath(image.filepath, library=image.library))
    if not os.path.isfile(path):
        raise SceneError("the probe file of image \"%s\" does not exist: %s" % (image.name, path))
    return path


def scene_materials(scene):
    """The roughness of every material used by the scene's objects that has a Principled BSDF,
    sorted by name; (materials, names of materials skipped because they have none)."""
    mats = {}
    for obj in scene.objects:
        for slot in getattr(obj, "material_slots", []):
            if slot.material is not None:
                mats[slot.material.name] = slot.material
    out, skipped = [], []
    for name in sorted(mats):
        mat = mats[name]
        values, textured, found = [], False, False
        if mat.use_nodes and mat.node_tree is not None:
            for node in mat.node_tree.nodes:
                if node.type != "BSDF_PRINCIPLED":
                    continue
                found = True
                rough = node.inputs["Roughness"]
                if rough.is_linked:
                    textured = True
                else:
                    values.append(rough.default_value)
        if found:
            out.append(core.MaterialRoughness(name, values, textured))
        else:
            skipped.append(name)
    return out, skipped


def preset_dirs():
    """Presets shipped in the add-on (presets/, filled by make_zip.py), and the repository's
    examples/ when the add-on runs from a checkout."""
    here = os.path.dirname(os.path.realpath(__file__))
    dirs = [os.path.join(here, "presets"),
            os.path.normpath(os.path.join(here, "..", "..", "..", "..", "examples"))]
    return [d for d in dirs if os.path.isdir(d)]


def preset_files():
    seen, out = set(), []
    for d in preset_dirs():
        for path in sorted(glob.glob(os.path.join(d, "*.json"))):
            name = os.path.basename(path)
            if name not in seen:
                seen.add(name)
                out.append(path)
    return out


def image_name(world, file_name):
    return "probebake:%s:%s" % (world.name, file_name)


def load_outputs(world, out_dir, manifest):
    """Loads every output Blender can read as an image (an existing one is reloaded, so a rebake
    updates the images in place); [(role, file name, image or None)]."""
    loaded = []
    for role, name in core.manifest_files(manifest):
        path = os.path.join(out_dir, name)
        image = None
        if os.path.splitext(name)[1].lower() in LOADABLE and os.path.isfile(path):
            stored = bpy.path.relpath(path) if bpy.data.filepath else path
            key = image_name(world, name)
            image = bpy.data.images.get(key)
            if image is None:
                image = bpy.data.images.load(path, check_existing=False)
                image.name = key
            else:
                image.filepath = stored
                image.reload()
            image.filepath = stored
            image["probebake_role"] = role
        loaded.append((role, name, image))
    return loaded


def show_in_image_editor(image):
    """Shows an image in the first Image Editor of the current screen (if there is a screen)."""
    wm = bpy.context.window_manager
    for window in getattr(wm, "windows", []):
        for area in window.screen.areas:
            if area.type == "IMAGE_EDITOR":
                area.spaces.active.image = image
                return True
    return False
