# The babbler as a Job against the StatefulSet in sim-server.yaml; the
# tables go to a volume claim (`results`) created beforehand.
apiVersion: batch/v1
kind: Job
metadata:
  name: babbler
spec:
  backoffLimit: 3
  template:
    metadata:
      labels: {app: babbler}
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        # The results volume and the CA file are given this group.
        fsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      restartPolicy: OnFailure
      containers:
        - name: babbler
          image: binding-affordances/babbler:0.1.0
          args:
            - --ca-cert=/tls/ca.crt
            - --server=https://sim-server-0.sim-server:50051
            - --server=https://sim-server-1.sim-server:50051
            - --server=https://sim-server-2.sim-server:50051
            - --server=https://sim-server-3.sim-server:50051
            - learn
            - --object=all
            - --out=/results
            - --resume
          env:
            - name: BABBLER_TOKEN
              valueFrom:
                secretKeyRef: {name: sim-server-token, key: token}
          resources:
            requests: {cpu: 500m, memory: 64Mi}
            limits: {cpu: "1", memory: 512Mi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: results, mountPath: /results}
            - {name: tls, mountPath: /tls, readOnly: true}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: results}
        - name: tls
          secret:
            secretName: sim-server-tls
            # Only the CA: the babbler verifies the servers, it serves nothing.
            items: [{key: ca.crt, path: ca.crt}]
            defaultMode: 0440
