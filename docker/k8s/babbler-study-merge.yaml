# After babbler-study.yaml's Job completes: its shards merged into
# /results/study (study.json, study.md, plots/ and every run's table).
apiVersion: batch/v1
kind: Job
metadata:
  name: babbler-study-merge
spec:
  backoffLimit: 2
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
        - name: merge
          image: binding-affordances/babbler:0.1.0
          args:
            - study
            - merge
            - /results/shard-0
            - /results/shard-1
            - /results/shard-2
            - /results/shard-3
            - --out=/results/study
          resources:
            requests: {cpu: 500m, memory: 64Mi}
            limits: {cpu: "1", memory: 512Mi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: results}
