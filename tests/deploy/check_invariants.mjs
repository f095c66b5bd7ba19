// What the schemas cannot see: the deploy files agree with each other and with the daemon.
//   - every key of the Kubernetes config and every PROBEBAKED_ variable of the compose file is a
//     config key of `probebaked serve` (server/daemon/serve_config.h);
//   - the HPA's metrics are metrics the daemon exports (server/service/metrics.cpp);
//   - Kubernetes: terminationGracePeriodSeconds > preStop sleep + shutdown_grace_seconds; the
//     liveness window outlasts the termination grace (no kill during a drain); probes, Service
//     ports and NetworkPolicy ports are the ports the config listens on; the memory limit holds
//     max_concurrent_bakes x max_job_bytes + max_upload_buffer_bytes + the engine's base; the
//     CPU request equals threads_per_bake; the config and cache mounts are the paths the config
//     names; the balancer polls the headless daemon Service on the daemons' port; every
//     selector matches a pod template;
//   - compose: stop_grace_period > shutdown_grace_seconds; the balancer's daemons are exactly
//     the daemons' listen addresses; the daemons' Redis is the Redis service's port;
//   - systemd: TimeoutStopSec > shutdown_grace_seconds (the default, the unit sets none);
//   - nginx: grpc_read_timeout > max_job_seconds, client_body_timeout > upload_idle_seconds.
// Usage: node check_invariants.mjs REPO   Exit 0 when all hold, else 1.
import { readFileSync, readdirSync } from 'node:fs';
import { createRequire } from 'node:module';
import { join } from 'node:path';

const repo = process.argv[2];
const require = createRequire(join(repo, 'tests/validators/package.json'));
const YAML = require('yaml');

let failures = 0;
let checks = 0;
function check(ok, what) {
  checks++;
  if (!ok) {
    failures++;
    console.error('FAIL: ' + what);
  }
}
const read = (p) => readFileSync(join(repo, p), 'utf8');

// The daemon's config keys and defaults, from the struct's declarations.
const keys = new Map();
for (const m of read('server/daemon/serve_config.h').matchAll(
  /^\s+(?:std::[\w:<>]+|bool|double)\s+(\w+)(?:\s*=\s*([^;]+))?;/gm)) {
  keys.set(m[1], m[2]);
}
check(keys.has('shutdown_grace_seconds') && keys.has('listen'), 'serve_config.h: no config keys found');
const def = (k) => {
  const v = keys.get(k);
  const shift = /std::int64_t\{(\d+)\}\s*<<\s*(\d+)/.exec(v ?? '');
  return shift ? Number(shift[1]) * 2 ** Number(shift[2]) : Number(v);
};
const metrics = new Set([...read('server/service/metrics.cpp').matchAll(/"(probebake_[a-z_]+)"/g)].map((m) => m[1]));

const quantity = (q) => {
  const m = /^([0-9.]+)([a-zA-Z]*)$/.exec(String(q));
  const unit = { '': 1, m: 1e-3, k: 1e3, M: 1e6, G: 1e9, Ki: 2 ** 10, Mi: 2 ** 20, Gi: 2 ** 30, Ti: 2 ** 40 }[m[2]];
  return Number(m[1]) * unit;
};
const port = (addr) => Number(String(addr).split(':').pop());
const seconds = (d) => {
  let t = 0;
  for (const m of String(d).matchAll(/([0-9.]+)(h|ms|m|s)/g)) t += Number(m[1]) * { h: 3600, m: 60, s: 1, ms: 1e-3 }[m[2]];
  return t;
};

// ---- Kubernetes
const objs = [];
for (const f of readdirSync(join(repo, 'deploy/k8s')).filter((f) => f.endsWith('.yaml'))) {
  for (const d of YAML.parseAllDocuments(read('deploy/k8s/' + f))) {
    const o = d.toJS();
    if (o) objs.push(o);
  }
}
const get = (kind, name) => objs.find((o) => o.kind === kind && o.metadata.name === name);
const cm = get('ConfigMap', 'probebaked-config');
const config = JSON.parse(cm.data['probebaked.json']);
for (const k of Object.keys(config)) check(keys.has(k), `probebaked-config: "${k}" is not a config key of probebaked serve`);
const cfg = (k) => (k in config ? config[k] : def(k));

