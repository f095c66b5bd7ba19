"""The editor-independent half of the add-on: spec derivation, the `probebake` subprocess and its
JSON-lines events, and manifest reading. Nothing here imports bpy, so it runs (and is tested) in a
plain Python as well; the Blender half (operators, panel, preferences) only feeds it scene data and
shows what it returns.

The add-on drives the CLI contract of client/cli/README.md and nothing else:
  probebake bake PROBE --spec SPEC.json --out DIR [--server ADDR] --json
stdout carries one JSON object per line (protobuf's JSON mapping of probebake.v1.BakeEvent with
proto field names), a failure ends with an exit event {"exit": {"code", "name", "status",
"message"}}, and the exit code is the table of client/cli/README.md ("Exit codes"). The error
message comes from the exit event; stderr's "probebake: error [CODE]: message" lines are read only
from a CLI too old to send one.
"""

import json
import os
import queue
import signal
import subprocess
import threading
import time

# Exit codes of `probebake` (client/cli/README.md, "Exit codes").
EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_USAGE = 2
EXIT_BAD_INPUT = 3
EXIT_UNAVAILABLE = 4
EXIT_CANCELLED = 5
EXIT_EXHAUSTED = 6
EXIT_IO = 7
EXIT_UNAUTHENTICATED = 9

_EXIT_MEANING = {
    EXIT_INTERNAL: "internal error",
    EXIT_USAGE: "wrong command line",
    EXIT_BAD_INPUT: "invalid spec or probe",
    EXIT_UNAVAILABLE: "server unreachable",
    EXIT_CANCELLED: "cancelled",
    EXIT_EXHAUSTED: "over a limit or the server is busy (retry later)",
    EXIT_IO: "the outputs could not be written",
    EXIT_UNAUTHENTICATED: "the server refused the credentials (set the token, CA or client "
                          "certificate in the add-on preferences)",
}

# The spec forms the add-on can produce from a scene.
FORM_SCENE = "scene"    # the "scene" section (the daemon's planner picks levels and sizes)
FORM_LEVELS = "levels"  # explicit specular levels, one per distinct roughness value

MAX_LEVELS = 16  # specular.levels[] holds 1..16 levels (README, "The job spec")

DIFFUSE_MODES = ("sh", "irradiance", "none")


def _clamp01(v):
    return min(1.0, max(0.0, float(v)))


def _tidy(v):
    """Roughness as the spec gets it: Blender stores float32 (0.45 reads back as
    0.44999998807907104); six decimals are far below any visible roughness step."""
    return round(_clamp01(v), 6)


class MaterialRoughness:
    """The roughness of one material: the constant values of its Principled BSDFs, and whether
    some Roughness input is driven by a texture or node (then its value is unknown: 0..1)."""

    def __init__(self, name, values=(), textured=False):
        self.name = name
        self.values = sorted({_tidy(v) for v in values})
        self.textured = bool(textured)

    def scene_entry(self):
        """The material in the fixed scene JSON form (common brief): a list of values, or a
        range when a texture drives the roughness."""
        entry = {"name": self.name, "lobe": "ggx"}
        if self.textured:
            entry["roughness_range"] = {"min": 0.0, "max": 1.0}
        else:
            entry["roughness"] = list(self.values)
        return entry

    def level_values(self):
        """The roughness values this material needs as explicit levels (a range: its ends)."""
        if self.textured:
            return [0.0, 1.0]
        return list(self.values)


def _input_section(options):
    section = {"layout": "auto"}
    face_size = int(options.get("face_size", 0) or 0)
    if face_size > 0:
        section["face_size"] = face_size
    return section


