# The namespace every probebake object lives in (docs/deploy.md, "Farm: Kubernetes").
apiVersion: v1
kind: Namespace
metadata:
  name: probebake
  labels:
    app.kubernetes.io/part-of: probebake
