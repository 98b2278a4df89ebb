# The babbler as a Job against the StatefulSet in sim-server.yaml; the
# tables go to a volume claim (`results`) created beforehand.
apiVersion: batch/v1
kind: Job
metadata:
  name: babbler
spec:
  backoffLimit: 3
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: babbler
          image: binding-affordances/babbler:0.1.0
          args:
            - --server=http://sim-server-0.sim-server:50051
            - --server=http://sim-server-1.sim-server:50051
            - --server=http://sim-server-2.sim-server:50051
            - --server=http://sim-server-3.sim-server:50051
            - learn
            - --object=all
            - --out=/results
            - --resume
          env:
            - name: BABBLER_TOKEN
              valueFrom:
                secretKeyRef: {name: sim-server-token, key: token}
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: results}