const dep = get('Deployment', 'probebaked');
const pod = dep.spec.template.spec;
const c = pod.containers.find((x) => x.name === 'probebaked');
const grace = pod.terminationGracePeriodSeconds;
const preStop = c.lifecycle.preStop.sleep?.seconds ?? 0;
check(grace > preStop + cfg('shutdown_grace_seconds'),
  `terminationGracePeriodSeconds ${grace} <= preStop ${preStop} + shutdown_grace_seconds ${cfg('shutdown_grace_seconds')}`);
const live = c.livenessProbe;
check(live.periodSeconds * live.failureThreshold > grace,
  `liveness window ${live.periodSeconds * live.failureThreshold} s <= terminationGracePeriodSeconds ${grace}`);
const grpcPort = port(config.listen[0]);
for (const p of ['startupProbe', 'readinessProbe', 'livenessProbe']) {
  check(c[p].grpc?.port === grpcPort, `${p}: not a gRPC probe on the listen port ${grpcPort}`);
}
check(c.readinessProbe.grpc.service === 'probebake.v1.ProbeBake', 'readinessProbe: service is not probebake.v1.ProbeBake');
const ports = Object.fromEntries(c.ports.map((p) => [p.name, p.containerPort]));
check(ports.grpc === grpcPort, `container port grpc ${ports.grpc} != listen ${grpcPort}`);
check(ports.metrics === port(config.metrics_listen), `container port metrics ${ports.metrics} != metrics_listen`);
const mem = quantity(c.resources.limits.memory);
const need = cfg('max_concurrent_bakes') * cfg('max_job_bytes') + cfg('max_upload_buffer_bytes') + 2 ** 28;
check(mem >= need, `memory limit ${mem} < bakes x max_job_bytes + uploads + base = ${need}`);
check(quantity(c.resources.requests.cpu) === cfg('threads_per_bake'),
  `cpu request ${c.resources.requests.cpu} != threads_per_bake ${cfg('threads_per_bake')}`);
check(JSON.stringify(c.args) === JSON.stringify(['serve', '--config', '/etc/probebake/probebaked.json']),
  `args ${JSON.stringify(c.args)}`);
const mount = (n) => c.volumeMounts.find((v) => v.name === n)?.mountPath;
check(mount('config') === '/etc/probebake', 'config not mounted at /etc/probebake');
check(pod.volumes.find((v) => v.name === 'config')?.configMap?.name === 'probebaked-config', 'config volume');
check(mount('cache') === config.cache_dir, `cache mounted at ${mount('cache')}, cache_dir ${config.cache_dir}`);
const svc = get('Service', 'probebaked');
check(svc.spec.clusterIP === 'None', 'the daemons\' Service is not headless');
for (const p of svc.spec.ports) check(p.targetPort in ports, `Service probebaked: targetPort ${p.targetPort} is no container port`);
const hpa = get('HorizontalPodAutoscaler', 'probebaked');
check(hpa.spec.scaleTargetRef.kind === 'Deployment' && hpa.spec.scaleTargetRef.name === 'probebaked', 'HPA target');
for (const m of hpa.spec.metrics) {
  check(m.type === 'Pods' && metrics.has(m.pods.metric.name), `HPA metric ${m.pods?.metric?.name} is not exported by the daemon`);
}
const rules = YAML.parse(get('ConfigMap', 'probebake-prometheus-adapter-rules').data['config.yaml']).rules;
for (const m of hpa.spec.metrics) {
  check(rules.some((r) => r.name.as === m.pods.metric.name), `no prometheus-adapter rule makes ${m.pods.metric.name}`);
}
const redisSvc = get('Service', 'redis');
check(config.redis === `redis.probebake.svc.cluster.local:${redisSvc.spec.ports[0].port}`, `redis ${config.redis}`);
const redisConf = get('ConfigMap', 'redis-config').data['redis.conf'];
check(/^maxmemory-policy allkeys-lru$/m.test(redisConf) && /^maxmemory \S+$/m.test(redisConf), 'redis.conf: maxmemory / allkeys-lru');
const lb = get('Deployment', 'probebake-lb').spec.template.spec.containers[0];
const env = Object.fromEntries(lb.env.map((e) => [e.name, e.value]));
check(env.PROBEBAKE_DAEMONS === 'probebaked.probebake.svc.cluster.local', `balancer polls ${env.PROBEBAKE_DAEMONS}`);
check(Number(env.PROBEBAKE_DAEMON_PORT) === grpcPort, 'balancer: daemon port');
check(Number(env.PROBEBAKE_LB_LISTEN.split(':').pop()) === lb.ports[0].containerPort, 'balancer: listen port');
// Selectors: every Service, PDB, NetworkPolicy selector matches some pod template (or all pods).
const templates = objs.filter((o) => o.kind === 'Deployment').map((o) => o.spec.template);
const matches = (sel) => templates.filter((t) => Object.entries(sel ?? {}).every(([k, v]) => t.metadata.labels[k] === v));
for (const o of objs) {
  const sel = o.kind === 'Service' ? o.spec.selector
    : o.kind === 'PodDisruptionBudget' || o.kind === 'Deployment' ? o.spec.selector.matchLabels
    : o.kind === 'NetworkPolicy' ? o.spec.podSelector.matchLabels : undefined;
  if (sel === undefined) continue;
  const ts = matches(sel);
  check(ts.length > 0, `${o.kind} ${o.metadata.name}: selector matches no pod template`);
  if (o.kind === 'NetworkPolicy') {
    const cports = ts.flatMap((t) => t.spec.containers.flatMap((x) => x.ports.map((p) => p.containerPort)));
    for (const r of o.spec.ingress ?? []) {
      for (const p of r.ports ?? []) check(cports.includes(p.port), `NetworkPolicy ${o.metadata.name}: port ${p.port} is no port of its pods`);
      for (const f of r.from ?? []) {
        if (f.podSelector && !f.namespaceSelector) check(matches(f.podSelector.matchLabels).length > 0, `NetworkPolicy ${o.metadata.name}: from matches no pod`);
      }
    }
  }
}

