# The daemons: their config, the Deployment, the headless Service the balancer resolves, and the
# disruption budget. Sizing and every value below: docs/deploy.md, "Farm: Kubernetes".
apiVersion: v1
kind: ConfigMap
metadata:
  name: probebaked-config
  namespace: probebake
  labels:
    app.kubernetes.io/name: probebaked
    app.kubernetes.io/part-of: probebake
data:
  # Mounted at /etc/probebake/probebaked.json (the image's config path); every key can also be set
  # with an env variable PROBEBAKED_<KEY> (file < env < flags). Behind the balancer every call
  # comes from a balancer pod's address, which is the "client" of the per-client limits when no
  # auth_tokens_file names clients: so max_jobs_per_client is off (0) and max_uploads_per_client
  # is raised; with tokens, set them per client again (docs/deploy.md, "What each setting is for").
  probebaked.json: |
    {
      "listen": ["0.0.0.0:50051"],
      "metrics_listen": "0.0.0.0:9464",
      "cache_dir": "/var/cache/probebake",
      "cache_max_bytes": 8589934592,
      "max_concurrent_bakes": 2,
      "threads_per_bake": 4,
      "max_queued_jobs": 16,
      "max_jobs_per_client": 0,
      "max_uploads_per_client": 64,
      "max_job_bytes": 4294967296,
      "max_job_seconds": 900,
      "max_blob_bytes": 1073741824,
      "max_upload_buffer_bytes": 1073741824,
      "shutdown_grace_seconds": 120,
      "log_format": "json",
      "redis": "redis.probebake.svc.cluster.local:6379",
      "redis_timeout_ms": 250,
      "redis_max_blob_bytes": 67108864
    }
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: probebaked
  namespace: probebake
  labels:
    app.kubernetes.io/name: probebaked
    app.kubernetes.io/part-of: probebake
spec:
  # The HorizontalPodAutoscaler (autoscaling.yaml) owns the replica count once it runs.
  replicas: 2
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: probebaked
  strategy:
    type: RollingUpdate
    rollingUpdate:
      # A new daemon serves before an old one drains: capacity never drops during a rollout.
      maxSurge: 25%
      maxUnavailable: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: probebaked
        app.kubernetes.io/part-of: probebake
      annotations:
        # For a Prometheus that discovers pods by annotation; with the Prometheus Operator use a
        # PodMonitor on the port named "metrics" instead (docs/deploy.md).
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      automountServiceAccountToken: false
      enableServiceLinks: false
      # Longer than the preStop sleep (15 s) + shutdown_grace_seconds (120 s) + 15 s to store the
      # last results and stop: SIGKILL never cuts a drain short.
      terminationGracePeriodSeconds: 150
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: probebaked
      containers:
        - name: probebaked
          image: probebake:latest
          imagePullPolicy: IfNotPresent
          args: ["serve", "--config", "/etc/probebake/probebaked.json"]
          env:
            # PoCL's CPU device would start one thread per core of the node, not of the container.
            - name: POCL_MAX_PTHREAD_COUNT
              value: "4"
            - name: POCL_CPU_MAX_CU_COUNT
              value: "4"
            - name: HOME
              value: /tmp
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: metrics
              containerPort: 9464
              protocol: TCP
          # Native gRPC probes (grpc.health.v1; Kubernetes >= 1.24, GA in 1.27). The daemon answers
          # SERVING for "probebake.v1.ProbeBake" and "" and NOT_SERVING for both from SIGTERM on.
          startupProbe:
            grpc:
              port: 50051
              service: probebake.v1.ProbeBake
            periodSeconds: 2
            timeoutSeconds: 2
            failureThreshold: 60
          readinessProbe:
            grpc:
              port: 50051
              service: probebake.v1.ProbeBake
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
            successThreshold: 1
          # Liveness only catches a wedged process; it must not fire during a drain, when the
          # daemon says NOT_SERVING on purpose: failureThreshold x periodSeconds (160 s) is longer
          # than terminationGracePeriodSeconds (150 s).
          livenessProbe:
            grpc:
              port: 50051
              service: ""
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 16
          lifecycle:
            # Kept serving while the endpoint removal reaches the balancer (its DNS poll every 5 s
            # plus the headless record's TTL), then SIGTERM starts the drain. The sleep action
            # needs Kubernetes >= 1.30 (PodLifecycleSleepAction, beta, on by default); older
            # clusters: exec: {command: ["sleep", "15"]} if the image has a sleep binary.
            preStop:
              sleep:
                seconds: 15
          # From the daemon's defaults (docs/deploy.md, "Sizing a daemon"): 2 concurrent bakes x
          # max_job_bytes 4 GiB + max_upload_buffer_bytes 1 GiB + the engine's base 0.25 GiB +
          # 0.75 GiB for gRPC buffers, PoCL and blobs in flight = 10 GiB; requests = limits
          # (Guaranteed QoS: a daemon is never the first to be evicted under memory pressure).
          # CPU: threads_per_bake 4 = the CPU request, so one bake alone uses the whole share.
          resources:
            requests:
              cpu: "4"
              memory: 10Gi
              ephemeral-storage: 10Gi
            limits:
              cpu: "4"
              memory: 10Gi
              ephemeral-storage: 12Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: config
              mountPath: /etc/probebake
              readOnly: true
            - name: cache
              mountPath: /var/cache/probebake
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: config
          configMap:
            name: probebaked-config
        # The local tier: a node-local disk cache (cache_max_bytes 8 GiB, plus PoCL's kernel
        # cache), lost with the pod; Redis is the shared tier. For a cache that survives a
        # rollout, use a StatefulSet with a volumeClaimTemplate instead (docs/deploy.md).
        - name: cache
          emptyDir:
            sizeLimit: 10Gi
        - name: tmp
          emptyDir:
            sizeLimit: 1Gi
---
# Headless: DNS returns the address of every ready daemon, which the balancer (balancer.yaml)
# polls and hashes sessions over. A ClusterIP Service would balance TCP connections, and one
# HTTP/2 connection carries all the calls of a client, so it would not spread calls.
apiVersion: v1
kind: Service
metadata:
  name: probebaked
  namespace: probebake
  labels:
    app.kubernetes.io/name: probebaked
    app.kubernetes.io/part-of: probebake
spec:
  clusterIP: None
  publishNotReadyAddresses: false
  selector:
    app.kubernetes.io/name: probebaked
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
      appProtocol: kubernetes.io/h2c
    - name: metrics
      port: 9464
      targetPort: metrics
      protocol: TCP
---
# Voluntary evictions (node drains, upgrades) take at most 10% of the daemons at once (at least
# one), each of which drains its running bakes first.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: probebaked
  namespace: probebake
  labels:
    app.kubernetes.io/name: probebaked
    app.kubernetes.io/part-of: probebake
spec:
  maxUnavailable: 10%
  selector:
    matchLabels:
      app.kubernetes.io/name: probebaked
