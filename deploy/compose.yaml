# A single-host farm: one Redis, three daemons and nginx, all with host networking on loopback
# except nginx's listener (docs/deploy.md, "Single host: compose").
#   docker compose -p probebake -f deploy/compose.yaml up -d    (or docker-compose v1.27+)
#   probebake bake PROBE --spec SPEC --out DIR --server HOST:8980
# The daemons are configured by environment (PROBEBAKED_<KEY>, over the image's
# /etc/probebake/probebaked.json; flags would override both). To add a daemon: copy a
# probebaked-N block with the next port and cache volume, and add its address to
# PROBEBAKE_DAEMONS of the balancer.
x-probebaked: &probebaked
  image: probebake:latest
  command: ["serve", "--config", "/etc/probebake/probebaked.json"]
  network_mode: host
  restart: unless-stopped
  read_only: true
  tmpfs:
    - /tmp
  cap_drop: ["ALL"]
  security_opt: ["no-new-privileges:true"]
  # SIGTERM: the daemon reports NOT_SERVING, refuses new jobs, lets running ones finish within
  # shutdown_grace_seconds (120 s), then exits; compose waits 15 s longer before SIGKILL.
  stop_signal: SIGTERM
  stop_grace_period: 135s
  healthcheck:
    # `probebaked health` finds the address in PROBEBAKED_LISTEN.
    test: ["CMD", "probebaked", "health", "--timeout-seconds", "2"]
    interval: 10s
    timeout: 5s
    retries: 3
    start_period: 30s
  depends_on:
    redis:
      condition: service_healthy
  # 2 bakes x max_job_bytes 4 GiB + 1 GiB upload buffers + base and buffers: 10 GiB a daemon
  # (docs/deploy.md, "Sizing a daemon"). On a smaller host lower max_job_bytes with it.
  mem_limit: 10g
  environment: &probebaked-env
    PROBEBAKED_CACHE_DIR: /var/cache/probebake
    PROBEBAKED_CACHE_MAX_BYTES: "8589934592"
    PROBEBAKED_REDIS: 127.0.0.1:6380
    PROBEBAKED_MAX_CONCURRENT_BAKES: "2"
    # Three daemons share the host's cores: 0 would give every bake all of them.
    PROBEBAKED_THREADS_PER_BAKE: "2"
    # Behind nginx every call comes from 127.0.0.1, the "client" of the per-client limits when no
    # auth_tokens_file names clients.
    PROBEBAKED_MAX_JOBS_PER_CLIENT: "0"
    PROBEBAKED_MAX_UPLOADS_PER_CLIENT: "64"
    PROBEBAKED_SHUTDOWN_GRACE_SECONDS: "120"
    PROBEBAKED_LOG_FORMAT: json

services:
  redis:
    image: redis:7.0
    network_mode: host
    restart: unless-stopped
    # Loopback only, port 6380 (not to clash with a Redis of the host); a cache: no persistence,
    # bounded, least recently used keys evicted (docs/deploy.md, "Redis").
    command: ["redis-server", "--bind", "127.0.0.1", "--port", "6380", "--protected-mode", "yes",
              "--maxmemory", "4gb", "--maxmemory-policy", "allkeys-lru", "--save", "",
              "--appendonly", "no", "--lazyfree-lazy-eviction", "yes"]
    user: "999:999"
    read_only: true
    tmpfs:
      - /data
    cap_drop: ["ALL"]
    security_opt: ["no-new-privileges:true"]
    healthcheck:
      test: ["CMD", "redis-cli", "-p", "6380", "ping"]
      interval: 5s
      timeout: 3s
      retries: 5
    mem_limit: 5g

  probebaked-1:
    <<: *probebaked
    environment:
      <<: *probebaked-env
      PROBEBAKED_LISTEN: 127.0.0.1:50051
      PROBEBAKED_METRICS_LISTEN: 127.0.0.1:9464
    volumes:
      - cache-1:/var/cache/probebake

  probebaked-2:
    <<: *probebaked
    environment:
      <<: *probebaked-env
      PROBEBAKED_LISTEN: 127.0.0.1:50052
      PROBEBAKED_METRICS_LISTEN: 127.0.0.1:9465
    volumes:
      - cache-2:/var/cache/probebake

  probebaked-3:
    <<: *probebaked
    environment:
      <<: *probebaked-env
      PROBEBAKED_LISTEN: 127.0.0.1:50053
      PROBEBAKED_METRICS_LISTEN: 127.0.0.1:9466
    volumes:
      - cache-3:/var/cache/probebake

  nginx:
    image: nginx:1.22.1
    network_mode: host
    restart: unless-stopped
    # deploy/nginx/render.sh writes the config with the daemons' addresses, then nginx runs
    # unprivileged-style from a prefix in /tmp (the root filesystem stays read-only).
    entrypoint: ["/bin/sh", "-c"]
    command:
      - >-
        mkdir -p /tmp/probebake-lb &&
        sh /etc/probebake-lb/render.sh --prefix /tmp/probebake-lb --listen "$${PROBEBAKE_LB_LISTEN}"
        --error-log stderr --access-log /dev/stdout $${PROBEBAKE_DAEMONS} > /tmp/probebake-lb/nginx.conf &&
        exec nginx -p /tmp/probebake-lb -e stderr -c /tmp/probebake-lb/nginx.conf -g 'daemon off;'
    environment:
      PROBEBAKE_LB_LISTEN: 0.0.0.0:8980
      PROBEBAKE_DAEMONS: 127.0.0.1:50051 127.0.0.1:50052 127.0.0.1:50053
    volumes:
      - ./nginx:/etc/probebake-lb:ro
    read_only: true
    tmpfs:
      - /tmp
    # A stopping balancer lets open calls finish (worker_shutdown_timeout 960 s).
    stop_signal: SIGQUIT
    stop_grace_period: 970s
    depends_on:
      probebaked-1:
        condition: service_healthy
      probebaked-2:
        condition: service_healthy
      probebaked-3:
        condition: service_healthy

volumes:
  cache-1:
  cache-2:
  cache-3:
