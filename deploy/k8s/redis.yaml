# The shared cache tier: one Redis, a cache only (no persistence), bounded by maxmemory with
# allkeys-lru eviction. docs/deploy.md, "Redis". For an external Redis (a managed one, or Redis
# Cluster behind a proxy), delete this file and set "redis" in probebaked-config to its HOST:PORT.
apiVersion: v1
kind: ConfigMap
metadata:
  name: redis-config
  namespace: probebake
  labels:
    app.kubernetes.io/name: redis
    app.kubernetes.io/part-of: probebake
data:
  redis.conf: |
    port 6379
    bind 0.0.0.0
    # Reached only by the daemons (networkpolicy.yaml); no password, so protected mode is off.
    protected-mode no
    # The container's limit is 16 GiB: 12 GiB of data leaves room for allocator fragmentation,
    # client buffers (an MGET reply holds a whole result) and the process itself.
    maxmemory 12gb
    # Every key is re-creatable cache (entries and blobs, written without expiry because
    # redis_ttl_seconds is 0): evict the least recently used of all keys. volatile-* policies
    # would find nothing to evict and refuse writes; noeviction would stop the tier when full.
    # An evicted blob makes its entry a miss (the tier verifies every blob), never a wrong hit.
    maxmemory-policy allkeys-lru
    maxmemory-samples 10
    # Evict and free large values off the main thread.
    lazyfree-lazy-eviction yes
    lazyfree-lazy-expire yes
    lazyfree-lazy-server-del yes
    replica-lazy-flush yes
    # A cache: no RDB snapshots, no AOF.
    save ""
    appendonly no
    dir /data
    maxclients 10000
    tcp-keepalive 60
    timeout 0
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: redis
  namespace: probebake
  labels:
    app.kubernetes.io/name: redis
    app.kubernetes.io/part-of: probebake
spec:
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: redis
  # One instance, no persistence: a restart is an empty cache (daemons keep their local tiers).
  strategy:
    type: Recreate
  template:
    metadata:
      labels:
        app.kubernetes.io/name: redis
        app.kubernetes.io/part-of: probebake
    spec:
      automountServiceAccountToken: false
      enableServiceLinks: false
      terminationGracePeriodSeconds: 10
      securityContext:
        runAsNonRoot: true
        runAsUser: 999
        runAsGroup: 999
        fsGroup: 999
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: redis
          # The version the tests run against (Debian 12's redis-server 7.0).
          image: redis:7.0
          imagePullPolicy: IfNotPresent
          command: ["redis-server", "/etc/redis/redis.conf"]
          ports:
            - name: redis
              containerPort: 6379
              protocol: TCP
          readinessProbe:
            tcpSocket:
              port: redis
            periodSeconds: 5
          livenessProbe:
            tcpSocket:
              port: redis
            periodSeconds: 10
            failureThreshold: 6
          resources:
            requests:
              cpu: "2"
              memory: 16Gi
            limits:
              cpu: "2"
              memory: 16Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: config
              mountPath: /etc/redis
              readOnly: true
            - name: data
              mountPath: /data
      volumes:
        - name: config
          configMap:
            name: redis-config
        - name: data
          emptyDir:
            sizeLimit: 1Gi
---
apiVersion: v1
kind: Service
metadata:
  name: redis
  namespace: probebake
  labels:
    app.kubernetes.io/name: redis
    app.kubernetes.io/part-of: probebake
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: redis
  ports:
    - name: redis
      port: 6379
      targetPort: redis
      protocol: TCP
