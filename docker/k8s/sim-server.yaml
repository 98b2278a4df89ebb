# Simulation servers for a cluster: a StatefulSet behind a headless Service,
# so each pod has a stable address (sim-server-0.sim-server, ...), which is
# how the babbler's Jobs list their servers. TLS with a leaf certificate
# from the Secret `sim-server-tls` (tls.crt, tls.key, and ca.crt for the
# health probe), a token from the Secret `sim-server-token`; only the
# babbler's pods may reach the servers (the NetworkPolicy). See
# docs/containers.md for the Secrets and the whole walk-through.
#
# Resources, measured: a server holding seven sessions peaked at 16 MB of
# RSS; rendered frames may add up to --frame-budget-mib (256 MiB by
# default). Each session steps on its own thread: one babbler run keeps
# about one core busy.
apiVersion: v1
kind: Service
metadata:
  name: sim-server
  labels: {app: sim-server}
spec:
  clusterIP: None
  selector: {app: sim-server}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: sim-server
  labels: {app: sim-server}
spec:
  serviceName: sim-server
  replicas: 4
  # The pods are alike: start and replace them all at once.
  podManagementPolicy: Parallel
  selector:
    matchLabels: {app: sim-server}
  template:
    metadata:
      labels: {app: sim-server}
      # Prometheus's usual discovery annotations: /metrics on port 9090.
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      # The server's own shutdown deadline is 10 s (--shutdown-timeout).
      terminationGracePeriodSeconds: 15
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        # The Secret's files are given this group, and mode 0440.
        fsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: sim-server
          image: binding-affordances/sim-server:0.1.0
          args:
            - --listen=0.0.0.0:50051
            - --tls-cert=/tls/tls.crt
            - --tls-key=/tls/tls.key
            # Sessions open, behaviors and simulated seconds run, errors by
            # status code, Step latency, the frame budget in use.
            - --metrics=0.0.0.0:9090
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9090}
          env:
            - name: SIM_SERVER_TOKEN
              valueFrom:
                secretKeyRef: {name: sim-server-token, key: token}
            # For `sim-server health` (the probes): the certificate names
            # localhost among its names.
            - {name: SIM_SERVER_HEALTH_URL, value: "https://localhost:50051"}
            - {name: SIM_SERVER_HEALTH_CA_CERT, value: /tls/ca.crt}
            - {name: RUST_LOG, value: info}
          resources:
            requests: {cpu: "1", memory: 64Mi}
            limits: {cpu: "2", memory: 512Mi}
          readinessProbe:
            exec:
              command: ["/usr/local/bin/sim-server", "health"]
            periodSeconds: 5
            timeoutSeconds: 4
          livenessProbe:
            exec:
              command: ["/usr/local/bin/sim-server", "health"]
            periodSeconds: 15
            timeoutSeconds: 4
            failureThreshold: 3
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: tls, mountPath: /tls, readOnly: true}
      volumes:
        - name: tls
          secret:
            secretName: sim-server-tls
            defaultMode: 0440
---
# Only the babbler's pods (label app: babbler) reach the servers' gRPC
# port, and only the namespace `monitoring` (where Prometheus runs; change
# the name to yours) their metrics.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: sim-server
spec:
  podSelector:
    matchLabels: {app: sim-server}
  policyTypes: [Ingress]
  ingress:
    - from:
        - podSelector:
            matchLabels: {app: babbler}
      ports:
        - {protocol: TCP, port: 50051}
    - from:
        - namespaceSelector:
            matchLabels: {kubernetes.io/metadata.name: monitoring}
      ports:
        - {protocol: TCP, port: 9090}
