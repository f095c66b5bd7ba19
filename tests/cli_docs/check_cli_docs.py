#!/usr/bin/env python3
"""The generated shell completions and man pages of probebake and probebaked (build/share/, written
by `BIN completion bash|zsh` and `BIN man`; contract/command_docs.h):

  - bash sources each completion, `complete -p BIN` names its function, and the function completes
    a subcommand from its prefix, an option of a subcommand from its prefix, a file name as an
    option's value and an option after a flag;
  - zsh (when installed) loads each completion function, which offers the subcommands with their
    descriptions and a subcommand's options to zsh's _describe / _arguments;
  - groff renders each man page with every warning on (-ww) and reports none; man -l renders it;
  - every option and subcommand the program's own --help lists appears in its man page, and the
    man page's EXIT STATUS lists the codes the --help epilogue lists.

usage: check_cli_docs.py BUILD_DIR
"""
import os
import re
import shutil
import subprocess
import sys

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL: " + what)


def run(argv, **kw):
    return subprocess.run(argv, capture_output=True, text=True, **kw)


def help_text(binary, *sub):
    r = run([binary, *sub, "--help"])
    check(r.returncode == 0, "%s %s --help exits 0" % (binary, " ".join(sub)))
    return r.stdout


def subcommands(help_out):
    """The names under "Subcommands:" in CLI11's help."""
    names, inside = [], False
    for line in help_out.splitlines():
        if line.lower().startswith("subcommands:"):
            inside = True
            continue
        if inside:
            m = re.match(r"^  (\S+)", line)
            if m:
                names.append(m.group(1))
            elif line.strip() and not line.startswith(" "):
                inside = False
    return names


def options(help_out):
    return sorted(set(re.findall(r"(?<![\w-])(--[a-z][a-z0-9-]*)", help_out)))


def bash_complete(script, name, words):
    """COMPREPLY of the completion function for the command line `words` (the last one is being
    completed)."""
    line = " ".join(words)
    prog = (
        'source "$1"\n'
        'complete -p %s || exit 3\n'
        'fn=$(complete -p %s | sed -E "s/.*-F ([^ ]+).*/\\1/")\n'
        'COMP_WORDS=(%s); COMP_CWORD=%d; COMP_LINE=%s; COMP_POINT=${#COMP_LINE}\n'
        '"$fn" %s "${COMP_WORDS[COMP_CWORD]}" "${COMP_WORDS[COMP_CWORD-1]}"\n'
        'printf "%%s\\n" "${COMPREPLY[@]}"\n'
        % (name, name, " ".join("'%s'" % w for w in words), len(words) - 1, "'%s'" % line, name))
    r = run(["bash", "--norc", "--noprofile", "-c", prog, "bash", script])
    check(r.returncode == 0, "bash runs the completion of %s (%s)" % (name, r.stderr.strip()))
    return r.stdout.split("\n")[1:] if r.returncode == 0 else []


def zsh_complete(script, name, words):
    """What the zsh completion function hands to _describe / _arguments for `words`."""
    prog = (
        '_describe() { local a="$2"; print -l -- "DESCRIBE" "${(@P)a}" }\n'
        '_arguments() { print -l -- "ARGUMENTS" "$@" }\n'
        '_files() { }\n'
        'source "$1"\n'  # defines _NAME and runs it once with no words: harmless
        'words=(%s); CURRENT=%d\n'
        '_%s\n' % (" ".join("'%s'" % w for w in words), len(words), name))
    r = run(["zsh", "-f", "-c", prog, "zsh", script])
    check(r.returncode == 0, "zsh runs the completion of %s (%s)" % (name, r.stderr.strip()))
    return r.stdout


