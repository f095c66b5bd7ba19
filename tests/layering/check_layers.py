#!/usr/bin/env python3
"""Checks the include structure of the code against the engine's layer table.

The table is the one server/engine/CMakeLists.txt declares (written to the build tree as
engine_layers.txt, one `layer:dep;dep` line a layer). Fails, naming file and line, on:
  - an engine file outside a layer folder;
  - an include of another layer's header that the file's layer does not depend on (directly or
    through its dependencies);
  - an include of network or service code (gRPC, protobuf, server/service, server/cache) in the
    engine, or of server code in the client;
  - an OpenCL API call or OpenCL header outside server/engine/opencl/;
  - a cycle of includes between modules (a module is foo.h with foo.cpp) anywhere in server/.

`--self-test` plants one violation of each kind in a copy of the tree and checks that each is
reported, so the check itself is known to fail when it should.
"""
import argparse
import os
import re
import shutil
import sys
import tempfile

INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')
# An OpenCL API call (clSetKernelArg(...), clEnqueueNDRangeKernel(...)) or its header.
CL_CALL = re.compile(r'(?<![A-Za-z0-9_:.>])cl[A-Z][A-Za-z0-9]*\s*\(')
CL_HEADER = re.compile(r'^(CL/|OpenCL/)')
NETWORK = re.compile(r'^(grpc|grpcpp|google/protobuf|probebake/v1/|service/|cache/|prometheus)')
SOURCE_EXT = ('.h', '.cpp', '.hpp', '.cc')


def strip_comments(text):
    text = re.sub(r'/\*.*?\*/', lambda m: '\n' * m.group(0).count('\n'), text, flags=re.S)
    return re.sub(r'//[^\n]*', '', text)


def read_layers(path):
    layers = {}
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            name, _, deps = line.partition(':')
            layers[name] = [d for d in deps.split(';') if d]
    return layers


def closure(layers, name, seen=None):
    seen = set() if seen is None else seen
    for d in layers.get(name, []):
        if d not in seen:
            seen.add(d)
            closure(layers, d, seen)
    return seen


def sources(root):
    for dirpath, _, files in os.walk(root):
        for f in sorted(files):
            if f.endswith(SOURCE_EXT):
                yield os.path.join(dirpath, f)


def includes(path):
    with open(path, encoding='utf-8', errors='replace') as f:
        for n, line in enumerate(f, 1):
            m = INCLUDE.match(line)
            if m:
                yield n, m.group(1), m.group(2)


def find_cycles(graph):
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def check(repo, layers):
    errors = []
    server = os.path.join(repo, 'server')
    engine = os.path.join(server, 'engine')
    allowed = {name: closure(layers, name) | {name} for name in layers}

    for path in sources(engine):
        rel = os.path.relpath(path, engine)
        parts = rel.split(os.sep)
        if len(parts) < 2 or parts[0] not in layers:
            errors.append(f'server/engine/{rel}: not in a layer folder ({", ".join(layers)})')
            continue
        layer = parts[0]
        with open(path, encoding='utf-8', errors='replace') as f:
            code = strip_comments(f.read())
        if layer != 'opencl':
            for n, line in enumerate(code.split('\n'), 1):
                if CL_CALL.search(line):
                    errors.append(f'server/engine/{rel}:{n}: OpenCL API call outside '
                                  f'server/engine/opencl/: {line.strip()}')
        for n, kind, inc in includes(path):
            if inc.startswith('contract/') and not (layer == 'base' and inc == 'contract/sha256.h'):
                errors.append(f'server/engine/{rel}:{n}: the engine uses the contract library '
                              f'only for SHA-256, in base/: {inc}')
            if NETWORK.match(inc):
                errors.append(f'server/engine/{rel}:{n}: the engine includes network or '
                              f'service code: {inc}')
            if CL_HEADER.match(inc) and layer != 'opencl':
                errors.append(f'server/engine/{rel}:{n}: OpenCL header outside '
                              f'server/engine/opencl/: {inc}')
            if kind == '"' and inc.startswith('engine/'):
                target = inc.split('/')
                if len(target) < 3 or target[1] not in layers:
                    errors.append(f'server/engine/{rel}:{n}: {inc} is not in a layer folder')
                elif target[1] not in allowed[layer]:
                    errors.append(f'server/engine/{rel}:{n}: layer "{layer}" may not include '
                                  f'{inc} (layer "{target[1]}"); it may use '
                                  f'{", ".join(sorted(allowed[layer]))}')

    client = os.path.join(repo, 'client')
    for path in sources(client):
        for n, kind, inc in includes(path):
            if kind == '"' and re.match(r'^(engine|service|cache)/', inc):
                errors.append(f'{os.path.relpath(path, repo)}:{n}: the client includes server '
                              f'code: {inc}')

    # Module graph of server/: foo.h and foo.cpp are one module, named by its path without
    # extension relative to server/.
    graph = {}
    for path in sources(server):
        rel = os.path.relpath(path, server)
        module = os.path.splitext(rel)[0]
        graph.setdefault(module, set())
        for _, kind, inc in includes(path):
            if kind != '"':
                continue
            target = os.path.splitext(inc)[0]
            if target != module and os.path.exists(os.path.join(server, inc)):
                graph[module].add(target)
    for comp in find_cycles(graph):
        errors.append('include cycle between modules: ' + ' <-> '.join(comp))
    return errors


