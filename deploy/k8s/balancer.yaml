# The L7 balancer in front of the daemons: nginx, hashing each bake attempt's `probebake-session`
# header over the ready daemons (deploy/nginx/probebake.conf.in). gRPC needs an L7 balancer: one
# HTTP/2 connection carries all the calls of a client, so a Service balancing connections would
# pin each client to one daemon. Its files: balancer-config.yaml (generated from deploy/nginx/).
# Alternative without this Deployment: ingress-nginx (docs/deploy.md, "The balancer").
apiVersion: apps/v1
kind: Deployment
metadata:
  name: probebake-lb
  namespace: probebake
  labels:
    app.kubernetes.io/name: probebake-lb
    app.kubernetes.io/part-of: probebake
spec:
  # Every replica resolves the same daemons and hashes the same way (ketama on the addresses),
  # so a session reaches the same daemon through any replica.
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: probebake-lb
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxSurge: 1
      maxUnavailable: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: probebake-lb
        app.kubernetes.io/part-of: probebake
    spec:
      automountServiceAccountToken: false
      enableServiceLinks: false
      # A stopping balancer lets its open calls finish: a bake stream lasts up to
      # max_job_seconds (900 s); nginx's worker_shutdown_timeout is 960 s; + the 10 s preStop.
      terminationGracePeriodSeconds: 1000
      securityContext:
        runAsNonRoot: true
        # The nginx user of the official image.
        runAsUser: 101
        runAsGroup: 101
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: probebake-lb
      containers:
        - name: nginx
          # nginx 1.22, as tested (tests/deploy); with nginx >= 1.25.1 `listen ... http2` still
          # works but is deprecated in favour of `http2 on;`.
          image: nginx:1.22.1
          imagePullPolicy: IfNotPresent
          command: ["/bin/sh", "/etc/probebake-lb/k8s-entrypoint.sh"]
          env:
            - name: PROBEBAKE_DAEMONS
              value: probebaked.probebake.svc.cluster.local
            - name: PROBEBAKE_DAEMON_PORT
              value: "50051"
            - name: PROBEBAKE_LB_LISTEN
              value: 0.0.0.0:8980
            - name: PROBEBAKE_RESOLVE_SECONDS
              value: "5"
          ports:
            - name: grpc
              containerPort: 8980
              protocol: TCP
          readinessProbe:
            tcpSocket:
              port: grpc
            periodSeconds: 5
          livenessProbe:
            tcpSocket:
              port: grpc
            periodSeconds: 10
            failureThreshold: 3
          lifecycle:
            # Out of the Service's endpoints before nginx stops accepting connections.
            preStop:
              sleep:
                seconds: 10
          # One worker per CPU (measured: ~1.6 ms of CPU per MB carried, docs/deploy.md);
          # memory: connection and HTTP/2 buffers, and a request body buffer of 1 MiB
          # (client_body_buffer_size) per upload in flight: 2 GiB holds ~1500 of them.
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
            limits:
              cpu: "2"
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: config
              mountPath: /etc/probebake-lb
              readOnly: true
            - name: run
              mountPath: /run/probebake-lb
      volumes:
        - name: config
          configMap:
            name: probebake-lb
        - name: run
          emptyDir:
            sizeLimit: 512Mi
---
# Where clients connect (`probebake --server probebake-lb.probebake.svc:8980`, or from outside the
# cluster with type LoadBalancer / a NodePort). Balancing connections over the nginx replicas is
# fine: each replica balances the calls.
apiVersion: v1
kind: Service
metadata:
  name: probebake-lb
  namespace: probebake
  labels:
    app.kubernetes.io/name: probebake-lb
    app.kubernetes.io/part-of: probebake
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: probebake-lb
  ports:
    - name: grpc
      port: 8980
      targetPort: grpc
      protocol: TCP
      appProtocol: kubernetes.io/h2c
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: probebake-lb
  namespace: probebake
  labels:
    app.kubernetes.io/name: probebake-lb
    app.kubernetes.io/part-of: probebake
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: probebake-lb
