"""The probebake panel in Properties > World."""

import bpy

from . import blender_scene, operators


class WORLD_PT_probebake(bpy.types.Panel):
    bl_label = "probebake"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "world"

    @classmethod
    def poll(cls, context):
        return context.world is not None

    def draw(self, context):
        layout = self.layout
        world = context.world
        s = world.probebake

        node = blender_scene.environment_node(world)
        row = layout.row()
        if node is None:
            row.label(text="No Environment Texture in this world", icon="ERROR")
        else:
            row.label(text="Probe: " + node.image.name, icon="IMAGE_DATA")

        layout.prop(s, "spec_source", expand=True)
        if s.spec_source == "PRESET":
            layout.prop(s, "preset")
        elif s.spec_source == "FILE":
            layout.prop(s, "spec_file")
        else:
            materials, skipped = blender_scene.scene_materials(context.scene)
            box = layout.box()
            for m in materials:
                text = "range 0..1 (texture)" if m.textured else ", ".join(
                    "%g" % v for v in m.values)
                box.label(text="%s: roughness %s" % (m.name, text), icon="MATERIAL")
            if skipped:
                box.label(text="No Principled BSDF: " + ", ".join(skipped), icon="INFO")
            if not materials:
                box.label(text="No material with a Principled BSDF", icon="ERROR")
            col = layout.column(align=True)
            col.prop(s, "scene_form")
            col.prop(s, "diffuse")
            if s.diffuse == "sh":
                col.prop(s, "sh_order")
            col.prop(s, "error_budget")
            col.prop(s, "memory_budget_bytes")
            col.prop(s, "preview")
            if s.preview:
                col.prop(s, "preview_sphere_size")
                col.prop(s, "preview_truth_face_size")
            layout.operator("probebake.write_spec", icon="FILE_TICK")
        col = layout.column(align=True)
        col.prop(s, "face_size")
        col.prop(s, "pixel")

        running = operators.active_session(world) is not None
        row = layout.row(align=True)
        row.scale_y = 1.4
        sub = row.row(align=True)
        sub.enabled = not running
        sub.operator("probebake.rebake", icon="FILE_REFRESH")
        sub = row.row(align=True)
        sub.enabled = running
        sub.operator("probebake.cancel", icon="CANCEL")

        if running or s.state != "idle":
            col = layout.column()
            sub = col.row()
            sub.enabled = False
            sub.prop(s, "progress", text=s.status_text or s.state)
            if s.form_used:
                col.label(text="Spec form: " + s.form_used)
        if s.last_error and s.state in ("failed", "cancelled"):
            box = layout.box()
            for i, line in enumerate(_wrap(s.last_error, 60)):
                box.label(text=line, icon="ERROR" if i == 0 else "BLANK1")
        if s.notes:
            for line in _wrap(s.notes, 60):
                layout.label(text=line, icon="INFO")

        if s.state == "done" and s.manifest_path:
            shown = bpy.path.relpath(s.manifest_path) if bpy.data.filepath else s.manifest_path
            layout.label(text="Manifest: " + shown, icon="TEXT")
        if len(s.outputs):
            box = layout.box()
            for item in s.outputs:
                row = box.row()
                row.label(text="%s: %s" % (item.role, item.file))
                if item.image is not None:
                    op = row.operator("probebake.show_image", text="", icon="HIDE_OFF")
                    op.image_name = item.image.name
        if s.preview_image is not None:
            s.preview_image.preview_ensure()
            layout.template_icon(icon_value=s.preview_image.preview.icon_id, scale=8.0)


def _wrap(text, width):
    words, lines, line = text.split(), [], ""
    for w in words:
        if line and len(line) + 1 + len(w) > width:
            lines.append(line)
            line = w
        else:
            line = (line + " " + w) if line else w
    if line:
        lines.append(line)
    return lines or [""]


def register():
    bpy.utils.register_class(WORLD_PT_probebake)


def unregister():
    bpy.utils.unregister_class(WORLD_PT_probebake)