// ---- compose
const compose = YAML.parse(read('deploy/compose.yaml'), { merge: true });
const daemons = Object.entries(compose.services).filter(([, s]) => s.image === 'probebake:latest');
check(daemons.length >= 2, 'compose: fewer than two daemons');
const listens = [];
for (const [name, s] of daemons) {
  for (const k of Object.keys(s.environment)) {
    if (!k.startsWith('PROBEBAKED_')) continue;
    const key = k.slice('PROBEBAKED_'.length).toLowerCase();
    check(keys.has(key), `compose ${name}: ${k} is not PROBEBAKED_<a config key>`);
  }
  const sg = Number(s.environment.PROBEBAKED_SHUTDOWN_GRACE_SECONDS ?? def('shutdown_grace_seconds'));
  check(seconds(s.stop_grace_period) > sg, `compose ${name}: stop_grace_period ${s.stop_grace_period} <= shutdown grace ${sg}`);
  listens.push(s.environment.PROBEBAKED_LISTEN);
  const redisPort = compose.services.redis.command[compose.services.redis.command.indexOf('--port') + 1];
  check(port(s.environment.PROBEBAKED_REDIS) === Number(redisPort), `compose ${name}: PROBEBAKED_REDIS is not the redis service`);
}
const lbDaemons = compose.services.nginx.environment.PROBEBAKE_DAEMONS.split(/\s+/).filter(Boolean);
check(JSON.stringify([...lbDaemons].sort()) === JSON.stringify([...listens].sort()),
  `compose: balancer daemons ${lbDaemons} != the daemons' listen addresses ${listens}`);

// ---- systemd
const unit = read('deploy/systemd/probebaked.service');
const stop = Number(/^TimeoutStopSec=(\d+)$/m.exec(unit)?.[1]);
check(stop > def('shutdown_grace_seconds'), `systemd: TimeoutStopSec ${stop} <= shutdown_grace_seconds ${def('shutdown_grace_seconds')}`);
check(/^KillSignal=SIGTERM$/m.test(unit), 'systemd: KillSignal is not SIGTERM');
check(/^ExecStart=\S*probebaked serve --config \/etc\/probebake\/probebaked\.json$/m.test(unit), 'systemd: ExecStart');

// ---- nginx
const conf = read('deploy/nginx/probebake.conf.in');
const directive = (d) => seconds(new RegExp(`^\\s*${d}\\s+(\\S+);`, 'm').exec(conf)?.[1]);
check(directive('grpc_read_timeout') > def('max_job_seconds'), 'nginx: grpc_read_timeout <= max_job_seconds');
check(directive('client_body_timeout') > def('upload_idle_seconds'), 'nginx: client_body_timeout <= upload_idle_seconds');
check(/^\s*hash \$http_probebake_session consistent;$/m.test(conf), 'nginx: no hash on the session header');

console.log(`check_invariants: ${checks} checks, ${failures} failed`);
process.exit(failures ? 1 : 0);