def build_scene_spec(materials, options=None):
    """The job spec with a "scene" section (fixed form of the common brief): the daemon's planner
    derives irradiance / sh / specular from it, so those sections are absent."""
    options = options or {}
    if not materials:
        raise ValueError("the scene has no material with a Principled BSDF to derive a spec from")
    diffuse = options.get("diffuse", "sh")
    if diffuse not in DIFFUSE_MODES:
        raise ValueError("diffuse must be one of %s, not %r" % (", ".join(DIFFUSE_MODES), diffuse))
    scene = {"materials": [m.scene_entry() for m in materials], "diffuse": diffuse}
    if diffuse == "sh":
        scene["sh_order"] = int(options.get("sh_order", 3))
    if float(options.get("error_budget", 0.0) or 0.0) > 0.0:
        scene["error_budget"] = float(options["error_budget"])
    if int(options.get("memory_budget_bytes", 0) or 0) > 0:
        scene["memory_budget_bytes"] = int(options["memory_budget_bytes"])
    spec = {"input": _input_section(options), "scene": scene}
    if options.get("pixel"):
        spec["pixel"] = options["pixel"]
    _add_preview(spec, options)
    return spec


def _add_preview(spec, options):
    """The optional preview section (a grid of spheres rendered from the outputs next to the
    brute-force truth; PreviewSpec in spec.proto): only the sizes are set, zero = its default."""
    if not options.get("preview"):
        return
    preview = {}
    if int(options.get("preview_sphere_size", 0) or 0) > 0:
        preview["sphere_size"] = int(options["preview_sphere_size"])
    if int(options.get("preview_truth_face_size", 0) or 0) > 0:
        preview["truth_face_size"] = int(options["preview_truth_face_size"])
    spec["preview"] = preview


def reduce_levels(values, limit=MAX_LEVELS):
    """Sorted distinct values, thinned to at most `limit` evenly spaced (by rank) ones that keep
    the smallest and the largest."""
    vals = sorted({_tidy(v) for v in values})
    if len(vals) <= limit:
        return vals
    picks = sorted({round(i * (len(vals) - 1) / (limit - 1)) for i in range(limit)})
    return [vals[i] for i in picks]


def build_levels_spec(materials, options=None):
    """The same request without the scene section: one GGX level per distinct roughness value
    (sizes derived by the daemon from the lobe width, README "Level sizes"), the diffuse term as
    an irradiance map or SH. Works with any daemon that predates the scene planner."""
    options = options or {}
    if not materials:
        raise ValueError("the scene has no material with a Principled BSDF to derive a spec from")
    values = []
    for m in materials:
        values.extend(m.level_values())
    spec = {"input": _input_section(options)}
    diffuse = options.get("diffuse", "sh")
    if diffuse == "sh":
        spec["sh"] = {"order": int(options.get("sh_order", 3))}
    elif diffuse == "irradiance":
        spec["irradiance"] = {"size": int(options.get("irradiance_size", 32))}
    elif diffuse != "none":
        raise ValueError("diffuse must be one of %s, not %r" % (", ".join(DIFFUSE_MODES), diffuse))
    spec["specular"] = {"lobe": "ggx",
                        "levels": [{"roughness": r} for r in reduce_levels(values)]}
    if options.get("pixel"):
        spec["pixel"] = options["pixel"]
    _add_preview(spec, options)
    return spec


def spec_roughness_values(spec):
    """Every roughness value a spec asks for, in either form (used by the panel and the tests)."""
    out = []
    for m in spec.get("scene", {}).get("materials", []):
        out.extend(m.get("roughness", []))
        rng = m.get("roughness_range")
        if rng:
            out.extend([rng.get("min", 0.0), rng.get("max", 1.0)])
    for level in spec.get("specular", {}).get("levels", []):
        if "roughness" in level:
            out.append(level["roughness"])
    return sorted(set(out))


def scene_rejected(message):
    """True when a failure says the "scene" section itself is unknown (a CLI or daemon built
    before the scene planner): protobuf's JSON parser names the field it cannot find."""
    text = message.lower()
    if "scene" not in text:
        return False
    return any(s in text for s in ("cannot find field", "unknown field", "no field",
                                   "not supported", "unimplemented"))