def self_test(repo, layers):
    plants = [
        ('layer', 'server/engine/math/sh.cpp', '#include "engine/pipeline/bake.h"\n',
         'layer "math" may not include engine/pipeline/bake.h'),
        ('cycle', 'server/engine/base/errors.h', '#include "engine/base/output_files.h"\n',
         'include cycle between modules'),
        ('opencl', 'server/engine/cubemap/cubemap.cpp', 'static void F() { clFinish(0); }\n',
         'OpenCL API call outside'),
        ('network', 'server/engine/job/job.cpp', '#include <grpcpp/grpcpp.h>\n',
         'includes network or service code'),
        ('client', 'client/cli/main.cpp', '#include "engine/pipeline/bake.h"\n',
         'the client includes server code'),
    ]
    failures = 0
    for kind, rel, text, expect in plants:
        with tempfile.TemporaryDirectory() as tmp:
            for top in ('server', 'client'):
                shutil.copytree(os.path.join(repo, top), os.path.join(tmp, top),
                                ignore=shutil.ignore_patterns('*.py', '*.glsl', '*.hlsl'))
            target = os.path.join(tmp, rel)
            with open(target) as f:
                body = f.read()
            # errors.h including output_files.h closes a loop with output_files.cpp, which
            # includes errors.h; the other plants are single bad includes.
            with open(target, 'w') as f:
                f.write(text + body)
            errors = check(tmp, layers)
            hit = [e for e in errors if expect in e]
            if hit:
                print(f'self-test {kind}: reported as expected: {hit[0]}')
            else:
                failures += 1
                print(f'self-test {kind}: NOT reported (errors: {errors})')
    return failures


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--repo', required=True)
    ap.add_argument('--layers', required=True, help='engine_layers.txt from the build tree')
    ap.add_argument('--self-test', action='store_true')
    args = ap.parse_args()
    layers = read_layers(args.layers)
    if not layers:
        print(f'{args.layers}: no layers', file=sys.stderr)
        return 2
    if args.self_test:
        clean = check(args.repo, layers)
        if clean:
            print('the tree itself has violations; fix them first:\n  ' + '\n  '.join(clean))
            return 1
        failures = self_test(args.repo, layers)
        print(f'{5 - failures} passed, {failures} failed')
        return 1 if failures else 0
    errors = check(args.repo, layers)
    for e in errors:
        print(e)
    print(f'{len(layers)} layers checked: {len(errors)} violation(s)')
    return 1 if errors else 0


if __name__ == '__main__':
    sys.exit(main())
