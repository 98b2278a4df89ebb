# After babbler-study.yaml's Job completes: its shards merged into
# /results/study (study.json, study.md, plots/ and every run's table).
apiVersion: batch/v1
kind: Job
metadata:
  name: babbler-study-merge
spec:
  backoffLimit: 2
  template:
    spec:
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
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: results}
