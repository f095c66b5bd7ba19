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
    # Credentials for a shared daemon (README, "Authentication and TLS"). They reach the CLI
    # through its environment ($PROBEBAKE_TOKEN, ...), never its command line, so the token is not
    # in the process list. Empty: the CLI's own environment and client config file decide.
    token: bpy.props.StringProperty(
        name="Token",
        description="Bearer token of your team on the server ($PROBEBAKE_TOKEN)",
        subtype="PASSWORD",
        default="")
    ca_file: bpy.props.StringProperty(
        name="CA file",
        description="CA bundle (PEM) that signed the server's certificate: use TLS ($PROBEBAKE_CA)",
        subtype="FILE_PATH",
        default="")
    cert_file: bpy.props.StringProperty(
        name="Client certificate",
        description="Client certificate (PEM) for mutual TLS ($PROBEBAKE_CERT)",
        subtype="FILE_PATH",
        default="")
    key_file: bpy.props.StringProperty(
        name="Client key",
        description="Key (PEM) of the client certificate ($PROBEBAKE_KEY)",
        subtype="FILE_PATH",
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
        layout.prop(self, "token")
        layout.prop(self, "ca_file")
        layout.prop(self, "cert_file")
        layout.prop(self, "key_file")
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


def cli_environment(prefs, base=None):
    """The environment the CLI runs with: `base` (default os.environ) with the credentials the
    preferences set."""
    env = dict(os.environ if base is None else base)
    if prefs is None:
        return env
    for name, value in (("PROBEBAKE_TOKEN", prefs.token.strip()),
                        ("PROBEBAKE_CA", prefs.ca_file), ("PROBEBAKE_CERT", prefs.cert_file),
                        ("PROBEBAKE_KEY", prefs.key_file)):
        if value:
            env[name] = bpy.path.abspath(value) if name != "PROBEBAKE_TOKEN" else value
    return env


def get(context=None):
    context = context or bpy.context
    addon = context.preferences.addons.get(ADDON_ID)
    return addon.preferences if addon else None


def register():
    bpy.utils.register_class(ProbebakePreferences)


def unregister():
    bpy.utils.unregister_class(ProbebakePreferences)
