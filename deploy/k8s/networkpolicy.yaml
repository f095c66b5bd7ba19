# Who may reach what in the probebake namespace (docs/deploy.md, "Network policy"):
#   anything           -> the balancer's gRPC port 8980
#   the balancer       -> the daemons' gRPC port 50051
#   Prometheus         -> the daemons' metrics port 9464 (namespace "monitoring", pods labelled
#                         app.kubernetes.io/name=prometheus: change to your Prometheus)
#   the daemons        -> Redis 6379
# and nothing else inbound. Kubelet probes come from the node; the common CNIs (Calico, Cilium)
# admit node-to-pod traffic whatever the policy, others may need the node range in an ipBlock.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: default-deny-ingress
  namespace: probebake
  labels:
    app.kubernetes.io/part-of: probebake
spec:
  podSelector: {}
  policyTypes: ["Ingress"]
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: probebake-lb-ingress
  namespace: probebake
  labels:
    app.kubernetes.io/part-of: probebake
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: probebake-lb
  policyTypes: ["Ingress"]
  ingress:
    # Studio clients: narrow `from` to their networks (ipBlock) or namespaces where you can.
    - ports:
        - port: 8980
          protocol: TCP
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: probebaked-ingress
  namespace: probebake
  labels:
    app.kubernetes.io/part-of: probebake
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: probebaked
  policyTypes: ["Ingress"]
  ingress:
    - from:
        - podSelector:
            matchLabels:
              app.kubernetes.io/name: probebake-lb
      ports:
        - port: 50051
          protocol: TCP
    - from:
        - namespaceSelector:
            matchLabels:
              kubernetes.io/metadata.name: monitoring
          podSelector:
            matchLabels:
              app.kubernetes.io/name: prometheus
      ports:
        - port: 9464
          protocol: TCP
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: redis-ingress
  namespace: probebake
  labels:
    app.kubernetes.io/part-of: probebake
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: redis
  policyTypes: ["Ingress"]
  ingress:
    - from:
        - podSelector:
            matchLabels:
              app.kubernetes.io/name: probebaked
      ports:
        - port: 6379
          protocol: TCP