def write_json(path, data):
    """Writes JSON atomically (temporary file in the same folder, then rename)."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    tmp = "%s.tmp-%d" % (path, os.getpid())
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=2, sort_keys=False)
        f.write("\n")
    os.replace(tmp, path)


def bake_command(probebake, probe, spec_path, out_dir, server=""):
    argv = [probebake, "bake", probe, "--spec", spec_path, "--out", out_dir, "--json"]
    if server:
        argv += ["--server", server]
    return argv


def _file_names(node, role, add):
    """Walks a "files" value: a name, a list of names, or an object of them (any depth)."""
    if isinstance(node, str):
        add(role, node)
    elif isinstance(node, list):
        for item in node:
            _file_names(item.get("file") if isinstance(item, dict) else item, role, add)
    elif isinstance(node, dict):
        for key, value in node.items():
            _file_names(value, role + "_" + key, add)


# Keys whose string value names an output file (a LUT's "header" is its C header).
FILE_KEYS = ("file", "header")


def manifest_files(manifest):
    """Every output file the manifest names, in manifest order, as (role, file name). A file is
    a section's "file" (or "header"), each specular level's "file" (role "specular_<i>"), each
    entry of a list section such as "luts" (role "luts_<model>" or "luts_<i>"), or anything under
    a section's "files" (role from the keys, e.g. "preview_render_png" for the preview's
    {"files": {"render": {"png": ...}}})."""
    out = []
    seen = set()

    def add(role, name):
        if isinstance(name, str) and name and name not in seen:
            seen.add(name)
            out.append((role, name))

    def add_entry(role, entry):
        for k in FILE_KEYS:
            add(role if k == "file" else role + "_" + k, entry.get(k))

    for key, section in manifest.items():
        if isinstance(section, list):
            for i, entry in enumerate(section):
                if isinstance(entry, dict):
                    add_entry("%s_%s" % (key, entry.get("model", i)), entry)
            continue
        if not isinstance(section, dict):
            continue
        add_entry(key, section)
        if key == "specular":
            for i, level in enumerate(section.get("levels", [])):
                if isinstance(level, dict):
                    add("specular_%d" % i, level.get("file"))
        if "files" in section:
            _file_names(section["files"], key, add)
    return out


def preview_file(manifest):
    """The preview image to show: the preview section's sheet (render | truth | error), else its
    render, else its "file"; None without a preview section."""
    section = manifest.get("preview")
    if not isinstance(section, dict):
        return None
    files = section.get("files")
    if isinstance(files, dict):
        if isinstance(files.get("sheet"), str):
            return files["sheet"]
        render = files.get("render")
        if isinstance(render, dict):
            for ext in ("png", "exr"):
                if isinstance(render.get(ext), str):
                    return render[ext]
        if isinstance(render, str):
            return render
    if isinstance(section.get("file"), str):
        return section["file"]
    names = [name for _, name in manifest_files({"preview": section})]
    return names[0] if names else None


class BakeProcess:
    """One `probebake bake --json` child. Reader threads move its stdout lines and stderr into
    queues, so poll() never blocks: the Blender timer calls it between redraws."""

    def __init__(self, argv, env=None):
        self.argv = list(argv)
        self._lines = queue.Queue()
        self._stderr = []
        self._stderr_lock = threading.Lock()
        self.returncode = None
        self.proc = subprocess.Popen(
            self.argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, env=env, text=True, encoding="utf-8", errors="replace",
            bufsize=1)
        self._threads = [
            threading.Thread(target=self._read_stdout, daemon=True),
            threading.Thread(target=self._read_stderr, daemon=True),
        ]
        for t in self._threads:
            t.start()

    def _read_stdout(self):
        for line in self.proc.stdout:
            self._lines.put(line)
        self.proc.stdout.close()

    def _read_stderr(self):
        for line in self.proc.stderr:
            with self._stderr_lock:
                self._stderr.append(line)
        self.proc.stderr.close()

    def stderr_text(self):
        with self._stderr_lock:
            return "".join(self._stderr)

    def poll(self):
        """(events parsed since the last call, exit code or None while running). Lines that are
        not JSON objects are ignored."""
        events = []
        while True:
            try:
                line = self._lines.get_nowait()
            except queue.Empty:
                break
            line = line.strip()
            if not line:
                continue
            try:
                ev = json.loads(line)
            except ValueError:
                continue
            if isinstance(ev, dict):
                events.append(ev)
        if self.returncode is None and self.proc.poll() is not None:
            # The exit is final only once both pipes are drained.
            for t in self._threads:
                t.join(timeout=5)
            self.returncode = self.proc.returncode
            more, _ = self.poll()
            events.extend(more)
        return events, self.returncode

    def terminate(self):
        """SIGTERM: the CLI cancels its job on the server (CancelJob) and exits 5."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()


