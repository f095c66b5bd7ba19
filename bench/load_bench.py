#!/usr/bin/env python3
"""Load benchmark of the daemon: many clients at once, latency percentiles and peak memory.

Starts `probebaked serve` on 127.0.0.1 (port 0) with one bearer token per client, and has CLIENTS
clients (threads, each running `probebake bake` one request after another) bake REQUESTS distinct
jobs each (--no-cache, distinct specs: every request is a real bake). Client 0 is a farm batch of
heavy jobs (float64 reference levels, seconds each); the others are artists' short rebakes. Two
daemon configurations run in the same invocation, so the figures are ratios on one machine:

  baseline   one bake slot, first come first served (max_jobs_per_client 0)
  default    the daemon's defaults (two slots, fair queueing per client)

Reported per configuration: p50 / p99 / max latency of the short requests (submission to outputs
written), the heavy client's mean, the wall time of the whole load, and the daemon's peak RSS
(VmHWM). Usage:
  bench/load_bench.py [--build build] [--clients 16] [--requests 4] [--probe tests/data/sunset.exr]
"""
import argparse
import json
import os
import statistics
import subprocess
import tempfile
import threading
import time


def percentile(values, p):
    s = sorted(values)
    k = max(0, min(len(s) - 1, int(round(p / 100.0 * (len(s) - 1)))))
    return s[k]


def vm_hwm(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
    return 0


def run_config(name, flags, args, work):
    tokens = ["client%02d %s" % (i, "token-%02d-0123456789abcdef" % i) for i in range(args.clients)]
    token_file = os.path.join(work, "tokens.txt")
    with open(token_file, "w") as f:
        f.write("\n".join(tokens) + "\n")
    ready = os.path.join(work, name + ".ready.json")
    log = open(os.path.join(work, name + ".log"), "w")
    daemon = subprocess.Popen(
        [os.path.join(args.build, "server/probebaked"), "serve", "--listen", "127.0.0.1:0",
         "--ready-file", ready, "--auth-tokens-file", token_file, "--max-queued-jobs", "64"]
        + flags, stdout=log, stderr=log)
    try:
        for _ in range(400):
            if os.path.exists(ready):
                break
            time.sleep(0.05)
        with open(ready) as f:
            address = json.load(f)["listen"][0]
        short, heavy, failures = [], [], []
        lock = threading.Lock()

        def client(i):
            for r in range(args.requests):
                if i == 0:
                    spec = {"input": {"face_size": 128},
                            "specular": {"lobe": "ggx", "profile": "reference",
                                         "levels": [{"roughness": 0.3 + 0.01 * r, "size": 64}]}}
                else:
                    spec = {"input": {"face_size": 128}, "irradiance": {"size": 16},
                            "specular": {"lobe": "ggx", "levels": [
                                {"roughness": 0.2 + 0.001 * (i * args.requests + r), "size": 32}]}}
                path = os.path.join(work, "%s-%d-%d.json" % (name, i, r))
                with open(path, "w") as f:
                    json.dump(spec, f)
                env = dict(os.environ, PROBEBAKE_TOKEN="token-%02d-0123456789abcdef" % i)
                t0 = time.monotonic()
                p = subprocess.run(
                    [os.path.join(args.build, "client/cli/probebake"), "bake", args.probe, "--spec",
                     path, "--out", os.path.join(work, "%s-out-%d-%d" % (name, i, r)), "--server",
                     address, "--no-cache", "--quiet"], env=env, capture_output=True, text=True)
                seconds = time.monotonic() - t0
                with lock:
                    if p.returncode != 0:
                        failures.append(p.stderr.strip())
                    (heavy if i == 0 else short).append(seconds)

        t0 = time.monotonic()
        threads = [threading.Thread(target=client, args=(i,)) for i in range(args.clients)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        wall = time.monotonic() - t0
        rss = vm_hwm(daemon.pid)
    finally:
        daemon.terminate()
        daemon.wait(timeout=60)
        log.close()
    return {"name": name, "short_p50": statistics.median(short), "short_p99": percentile(short, 99),
            "short_max": max(short), "heavy_mean": statistics.mean(heavy), "wall": wall,
            "peak_rss_mib": rss / 2**20, "requests": len(short) + len(heavy),
            "failures": failures}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--build", default=os.path.join(here, "..", "build"))
    ap.add_argument("--clients", type=int, default=16)
    ap.add_argument("--requests", type=int, default=4)
    ap.add_argument("--probe", default=os.path.join(here, "..", "tests", "data", "sunset.exr"))
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="pb-load-") as work:
        results = [run_config("baseline", ["--max-concurrent-bakes", "1",
                                           "--max-jobs-per-client", "0"], args, work),
                   run_config("default", [], args, work)]
    base = results[0]
    print("%d clients x %d requests (client 0: heavy reference jobs; the others short rebakes)"
          % (args.clients, args.requests))
    print("%-9s %9s %9s %9s %10s %8s %9s  %s" % ("config", "p50 s", "p99 s", "max s",
                                                 "heavy s", "wall s", "RSS MiB", "p99 / baseline"))
    for r in results:
        print("%-9s %9.2f %9.2f %9.2f %10.2f %8.1f %9.0f  %.2f%s" % (
            r["name"], r["short_p50"], r["short_p99"], r["short_max"], r["heavy_mean"], r["wall"],
            r["peak_rss_mib"], r["short_p99"] / base["short_p99"],
            ("  FAILURES: %d (%s)" % (len(r["failures"]), r["failures"][0])) if r["failures"]
            else ""))


if __name__ == "__main__":
    main()
