"""The Blender add-on in real headless Blender, against a real daemon.

  blender -b --factory-startup --python-exit-code 1 --python tests/blender/test_addon.py -- \
      --probebake BUILD/client/cli/probebake --probebaked BUILD/server/probebaked \
      --probe tests/data/sunset.exr --addon client/plugins/blender/probebake_blender \
      [--form AUTO|SCENE|LEVELS] [--bake-only] [--zip Z --quick]

It enables the add-on from the repository (a scripts folder whose addons/ links to the package;
with --zip it installs the built zip instead, through Blender's own add-on installer), builds a
scene (a world whose Environment Texture is the probe, three materials of roughness 0.1, 0.45 and
0.8), starts `probebaked serve` on a unix socket in a private folder, and checks:
  1. the derived spec holds the three roughness values (scene form and levels form);
  2. Rebake writes //probebake/<world>/manifest.json next to the saved .blend, every output the
     manifest names exists with the SHA-256 of the job's Done event and nothing else is there,
     the outputs are Blender images of the manifest's sizes, the preview (--preview) is loaded
     and shown, and progress events arrived;
  3. Cancel mid-bake: the CLI exits 5, the job is cancelled on the server (probebake status),
     and no output folder exists;
  4. an unreachable server, a bad probe and a wrong CLI path end in an error message in the
     panel's state, not in a Python exception; opening another .blend mid-bake cancels it;
  5. the preset list holds examples/default.json, and the bpy-free helpers of core.py behave on
     inputs this scene does not produce (thinning to 16 levels, texture-driven roughness, the
     scene-unknown fallback test, CLI error lines, manifest file lists).
--form picks the derived spec's form: LEVELS (explicit GGX levels, which every daemon takes),
SCENE (the "scene" section, planned by the daemon; the manifest's "scene" record is checked) or
AUTO (scene, falling back to levels when the CLI or daemon does not know "scene"). --bake-only
stops after check 2; --quick (for the zip) stops before the daemon is started.

How the modal loop is driven without a window: in -b there is no window (no event loop, no
timers), so the Rebake operator runs execute(), which calls the same BakeSession.step() the modal
timer calls ten times a second in the UI. The cancel check starts the session the way invoke()
does (operators.start_session), then calls operators.timer_tick(), the function modal() runs on
each timer event, and presses Cancel through the Cancel operator (bpy.ops) between ticks.
"""

import argparse
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import traceback

import addon_utils
import bpy

ROUGHNESS = {"Glossy": 0.1, "Satin": 0.45, "Rough": 0.8}

# Six 64-texel GGX levels with the float64 reference profile: seconds on two cores, so a cancel
# sent after the first progress event arrives mid-bake (tests/integration/harness.h, kSlowSpec).
SLOW_SPEC = {
    "input": {"face_size": 64},
    "specular": {"lobe": "ggx", "profile": "reference",
                 "levels": [{"roughness": r, "size": 64} for r in (0.4, 0.5, 0.6, 0.7, 0.8, 0.9)]},
}


class _Quick(Exception):
    """Ends a --quick run after the checks that need no daemon."""


class Checks:
    def __init__(self):
        self.failures = []
        self.count = 0

    def expect(self, cond, what):
        self.count += 1
        print(("ok     " if cond else "FAILED ") + what, flush=True)
        if not cond:
            self.failures.append(what)
        return cond


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="test_addon.py")
    p.add_argument("--probebake", required=True)
    p.add_argument("--probebaked", required=True)
    p.add_argument("--probe", required=True)
    p.add_argument("--addon", required=True, help="the probebake_blender package folder")
    p.add_argument("--zip", default="", help="install this zip instead of the folder")
    p.add_argument("--form", default="AUTO", choices=["AUTO", "SCENE", "LEVELS"])
    p.add_argument("--preview", action="store_true",
                   help="ask for the preview sphere grid (small: 16-pixel spheres, 16-texel truth)")
    p.add_argument("--bake-only", action="store_true",
                   help="the bake check only (no cancel, unreachable or bad-probe checks)")
    p.add_argument("--quick", action="store_true",
                   help="install, enable, presets and derived spec only (no daemon, no bake)")
    return p.parse_args(argv)


