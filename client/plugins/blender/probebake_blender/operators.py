"""Rebake and Cancel.

Rebake starts `probebake bake --json` as a subprocess (core.BakeSession) and returns at once: a
window-manager timer calls BakeSession.step() ten times a second from the modal handler, which
only drains the reader threads' queues, so the UI never blocks. Without a window (blender -b, or a
script calling the operator with EXEC_DEFAULT) execute() runs the same steps in a loop.
"""

import atexit
import json
import os

import bpy

from . import blender_scene, core, preferences

TIMER_SECONDS = 0.1

# The running session of each world (by world name): Python objects cannot live in Blender
# properties, and a Cancel click must find the session its Rebake started.
_sessions = {}


def active_session(world):
    s = _sessions.get(world.name) if world is not None else None
    return s if s is not None and not s.finished else None


def last_session(world):
    """The world's latest session, running or ended (scripts and tests read its events)."""
    return _sessions.get(world.name) if world is not None else None


def _options(settings):
    return {"face_size": settings.face_size, "diffuse": settings.diffuse,
            "sh_order": settings.sh_order, "pixel": settings.pixel,
            "error_budget": settings.error_budget,
            "memory_budget_bytes": settings.memory_budget_bytes, "preview": settings.preview,
            "preview_sphere_size": settings.preview_sphere_size,
            "preview_truth_face_size": settings.preview_truth_face_size}


def derive_specs(scene, settings):
    """[(form, spec)] the scene gives, in the order they are tried (settings.scene_form)."""
    materials, _ = blender_scene.scene_materials(scene)
    options = _options(settings)
    forms = {"AUTO": [core.FORM_SCENE, core.FORM_LEVELS], "SCENE": [core.FORM_SCENE],
             "LEVELS": [core.FORM_LEVELS]}[settings.scene_form]
    build = {core.FORM_SCENE: core.build_scene_spec, core.FORM_LEVELS: core.build_levels_spec}
    return [(form, build[form](materials, options)) for form in forms]