def cli_error_message(stderr_text):
    """The last "probebake: error [...]: ..." line of the CLI's stderr, without the prefix."""
    last = ""
    for line in stderr_text.splitlines():
        line = line.strip()
        if line.startswith("probebake: error"):
            last = line[len("probebake: "):]
        elif line.startswith("probebaked: error") or line.startswith("error:"):
            last = line
    if last.startswith("error "):
        last = last[len("error "):]
    elif last.startswith("error: "):
        last = last[len("error: "):]
    return last


class BakeSession:
    """A rebake from start to end: the attempts (a scene-form spec may be retried in the levels
    form when the CLI or the daemon does not know "scene"), progress, the outcome.

    step() does a bounded amount of work and returns True once the session has ended; the modal
    operator calls it from its timer, the headless test calls it in a loop. States: "running",
    "done", "failed", "cancelled"."""

    # After a SIGTERM the CLI needs one CancelJob round trip; past this it is killed.
    CANCEL_GRACE_SECONDS = 15.0
    # Exit 4 means "retry" (client/cli/README.md): a server that did not answer in time (a busy
    # machine, a daemon still starting or shutting down) gets this many more tries, a second
    # apart. Nothing listening (no socket, connection refused) is reported at once.
    UNAVAILABLE_RETRIES = 2
    RETRY_DELAY_SECONDS = 1.0

    def __init__(self, probebake, probe, out_dir, attempts, server="", env=None):
        """attempts: [(form, spec dict, spec path)], tried in order while the previous one
        failed only because "scene" is unknown."""
        if not attempts:
            raise ValueError("no spec to bake")
        self.probebake = probebake
        self.probe = probe
        self.out_dir = out_dir
        self.server = server
        self.env = env
        self.attempts = list(attempts)
        self.attempt = -1
        self.form = None
        self.spec = None
        self.spec_path = None
        self.state = "running"
        self.message = ""
        self.exit_code = None
        self.job_id = ""
        self.events = []
        self.exit_event = None
        self.progress_events = 0
        self.progress = 0.0
        self.stage_text = "starting"
        self.manifest = None
        self.manifest_path = None
        self.notes = []
        self.process = None
        self._cancel_requested_at = None
        self._retry_at = None
        self.retries_left = self.UNAVAILABLE_RETRIES
        self.started_at = time.monotonic()
        self._start_next()

    # -- attempts ---------------------------------------------------------------------------
    def _start_next(self):
        self.attempt += 1
        self.form, self.spec, self.spec_path = self.attempts[self.attempt]
        write_json(self.spec_path, self.spec)
        self._launch()

    def _launch(self):
        self._retry_at = None
        self.exit_event = None
        argv = bake_command(self.probebake, self.probe, self.spec_path, self.out_dir, self.server)
        try:
            self.process = BakeProcess(argv, env=self.env)
        except OSError as e:
            self.process = None
            self._finish("failed", None,
                         "cannot run probebake (%s): %s; set its path in the add-on preferences"
                         % (self.probebake, e.strerror or e))

    def _finish(self, state, exit_code, message):
        self.state = state
        self.exit_code = exit_code
        self.message = message
        if state == "done":
            self.progress = 1.0
            self.stage_text = "done"
        else:
            self.stage_text = state

    @property
    def finished(self):
        return self.state != "running"

    # -- events -----------------------------------------------------------------------------
    def _on_event(self, ev):
        self.events.append(ev)
        if ev.get("job_id"):
            self.job_id = ev["job_id"]
        if "queued" in ev:
            self.stage_text = "queued (position %s)" % ev["queued"].get("position", 0)
        elif "started" in ev:
            self.stage_text = "started"
        elif "progress" in ev:
            p = ev["progress"]
            count = int(p.get("stage_count", 0) or 0)
            index = int(p.get("stage_index", 0) or 0)
            frac = float(p.get("fraction", 0.0) or 0.0)
            if count > 0:
                self.progress = min(1.0, max(0.0, ((index - 1) + frac) / count))
            self.stage_text = "stage %d/%d %s" % (index, count, p.get("stage", ""))
            self.progress_events += 1
        elif "failed" in ev:
            f = ev["failed"]
            self.message = "[%s] %s" % (f.get("code_name", ""), f.get("message", ""))
        elif "exit" in ev:
            self.exit_event = ev["exit"]

    def step(self):
        if self.finished:
            return True
        if self.process is None:
            return True
        if self._retry_at is not None:
            if self._cancel_requested_at is not None:
                self._finish("cancelled", EXIT_CANCELLED, "cancelled")
                return True
            if time.monotonic() >= self._retry_at:
                self._launch()
            return self.finished
        events, code = self.process.poll()
        for ev in events:
            self._on_event(ev)
        if self._cancel_requested_at is not None and code is None:
            if time.monotonic() - self._cancel_requested_at > self.CANCEL_GRACE_SECONDS:
                self.process.kill()
        if code is None:
            return False
        self._conclude(code)
        return self.finished

    def exit_error(self):
        """The exit event's "[STATUS]: message" (the form cli_error_message gives), or ""."""
        e = self.exit_event
        if not isinstance(e, dict) or not e.get("message"):
            return ""
        return "[%s]: %s" % (e.get("status", ""), e["message"])

    def _conclude(self, code):
        err = (self.exit_error() or cli_error_message(self.process.stderr_text())
               or self.message)
        if self._cancel_requested_at is not None and code != EXIT_OK:
            self._finish("cancelled", code, "cancelled" + (": " + err if err else ""))
            return
        if code == EXIT_OK:
            path = os.path.join(self.out_dir, "manifest.json")
            try:
                with open(path, encoding="utf-8") as f:
                    self.manifest = json.load(f)
            except (OSError, ValueError) as e:
                self._finish("failed", code, "the bake succeeded but %s cannot be read: %s"
                             % (path, e))
                return
            self.manifest_path = path
            self._finish("done", code, "")
            return
        if (code == EXIT_BAD_INPUT and self.form == FORM_SCENE and scene_rejected(err)
                and self.attempt + 1 < len(self.attempts)):
            self.notes.append("the server does not know the scene section (%s); baking explicit "
                              "levels instead" % err)
            self.events = []
            self._start_next()
            return
        if (code == EXIT_UNAVAILABLE and self.retries_left > 0
                and not any(t in err for t in ("No such file", "Connection refused"))):
            self.retries_left -= 1
            self.notes.append("the server did not answer (%s); retried" % err)
            self.stage_text = "server did not answer; retrying"
            self._retry_at = time.monotonic() + self.RETRY_DELAY_SECONDS
            return
        meaning = _EXIT_MEANING.get(code, "exit code %s" % code)
        if code < 0:
            meaning = "probebake was killed by signal %d" % -code
        self._finish("cancelled" if code == EXIT_CANCELLED else "failed", code,
                     "%s: %s" % (meaning, err) if err else meaning)

    def cancel(self):
        """Asks the CLI to cancel: it sends CancelJob and exits 5; no output folder is left."""
        if self.finished or self.process is None:
            return
        if self._cancel_requested_at is None:
            self._cancel_requested_at = time.monotonic()
            self.stage_text = "cancelling"
            if self._retry_at is None:
                self.process.terminate()

    def wait(self, timeout=None, interval=0.05):
        """Steps until the end (for scripts and the operator's blocking execute())."""
        until = None if timeout is None else time.monotonic() + timeout
        while not self.step():
            if until is not None and time.monotonic() > until:
                self.cancel()
                until = None
            time.sleep(interval)
        return self.state
