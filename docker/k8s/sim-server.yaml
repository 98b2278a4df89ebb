# Simulation servers for a cluster: a StatefulSet behind a headless Service,
# so each pod has a stable address (sim-server-0.sim-server, ...).
# kubectl create secret generic sim-server-token --from-literal=token=...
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
spec:
  serviceName: sim-server
  replicas: 4
  selector:
    matchLabels: {app: sim-server}
  template:
    metadata:
      labels: {app: sim-server}
    spec:
      containers:
        - name: sim-server
          image: binding-affordances/sim-server:0.1.0
          ports:
            - {name: grpc, containerPort: 50051}
          env:
            - name: SIM_SERVER_TOKEN
              valueFrom:
                secretKeyRef: {name: sim-server-token, key: token}
          resources:
            requests: {cpu: "1", memory: 256Mi}
            limits: {cpu: "2", memory: 1Gi}
          readinessProbe:
            grpc: {port: 50051}
            periodSeconds: 5
          livenessProbe:
            exec:
              command: ["sim-server", "health", "--server", "http://127.0.0.1:50051"]
            periodSeconds: 15