def _read_spec(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as e:
        raise blender_scene.SceneError("cannot read the spec %s: %s" % (path, e.strerror))
    except ValueError as e:
        raise blender_scene.SceneError("the spec %s is not JSON: %s" % (path, e))


def start_session(context, world):
    """Validates the scene and starts a bake of `world`. Raises SceneError or ValueError with a
    message for the user; returns the running core.BakeSession."""
    if world is None:
        raise blender_scene.SceneError("the scene has no world")
    if active_session(world) is not None:
        raise blender_scene.SceneError("world \"%s\" is already baking" % world.name)
    settings = world.probebake
    prefs = preferences.get(context)
    configured = prefs.probebake_path if prefs else ""
    probebake = preferences.resolve_probebake(configured)
    if probebake is None:
        raise blender_scene.SceneError(
            "probebake not found%s: set its path in Preferences > Add-ons > probebake, or put it "
            "on PATH" % ((" at " + configured) if configured else ""))
    server = prefs.server.strip() if prefs else ""
    probe = blender_scene.probe_path(world)
    base = blender_scene.bake_base_dir()
    name = blender_scene.world_dir_name(world)
    out_dir = blender_scene.world_out_dir(world)

    if settings.spec_source == "SCENE":
        specs = derive_specs(context.scene, settings)
    else:
        path = settings.preset if settings.spec_source == "PRESET" else bpy.path.abspath(
            settings.spec_file)
        if not path:
            raise blender_scene.SceneError("choose a spec preset or file")
        specs = [("preset" if settings.spec_source == "PRESET" else "file", _read_spec(path))]
    attempts = []
    for form, spec in specs:
        suffix = "" if form == specs[0][0] else "." + form
        attempts.append((form, spec, os.path.join(base, name + suffix + ".spec.json")))

    session = core.BakeSession(probebake, probe, out_dir, attempts, server=server,
                               env=preferences.cli_environment(prefs))
    _sessions[world.name] = session
    settings.state = "running"
    settings.last_error = ""
    settings.notes = ""
    settings.progress = 0.0
    settings.progress_events = 0
    settings.job_id = ""
    settings.form_used = session.form
    settings.spec_path = session.spec_path
    settings.status_text = session.stage_text
    return session


def sync(settings, session):
    """Copies a session's state into the world's properties (what the panel shows)."""
    settings.state = session.state
    settings.progress = session.progress
    settings.progress_events = session.progress_events
    settings.status_text = session.stage_text
    settings.job_id = session.job_id
    settings.form_used = session.form or ""
    settings.spec_path = session.spec_path or ""
    settings.notes = "; ".join(session.notes)
    if session.state in ("failed", "cancelled"):
        settings.last_error = session.message


def finish(world, session):
    """After the session ended: loads the outputs and the preview, or keeps the error."""
    settings = world.probebake
    sync(settings, session)
    if session.state != "done":
        return
    settings.manifest_path = session.manifest_path
    settings.outputs.clear()
    settings.preview_image = None
    preview = core.preview_file(session.manifest)
    for role, file_name, image in blender_scene.load_outputs(world, session.out_dir,
                                                             session.manifest):
        item = settings.outputs.add()
        item.role = role
        item.file = file_name
        item.image = image
        if file_name == preview and image is not None:
            settings.preview_image = image
    if settings.preview_image is not None:
        blender_scene.show_in_image_editor(settings.preview_image)


def _status_bar(context, text):
    workspace = getattr(context, "workspace", None)
    if workspace is not None:
        try:
            workspace.status_text_set(text)
        except (AttributeError, RuntimeError, TypeError):
            pass


def _redraw(context):
    wm = context.window_manager
    for window in getattr(wm, "windows", []):
        for area in window.screen.areas:
            if area.type in ("PROPERTIES", "IMAGE_EDITOR"):
                area.tag_redraw()


def timer_tick(context, world_name):
    """One tick of the modal timer: steps the world's session, mirrors it into the panel and the
    status bar. "running", "ended" (the session has ended), or "lost" (the world was deleted or
    renamed mid-bake: the bake is cancelled)."""
    world = bpy.data.worlds.get(world_name)
    session = _sessions.get(world_name)
    if world is None or session is None:
        if session is not None:
            session.cancel()
            session.wait(timeout=core.BakeSession.CANCEL_GRACE_SECONDS)
        return "lost"
    done = session.step()
    sync(world.probebake, session)
    _status_bar(context, "probebake: %s %s (%d%%)" % (
        world_name, session.stage_text, round(100 * session.progress)))
    _redraw(context)
    return "ended" if done else "running"


class PROBEBAKE_OT_rebake(bpy.types.Operator):
    bl_idname = "probebake.rebake"
    bl_label = "Rebake"
    bl_description = "Bake the world's environment texture with probebake (runs in the background)"

    _timer = None
    _world_name = ""

    @classmethod
    def poll(cls, context):
        world = context.scene.world if context.scene else None
        return world is not None and active_session(world) is None

    def _start(self, context):
        world = context.scene.world
        try:
            session = start_session(context, world)
        except (blender_scene.SceneError, ValueError, OSError) as e:
            message = str(e)
            if isinstance(e, OSError) and e.filename:
                message = "cannot write %s: %s" % (e.filename, e.strerror)
            if world is not None:
                world.probebake.state = "failed"
                world.probebake.last_error = message
            self.report({"ERROR"}, message)
            return None
        self._world_name = world.name
        if session.finished:  # e.g. probebake could not be started
            return self._end(context, world, session)
        return session

    def _end(self, context, world, session):
        finish(world, session)
        _status_bar(context, None)
        if session.state == "done":
            for note in session.notes:
                self.report({"WARNING"}, note)
            self.report({"INFO"}, "probebake: %s baked into %s" % (world.name, session.out_dir))
            return {"FINISHED"}
        if session.state == "cancelled":
            self.report({"WARNING"}, "probebake: %s" % session.message)
        else:
            self.report({"ERROR"}, "probebake: %s" % session.message)
        return {"CANCELLED"}

    def execute(self, context):
        session = self._start(context)
        if not isinstance(session, core.BakeSession):
            return session or {"CANCELLED"}
        session.wait()
        return self._end(context, context.scene.world, session)

    def invoke(self, context, event):
        if context.window is None:
            return self.execute(context)
        session = self._start(context)
        if not isinstance(session, core.BakeSession):
            return session or {"CANCELLED"}
        wm = context.window_manager
        self._timer = wm.event_timer_add(TIMER_SECONDS, window=context.window)
        wm.modal_handler_add(self)
        _status_bar(context, "probebake: %s starting" % self._world_name)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        state = timer_tick(context, self._world_name)
        if state == "running":
            return {"PASS_THROUGH"}
        context.window_manager.event_timer_remove(self._timer)
        world = bpy.data.worlds.get(self._world_name)
        session = _sessions.get(self._world_name)
        if state == "lost" or world is None or session is None:
            _status_bar(context, None)
            return {"CANCELLED"}
        result = self._end(context, world, session)
        _redraw(context)
        return result


class PROBEBAKE_OT_cancel(bpy.types.Operator):
    bl_idname = "probebake.cancel"
    bl_label = "Cancel"
    bl_description = "Cancel the running bake (the job is cancelled on the server; no outputs)"

    @classmethod
    def poll(cls, context):
        world = context.scene.world if context.scene else None
        return active_session(world) is not None

    def execute(self, context):
        session = active_session(context.scene.world)
        if session is not None:
            session.cancel()
            context.scene.world.probebake.status_text = session.stage_text
        return {"FINISHED"}


class PROBEBAKE_OT_write_spec(bpy.types.Operator):
    bl_idname = "probebake.write_spec"
    bl_label = "Write spec"
    bl_description = "Write the spec derived from the scene next to the .blend without baking"

    def execute(self, context):
        world = context.scene.world
        if world is None:
            self.report({"ERROR"}, "the scene has no world")
            return {"CANCELLED"}
        try:
            form, spec = derive_specs(context.scene, world.probebake)[0]
        except ValueError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        path = os.path.join(blender_scene.bake_base_dir(),
                            blender_scene.world_dir_name(world) + ".spec.json")
        core.write_json(path, spec)
        world.probebake.spec_path = path
        self.report({"INFO"}, "probebake: %s spec written to %s" % (form, path))
        return {"FINISHED"}


class PROBEBAKE_OT_show_image(bpy.types.Operator):
    bl_idname = "probebake.show_image"
    bl_label = "Show"
    bl_description = "Show this output in an Image Editor"

    image_name: bpy.props.StringProperty()

    def execute(self, context):
        image = bpy.data.images.get(self.image_name)
        if image is None or not blender_scene.show_in_image_editor(image):
            self.report({"WARNING"}, "open an Image Editor to see %s" % self.image_name)
        return {"FINISHED"}


_CLASSES = (PROBEBAKE_OT_rebake, PROBEBAKE_OT_cancel, PROBEBAKE_OT_write_spec,
            PROBEBAKE_OT_show_image)


def cancel_all():
    """Cancels every running bake (the CLI cancels its job; nothing is written) and forgets the
    sessions: on unregister, before another .blend is loaded (Blender drops the modal handlers
    then), and when Blender exits."""
    for session in list(_sessions.values()):
        session.cancel()
    for session in list(_sessions.values()):
        session.wait(timeout=core.BakeSession.CANCEL_GRACE_SECONDS)
    _sessions.clear()


@bpy.app.handlers.persistent
def _on_load_pre(*_args):
    cancel_all()


def register():
    for c in _CLASSES:
        bpy.utils.register_class(c)
    bpy.app.handlers.load_pre.append(_on_load_pre)
    atexit.register(cancel_all)


def unregister():
    atexit.unregister(cancel_all)
    if _on_load_pre in bpy.app.handlers.load_pre:
        bpy.app.handlers.load_pre.remove(_on_load_pre)
    cancel_all()
    for c in reversed(_CLASSES):
        bpy.utils.unregister_class(c)
