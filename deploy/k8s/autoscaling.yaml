# Autoscaling of the daemons on what they export (server/service/metrics.cpp):
#   probebake_queue_depth   jobs waiting for a bake slot (gauge)
#   probebake_jobs_running  jobs baking (gauge; a daemon has max_concurrent_bakes = 2 slots)
# Both reach the HPA as Pods metrics through prometheus-adapter (custom.metrics.k8s.io); its rules
# are in the ConfigMap below. docs/deploy.md, "Autoscaling".
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: probebaked
  namespace: probebake
  labels:
    app.kubernetes.io/name: probebaked
    app.kubernetes.io/part-of: probebake
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: probebaked
  minReplicas: 2
  maxReplicas: 100
  metrics:
    # Queued jobs per daemon: more than half a job waiting on average means the slots are full.
    - type: Pods
      pods:
        metric:
          name: probebake_queue_depth
        target:
          type: AverageValue
          averageValue: 500m
    # Busy slots per daemon: 1.5 of 2 slots (75%) on average. The HPA takes the larger of the
    # two proposals.
    - type: Pods
      pods:
        metric:
          name: probebake_jobs_running
        target:
          type: AverageValue
          averageValue: 1500m
  behavior:
    scaleUp:
      stabilizationWindowSeconds: 0
      selectPolicy: Max
      policies:
        - type: Percent
          value: 100
          periodSeconds: 60
        - type: Pods
          value: 4
          periodSeconds: 60
    # Scaling down drains daemons (up to 150 s each): slowly, after 10 minutes of low load.
    scaleDown:
      stabilizationWindowSeconds: 600
      selectPolicy: Min
      policies:
        - type: Percent
          value: 10
          periodSeconds: 60
---
# prometheus-adapter rules (documentation in ConfigMap form): merge the `rules` below into the
# adapter's own config (its Helm chart: values `rules.custom`; or its config.yaml), in the
# adapter's namespace. This ConfigMap itself is read by nothing.
apiVersion: v1
kind: ConfigMap
metadata:
  name: probebake-prometheus-adapter-rules
  namespace: probebake
  labels:
    app.kubernetes.io/name: probebaked
    app.kubernetes.io/part-of: probebake
  annotations:
    probebake/purpose: "rules to merge into prometheus-adapter's config; not read from here"
data:
  config.yaml: |
    rules:
      # Pods metric probebake_queue_depth: the gauge of each daemon pod.
      - seriesQuery: 'probebake_queue_depth{namespace!="",pod!=""}'
        resources:
          overrides:
            namespace: {resource: "namespace"}
            pod: {resource: "pod"}
        name:
          matches: "^probebake_queue_depth$"
          as: "probebake_queue_depth"
        metricsQuery: 'max by (<<.GroupBy>>) (max_over_time(<<.Series>>{<<.LabelMatchers>>}[1m]))'
      # Pods metric probebake_jobs_running: busy bake slots of each daemon pod.
      - seriesQuery: 'probebake_jobs_running{namespace!="",pod!=""}'
        resources:
          overrides:
            namespace: {resource: "namespace"}
            pod: {resource: "pod"}
        name:
          matches: "^probebake_jobs_running$"
          as: "probebake_jobs_running"
        metricsQuery: 'avg by (<<.GroupBy>>) (avg_over_time(<<.Series>>{<<.LabelMatchers>>}[2m]))'