def enable_addon(args, tmp):
    scripts = os.path.join(tmp, "scripts")
    addons = os.path.join(scripts, "addons")
    os.makedirs(addons)
    bpy.context.preferences.filepaths.script_directory = scripts
    bpy.utils.refresh_script_paths()
    if args.zip:
        result = bpy.ops.preferences.addon_install(filepath=os.path.abspath(args.zip),
                                                   target="PREFS")
        if result != {"FINISHED"}:
            raise RuntimeError("addon_install failed: %s" % result)
    else:
        os.symlink(os.path.abspath(args.addon), os.path.join(addons, "probebake_blender"))
    mod = addon_utils.enable("probebake_blender", default_set=True, handle_error=None)
    if mod is None:
        raise RuntimeError("the add-on did not enable")
    return mod


def start_daemon(args, tmp):
    folder = os.path.join(tmp, "d")
    os.makedirs(folder, mode=0o700)
    sock = os.path.join(folder, "probebaked.sock")
    ready = os.path.join(folder, "ready.json")
    log = open(os.path.join(folder, "probebaked.log"), "w")
    proc = subprocess.Popen(
        [args.probebaked, "serve", "--listen", "unix:" + sock, "--ready-file", ready],
        stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    until = time.monotonic() + 30
    while not os.path.exists(ready):
        if proc.poll() is not None or time.monotonic() > until:
            raise RuntimeError("probebaked did not start: see %s" % log.name)
        time.sleep(0.05)
    return proc, "unix:" + sock, log


def stop_daemon(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


def make_world(name, probe):
    world = bpy.data.worlds.new(name)
    world.use_nodes = True
    nodes = world.node_tree.nodes
    env = nodes.new("ShaderNodeTexEnvironment")
    env.image = bpy.data.images.load(probe, check_existing=True)
    background = nodes["Background"]
    world.node_tree.links.new(env.outputs["Color"], background.inputs["Color"])
    return world


def make_scene(probe):
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    for mat in list(bpy.data.materials):
        bpy.data.materials.remove(mat)
    scene = bpy.context.scene
    for i, (name, rough) in enumerate(sorted(ROUGHNESS.items())):
        mesh = bpy.data.meshes.new(name)
        mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
        obj = bpy.data.objects.new(name, mesh)
        obj.location.x = 2.0 * i
        scene.collection.objects.link(obj)
        mat = bpy.data.materials.new(name)
        mat.use_nodes = True
        mat.node_tree.nodes["Principled BSDF"].inputs["Roughness"].default_value = rough
        obj.data.materials.append(mat)
    # A material without a Principled BSDF is skipped, not an error.
    mesh = bpy.data.meshes.new("Lamp")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    lamp = bpy.data.objects.new("Lamp", mesh)
    scene.collection.objects.link(lamp)
    emit = bpy.data.materials.new("Emitter")
    emit.use_nodes = True
    tree = emit.node_tree
    tree.nodes.remove(tree.nodes["Principled BSDF"])
    emission = tree.nodes.new("ShaderNodeEmission")
    tree.links.new(emission.outputs["Emission"], tree.nodes["Material Output"].inputs["Surface"])
    lamp.data.materials.append(emit)
    scene.world = make_world("Studio", probe)
    return scene


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def run_operator_rebake():
    """Runs the Rebake operator as a script or the UI would; (result, exception text)."""
    try:
        return bpy.ops.probebake.rebake(), ""
    except RuntimeError as e:
        # bpy.ops turns an operator's ERROR report into RuntimeError for its Python caller; in
        # the UI the same report is shown in the status bar. The report must be the CLI's clean
        # message, never a traceback of the add-on.
        return {"CANCELLED"}, str(e)


def check_core(c, core):
    """The bpy-free helpers on inputs the scene above does not produce."""
    many = [i / 19 for i in range(20)]
    picked = core.reduce_levels(many)
    c.expect(len(picked) == core.MAX_LEVELS and picked[0] == 0.0 and picked[-1] == 1.0
             and picked == sorted(set(picked)),
             "20 roughness values thin to 16 levels keeping 0 and 1: %s" % picked)
    textured = core.MaterialRoughness("Textured", [0.3], textured=True)
    c.expect(textured.scene_entry() == {"name": "Textured", "lobe": "ggx",
                                        "roughness_range": {"min": 0.0, "max": 1.0}},
             "a texture-driven roughness becomes roughness_range 0..1")
    c.expect(core.scene_rejected("INVALID_ARGUMENT: s.json: spec: scene: Cannot find field.")
             and not core.scene_rejected("scene.materials[0].roughness: 1.5 is outside [0, 1]"),
             "only an unknown scene field triggers the levels fallback")
    c.expect(core.cli_error_message("probebake: job-1 started\nprobebake: error [UNAVAILABLE]: "
                                    "cannot reach\n") == "[UNAVAILABLE]: cannot reach",
             "the CLI's error line is kept without its prefix")
    manifest = {"irradiance": {"file": "irradiance.exr"}, "sh": {"order": 3},
                "specular": {"levels": [{"file": "specular_0.exr"}, {"file": "specular_1.exr"}]},
                "preview": {"files": {"render": {"exr": "preview.exr", "png": "preview.png"},
                                      "sheet": "preview_sheet.png"}},
                "luts": [{"model": "ggx_dfg", "file": "lut.exr", "header": "lut.h"}]}
    c.expect(core.manifest_files(manifest) == [("irradiance", "irradiance.exr"),
                                               ("specular_0", "specular_0.exr"),
                                               ("specular_1", "specular_1.exr"),
                                               ("preview_render_exr", "preview.exr"),
                                               ("preview_render_png", "preview.png"),
                                               ("preview_sheet", "preview_sheet.png"),
                                               ("luts_ggx_dfg", "lut.exr"),
                                               ("luts_ggx_dfg_header", "lut.h")]
             and core.preview_file(manifest) == "preview_sheet.png",
             "manifest_files lists every named file with its role: %s"
             % core.manifest_files(manifest))


class _Layout:
    """Stands in for a UILayout in -b (no window draws panels): records what the panel draws and
    checks every property name against the RNA of its data and every operator id against
    bpy.ops, so a typo in panel.py fails here rather than in an artist's UI."""

    def __init__(self, log):
        self.log = log
        self.enabled = True
        self.scale_y = 1.0

    def _child(self, *args, **kwargs):
        return _Layout(self.log)

    row = column = box = split = _child

    def prop(self, data, name, **kwargs):
        if name not in data.bl_rna.properties:
            raise AttributeError("panel draws unknown property %s.%s" % (type(data).__name__, name))
        self.log.append(("prop", name))

    def operator(self, idname, **kwargs):
        category, op = idname.split(".")
        getattr(getattr(bpy.ops, category), op).idname()  # raises for an unknown operator
        self.log.append(("operator", idname))
        return type("OpProps", (), {})()

    def label(self, text="", **kwargs):
        self.log.append(("label", text))

    def template_icon(self, **kwargs):
        self.log.append(("icon", kwargs.get("icon_value")))


def check_panel(c, scene, when):
    """Draws the World panel into _Layout; the labels it drew."""
    from probebake_blender import panel
    log = []
    fake = type("Ctx", (), {"world": scene.world, "scene": scene})()
    try:
        panel.WORLD_PT_probebake.draw(type("P", (), {"layout": _Layout(log)})(), fake)
        ok, err = True, ""
    except Exception as e:  # noqa: BLE001 - any failure of the draw code is the finding
        ok, err = False, "%s: %s" % (type(e).__name__, e)
    c.expect(ok, "the World panel draws %s %s" % (when, err))
    return [text for kind, text in log if kind == "label"]


def check_missing_cli(c, scene, prefs):
    saved = prefs.probebake_path
    prefs.probebake_path = "/nonexistent/probebake"
    result, exc = run_operator_rebake()
    prefs.probebake_path = saved
    s = scene.world.probebake
    c.expect(result == {"CANCELLED"} and "probebake not found at /nonexistent/probebake"
             in s.last_error and "Traceback" not in exc,
             "a wrong probebake path: a message naming the preference: %s" % s.last_error)


def check_derived_spec(c, scene, core, operators):
    settings = scene.world.probebake
    chosen = settings.scene_form
    specs = {}
    for form in ("SCENE", "LEVELS"):
        settings.scene_form = form
        specs.update(operators.derive_specs(scene, settings))
    settings.scene_form = chosen
    scene_spec = specs[core.FORM_SCENE]
    mats = {m["name"]: m for m in scene_spec["scene"]["materials"]}
    c.expect(sorted(mats) == sorted(ROUGHNESS),
             "scene spec names the three materials (not the emitter): %s" % sorted(mats))
    c.expect(all(mats[n]["roughness"] == [r] and mats[n]["lobe"] == "ggx"
                 for n, r in ROUGHNESS.items() if n in mats),
             "scene spec roughness values are 0.1, 0.45, 0.8: %s" % scene_spec["scene"])
    c.expect(not any(k in scene_spec for k in ("irradiance", "sh", "specular")),
             "scene spec has no irradiance/sh/specular section")
    levels_spec = specs[core.FORM_LEVELS]
    c.expect([lv["roughness"] for lv in levels_spec["specular"]["levels"]] == [0.1, 0.45, 0.8],
             "levels spec has one GGX level per roughness: %s" % levels_spec["specular"])
    return scene_spec


def check_bake(c, scene, core, operators, tmp):
    world = scene.world
    s = world.probebake
    t0 = time.monotonic()
    result, exc = run_operator_rebake()
    print("bake: %.2f s, form %s, %s" % (time.monotonic() - t0, s.form_used, s.notes), flush=True)
    c.expect(result == {"FINISHED"} and not exc,
             "Rebake finished: %s %s [%s]" % (result, exc, s.last_error))
    session = operators.last_session(world)
    expected_manifest = os.path.join(tmp, "probebake", "Studio", "manifest.json")
    c.expect(os.path.realpath(s.manifest_path) == os.path.realpath(expected_manifest),
             "manifest kept next to the .blend: %s" % s.manifest_path)
    c.expect(s.progress_events > 0 and s.progress == 1.0,
             "progress events arrived (%d), progress %.2f" % (s.progress_events, s.progress))
    kinds = [next((k for k in ("queued", "started", "progress", "done", "failed") if k in ev),
                  "?") for ev in session.events]
    c.expect(kinds[:1] == ["queued"] and "started" in kinds and kinds[-1:] == ["done"],
             "event order queued..started..progress..done: %s" % kinds)
    if not os.path.isfile(expected_manifest):
        return
    with open(expected_manifest, encoding="utf-8") as f:
        manifest = json.load(f)
    done = session.events[-1]["done"]
    digests = {o["path"]: o["digest"] for o in done["outputs"]}
    named = [name for _, name in core.manifest_files(manifest)]
    out_dir = os.path.dirname(expected_manifest)
    c.expect(sorted(os.listdir(out_dir)) == sorted(named + ["manifest.json"]),
             "the folder holds exactly the manifest and its files: %s"
             % sorted(os.listdir(out_dir)))
    c.expect(sorted(digests) == sorted(named + ["manifest.json"]),
             "the Done event lists the same files: %s" % sorted(digests))
    for name in named + ["manifest.json"]:
        path = os.path.join(out_dir, name)
        ok = (os.path.isfile(path) and name in digests and sha256(path) == digests[name]["hash"]
              and os.path.getsize(path) == int(digests[name]["size_bytes"]))
        c.expect(ok, "%s exists with the SHA-256 and size of the Done event" % name)
    levels = manifest.get("specular", {}).get("levels", [])
    c.expect(len(levels) >= 1, "the manifest has specular levels (%d)" % len(levels))
    if s.form_used == core.FORM_LEVELS:
        got = sorted(lv["kernel"]["roughness"] for lv in levels)
        c.expect(got == [0.1, 0.45, 0.8], "levels baked at roughness 0.1, 0.45, 0.8: %s" % got)
    else:
        # The planner's record (manifest "scene", PlanJson in server/engine/planner/plan.cpp): every
        # material value maps onto one level, or a blend of two, of specular.levels.
        planned = manifest.get("scene", {}).get("materials", {})
        c.expect(sorted(planned) == sorted(ROUGHNESS),
                 "the manifest's scene section plans the three materials: %s" % sorted(planned))
        for name, rough in ROUGHNESS.items():
            values = planned.get(name, {}).get("values", [])
            ok = any(abs(v.get("roughness", -1.0) - rough) < 1e-9
                     and all(0 <= i < len(levels) for i in v.get("levels", [v.get("level", -1)]))
                     for v in values)
            c.expect(ok, "%s (roughness %g) maps onto baked levels: %s" % (name, rough, values))
    if s.diffuse == "sh":
        c.expect(manifest.get("sh", {}).get("order") == s.sh_order,
                 "the manifest has SH of order %d" % s.sh_order)
    images = {item.file: item.image for item in s.outputs}
    for i, level in enumerate(levels):
        img = images.get(level["file"])
        size = tuple(img.size) if img is not None else None
        c.expect(size == (level["size"], 6 * level["size"]),
                 "specular level %d loaded as a Blender image of %s (S x 6S, S = %d)"
                 % (i, size, level["size"]))
        if img is not None:
            c.expect(bpy.path.abspath(img.filepath).endswith(os.path.join("Studio", level["file"])),
                     "image %s points at the output file" % img.name)
    preview = core.preview_file(manifest)
    if s.preview:
        c.expect(preview is not None,
                 "the manifest has a preview (files %s)"
                 % sorted(manifest.get("preview", {}).get("files", {})))
    if preview:
        c.expect(s.preview_image is not None and s.preview_image.name.endswith(preview)
                 and tuple(s.preview_image.size)[0] > 0,
                 "the preview %s is loaded and shown (%s)"
                 % (preview, tuple(s.preview_image.size) if s.preview_image else None))
    else:
        print("note: the manifest has no preview section", flush=True)


def check_cancel(c, scene, operators, tmp, probebake, server):
    probe = scene.world.node_tree.nodes["Environment Texture"].image.filepath
    world = make_world("CancelMe", probe)
    scene.world = world
    spec_path = os.path.join(tmp, "slow.json")
    with open(spec_path, "w") as f:
        json.dump(SLOW_SPEC, f)
    world.probebake.spec_source = "FILE"
    world.probebake.spec_file = spec_path
    session = operators.start_session(bpy.context, world)
    c.expect(bpy.ops.probebake.rebake.poll() is False,
             "Rebake is greyed out while the world bakes")
    until = time.monotonic() + 60
    state = "running"
    while (world.probebake.progress_events == 0 and state == "running"
           and time.monotonic() < until):
        time.sleep(0.02)  # the modal timer fires every 0.1 s; faster here
        state = operators.timer_tick(bpy.context, world.name)
    if not c.expect(world.probebake.progress_events > 0 and state == "running"
                    and world.probebake.status_text.startswith("stage "),
                    "the slow bake reported progress in the panel and is running (%s, %.2f, %s)"
                    % (world.probebake.status_text, world.probebake.progress,
                       world.probebake.last_error)):
        session.cancel()
        session.wait(timeout=30)
        return
    c.expect(bpy.ops.probebake.cancel() == {"FINISHED"}, "the Cancel operator ran")
    t0 = time.monotonic()
    until = time.monotonic() + 30
    while state == "running" and time.monotonic() < until:
        time.sleep(0.02)
        state = operators.timer_tick(bpy.context, world.name)
    operators.finish(world, session)
    print("cancel took %.2f s" % (time.monotonic() - t0), flush=True)
    c.expect(session.state == "cancelled" and session.exit_code == 5,
             "cancelled: state %s, exit %s, %s" % (session.state, session.exit_code,
                                                   session.message))
    c.expect(world.probebake.state == "cancelled", "the panel shows cancelled")
    out_dir = os.path.join(tmp, "probebake", "CancelMe")
    leftovers = [n for n in os.listdir(os.path.join(tmp, "probebake"))
                 if n.startswith("CancelMe") and not n.endswith(".spec.json")]
    c.expect(not os.path.exists(out_dir) and not leftovers,
             "no output folder or temporary folder: %s" % leftovers)
    status = subprocess.run([probebake, "status", session.job_id, "--server", server, "--json"],
                            capture_output=True, text=True, timeout=30)
    job = json.loads(status.stdout) if status.returncode == 0 else {}
    failed = job.get("last_event", {}).get("failed", {})
    c.expect(job.get("state") == "JOB_STATE_FAILED" and failed.get("code_name") == "CANCELLED",
             "the server has the job cancelled: %s %s" % (job.get("state"), failed))


def check_load_cancels(c, scene, operators, tmp):
    """Opening another .blend mid-bake (Blender drops modal handlers then) cancels the bake."""
    probe = bpy.data.worlds["Studio"].node_tree.nodes["Environment Texture"].image.filepath
    world = make_world("Reloaded", probe)
    scene.world = world
    world.probebake.spec_source = "FILE"
    world.probebake.spec_file = os.path.join(tmp, "slow.json")  # written by check_cancel
    session = operators.start_session(bpy.context, world)
    until = time.monotonic() + 60
    while session.progress_events == 0 and not session.step() and time.monotonic() < until:
        time.sleep(0.02)
    running = not session.finished
    bpy.ops.wm.open_mainfile(filepath=os.path.join(tmp, "scene.blend"))
    c.expect(running and session.state == "cancelled" and session.exit_code == 5
             and not os.path.exists(os.path.join(tmp, "probebake", "Reloaded")),
             "opening a .blend mid-bake cancels it (was running: %s; %s, exit %s)"
             % (running, session.state, session.exit_code))
    c.expect(not operators._sessions, "and forgets the session")


def check_unreachable(c, scene, prefs, tmp):
    world = make_world("Offline", scene.world.node_tree.nodes["Environment Texture"].image.filepath)
    scene.world = world
    saved = prefs.server
    prefs.server = "unix:" + os.path.join(tmp, "nobody", "probebaked.sock")
    result, exc = run_operator_rebake()
    prefs.server = saved
    s = world.probebake
    c.expect(result == {"CANCELLED"} and s.state == "failed",
             "unreachable server: the operator ends cancelled, state %s" % s.state)
    c.expect("server unreachable" in s.last_error and "cannot reach the server" in s.last_error,
             "unreachable server: the panel's message: %s" % s.last_error)
    c.expect("Traceback" not in exc and ("cannot reach the server" in exc or not exc),
             "unreachable server: a report, not a traceback: %r" % exc)
    c.expect(not os.path.exists(os.path.join(tmp, "probebake", "Offline")),
             "unreachable server: no output folder")


def check_token(c, scene, prefs, tmp, probebaked):
    """A daemon that needs a bearer token on TCP: without the token the bake fails as refused
    credentials (exit 9); with the token in the preferences it goes through."""
    folder = os.path.join(tmp, "auth")
    os.makedirs(folder, mode=0o700)
    token = "blender-team-token-0123456789"
    with open(os.path.join(folder, "tokens.txt"), "w") as f:
        f.write("lookdev %s\n" % token)
    ready = os.path.join(folder, "ready.json")
    log = open(os.path.join(folder, "probebaked.log"), "w")
    proc = subprocess.Popen(
        [probebaked, "serve", "--listen", "127.0.0.1:0", "--ready-file", ready,
         "--auth-tokens-file", os.path.join(folder, "tokens.txt")],
        stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    saved = prefs.server, prefs.token
    try:
        until = time.monotonic() + 30
        while not os.path.exists(ready) and proc.poll() is None and time.monotonic() < until:
            time.sleep(0.05)
        with open(ready) as f:
            prefs.server = json.load(f)["listen"][0]
        world = make_world("Guarded", scene.world.node_tree.nodes["Environment Texture"].image
                           .filepath)
        scene.world = world
        prefs.token = ""
        os.environ.pop("PROBEBAKE_TOKEN", None)
        result, exc = run_operator_rebake()
        c.expect(result == {"CANCELLED"} and world.probebake.state == "failed"
                 and "refused the credentials" in world.probebake.last_error,
                 "no token: the bake fails as refused credentials: %s"
                 % world.probebake.last_error)
        prefs.token = token
        result, exc = run_operator_rebake()
        c.expect(world.probebake.state == "done",
                 "with the token in the preferences the bake goes through (%s: %s)"
                 % (world.probebake.state, world.probebake.last_error))
    finally:
        prefs.server, prefs.token = saved
        stop_daemon(proc)
        log.close()


def check_bad_probe(c, scene, tmp):
    bad = os.path.join(tmp, "broken.exr")
    with open(bad, "wb") as f:
        f.write(b"v/1\x01" + b"\x00" * 64)  # OpenEXR magic, then nothing valid
    world = make_world("Broken", bad)
    scene.world = world
    result, exc = run_operator_rebake()
    s = world.probebake
    c.expect(result == {"CANCELLED"} and s.state == "failed" and "Traceback" not in exc,
             "bad probe: the operator ends cancelled with a report")
    c.expect("invalid spec or probe" in s.last_error and "broken.exr" in s.last_error,
             "bad probe: the message names the file: %s" % s.last_error)


def main():
    args = parse_args()
    c = Checks()
    tmp = tempfile.mkdtemp(prefix="pbb-", dir="/tmp")  # short: unix socket paths <= 107 bytes
    daemon = None
    log = None
    try:
        t0 = time.monotonic()
        enable_addon(args, tmp)
        from probebake_blender import core, operators, preferences
        print("add-on enabled in %.2f s (Blender %s, Python %s)"
              % (time.monotonic() - t0, bpy.app.version_string, sys.version.split()[0]),
              flush=True)
        scene = make_scene(os.path.abspath(args.probe))
        bpy.ops.wm.save_as_mainfile(filepath=os.path.join(tmp, "scene.blend"))
        s = scene.world.probebake
        s.spec_source = "SCENE"
        s.scene_form = args.form
        s.face_size = 16  # small faces: the bake takes well under a second
        s.pixel = "float"
        s.preview = args.preview
        s.preview_sphere_size = 16
        s.preview_truth_face_size = 16
        presets = [os.path.basename(p) for p in
                   __import__("probebake_blender.blender_scene",
                              fromlist=["preset_files"]).preset_files()]
        c.expect("default.json" in presets, "presets list examples/default.json: %s" % presets)
        check_core(c, core)
        labels = check_panel(c, scene, "before a bake")
        c.expect(any("Glossy: roughness 0.1" in t for t in labels)
                 and any("Probe: sunset.exr" in t for t in labels)
                 and any("No Principled BSDF: Emitter" in t for t in labels),
                 "the panel lists the probe, the materials and the skipped one: %s" % labels)
        check_derived_spec(c, scene, core, operators)
        check_missing_cli(c, scene, preferences.get())
        if args.quick:
            c.expect(bpy.ops.probebake.write_spec() == {"FINISHED"} and os.path.isfile(
                os.path.join(tmp, "probebake", "Studio.spec.json")),
                "Write spec puts //probebake/Studio.spec.json next to the .blend")
            raise _Quick()

        prefs = preferences.get()
        daemon, server, log = start_daemon(args, tmp)
        prefs.server = server
        prefs.probebake_path = os.path.abspath(args.probebake)
        print("daemon ready at %s in %.2f s" % (server, time.monotonic() - t0), flush=True)

        check_bake(c, scene, core, operators, tmp)
        print("FORM_USED %s" % s.form_used, flush=True)
        labels = check_panel(c, scene, "after a bake")
        c.expect(any(t.startswith("Manifest: ") for t in labels)
                 and any("specular_0: specular_0.exr" in t for t in labels),
                 "the panel shows the manifest and the outputs: %s" % labels[-6:])
        if args.form != "AUTO":
            c.expect(s.form_used == args.form.lower(),
                     "the bake used the %s form (%s)" % (args.form.lower(), s.form_used))
        if args.bake_only:
            raise _Quick()
        check_cancel(c, scene, operators, tmp, prefs.probebake_path, server)
        check_unreachable(c, scene, prefs, tmp)
        check_token(c, scene, prefs, tmp, os.path.abspath(args.probebaked))
        check_bad_probe(c, scene, tmp)
        check_load_cancels(c, scene, operators, tmp)  # last: it replaces the scene
        rc = stop_daemon(daemon)
        c.expect(rc == 0, "the daemon exits 0 on SIGTERM (%s)" % rc)
        daemon = None
    except _Quick:
        if daemon is not None:
            rc = stop_daemon(daemon)
            c.expect(rc == 0, "the daemon exits 0 on SIGTERM (%s)" % rc)
            daemon = None
    except Exception:
        traceback.print_exc()
        c.failures.append("exception")
    finally:
        if daemon is not None:
            stop_daemon(daemon)
        if c.failures and log is not None:
            log.flush()
            with open(log.name) as f:
                print("--- probebaked log ---\n" + f.read()[-4000:], flush=True)
        if not c.failures:
            shutil.rmtree(tmp, ignore_errors=True)
        else:
            print("kept %s for inspection" % tmp, flush=True)
    print("%d checks, %d failed%s" % (c.count, len(c.failures),
                                      (": " + "; ".join(c.failures)) if c.failures else ""),
          flush=True)
    sys.exit(1 if c.failures else 0)


main()