def main(build):
    share = os.path.join(build, "share")
    bins = {"probebake": os.path.join(build, "client/cli/probebake"),
            "probebaked": os.path.join(build, "server/probebaked")}
    for name, binary in bins.items():
        top = help_text(binary)
        subs = subcommands(top)
        check(len(subs) >= 5, "%s --help lists its subcommands: %s" % (name, subs))
        check("completion" not in subs and "man" not in subs,
              "%s: the generators are hidden from --help" % name)
        sub_opts = {s: options(help_text(binary, s)) for s in subs}

        # bash
        bash = os.path.join(share, "bash-completion/completions", name)
        check(os.path.isfile(bash), bash + " exists")
        first = subs[0]
        got = bash_complete(bash, name, [name, first[:2]])
        check(first in got, "bash completes %s from %r: %s" % (first, first[:2], got))
        got = bash_complete(bash, name, [name, ""])
        check(set(subs) <= set(got), "bash offers every subcommand of %s: %s" % (name, got))
        opt = [o for o in sub_opts["bake"] if o not in ("--help",)][0]
        got = bash_complete(bash, name, [name, "bake", opt[:4]])
        check(opt in got, "bash completes %s bake %s from %r: %s" % (name, opt, opt[:4], got))
        got = bash_complete(bash, name, [name, "bake", "--"])
        check(set(sub_opts["bake"]) <= set(got),
              "bash offers every option of %s bake: missing %s"
              % (name, sorted(set(sub_opts["bake"]) - set(got))))

        # An option's value is a file name; a flag takes none, so options follow it.
        got = bash_complete(bash, name, [name, "bake", "--out", "/us"])
        check("/usr" in got, "bash completes a file after %s bake --out: %s" % (name, got))
        got = bash_complete(bash, name, [name, "bake", "--quiet", "--ou"])
        check("--out" in got, "bash completes an option after the flag --quiet: %s" % got)

        # The values of a choice (CLI11's IsMember), for an option and for a positional.
        if name == "probebake":
            presets = run([binary, "presets"]).stdout.split()
            for words in ([name, "bake", "--preset", ""], [name, "presets", ""]):
                got = bash_complete(bash, name, words)
                check("default" in got and "ue4" in got and "default" in presets,
                      "bash completes the preset names after %s: %s" % (" ".join(words), got))
        else:
            got = bash_complete(bash, name, [name, "cache", ""])
            check({"stats", "ls", "verify", "gc"} <= set(got) and "/usr" not in got,
                  "bash completes the actions of probebaked cache: %s" % got)

        # zsh
        zsh = os.path.join(share, "zsh/site-functions", "_" + name)
        check(os.path.isfile(zsh), zsh + " exists")
        if shutil.which("zsh"):
            out = zsh_complete(zsh, name, [name, ""])
            check(out.startswith("DESCRIBE") or "\nDESCRIBE" in out, "zsh: _describe is called")
            for s in subs:
                check(re.search(r"^%s:" % re.escape(s), out, re.M) is not None,
                      "zsh offers %s %s" % (name, s))
            out = zsh_complete(zsh, name, [name, "bake", "--"])
            for o in sub_opts["bake"]:
                check(re.search(r"^%s\[" % re.escape(o), out, re.M) is not None,
                      "zsh offers %s bake %s" % (name, o))
        else:
            print("zsh is not installed (Debian: zsh): the zsh completion is only checked to exist")

        # man
        page = os.path.join(share, "man/man1", name + ".1")
        check(os.path.isfile(page), page + " exists")
        r = run(["groff", "-man", "-ww", "-z", "-Tutf8", page])
        check(r.returncode == 0 and r.stderr == "", "groff renders %s without warnings: %s"
              % (page, r.stderr))
        rendered = run(["man", "-l", page], env=dict(os.environ, MANWIDTH="100", MAN_KEEP_FORMATTING="",
                                                      MANPAGER="cat", PAGER="cat")).stdout
        # man's hyphenation and formatting aside: the source names every option as \-\-name.
        src = open(page).read().replace("\\-", "-")
        check(name in rendered, "man -l renders " + page)
        for s in subs:
            check(re.search(r"^\.SS %s$" % re.escape(s), src, re.M) is not None,
                  "%s.1 has a section for %s" % (name, s))
            for o in sub_opts[s]:
                check(o in src, "%s.1 names %s %s" % (name, s, o))
        for o in options(top):
            check(o in src, "%s.1 names %s" % (name, o))
        # SYNOPSIS: an optional positional in brackets, a required option given.
        synopsis = src.split(".SH SYNOPSIS", 1)[-1].split(".SH DESCRIPTION", 1)[0]
        check(re.search(r"^\.B %s bake\n.*\[\\fIprobe\\fR\]" % name, synopsis, re.M) is not None,
              "%s.1 SYNOPSIS shows bake's probe as optional" % name)
        check(re.search(r"^\.B %s validate\n\\fB--spec\\fR" % name, synopsis, re.M) is not None,
              "%s.1 SYNOPSIS shows validate's required --spec" % name)
        codes = re.findall(r"^  (\d+)  ", top, re.M)
        check(len(codes) == 10, "%s --help lists 10 exit codes: %s" % (name, codes))
        exit_section = src.split(".SH EXIT STATUS", 1)[-1]
        for c in codes:
            check(re.search(r"^\.B %s$" % c, exit_section, re.M) is not None,
                  "%s.1 EXIT STATUS lists %s" % (name, c))
    if failures:
        print("%d failure(s)" % len(failures))
        return 1
    print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
