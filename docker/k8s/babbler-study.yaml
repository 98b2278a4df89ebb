# A study as an Indexed Job: one shard per pod, each against the
# StatefulSet's servers (sim-server.yaml), writing /results/shard-<i>.
# Kubernetes schedules and retries the pods; the babbler does not. Every
# run is deterministic, and a retried pod keeps the runs its shard finished
# (--resume) and starts a run it was cut off in over, so the merge gives
# the study one machine would have made.
#
#   kubectl apply -f sim-server.yaml -f babbler-study.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/babbler-study
#   kubectl apply -f babbler-study-merge.yaml
#
# Needs Kubernetes 1.29 or later (backoffLimitPerIndex; podReplacementPolicy).
# `results` must be a ReadWriteMany claim (the pods may run on several nodes).
# The number of shards, 4, is in three places here and in the merge Job's
# folders: completions, --shard=…/4, and parallelism (at most that).
# A pod that exits 2 (a mistake in the arguments) fails its index at once.
apiVersion: batch/v1
kind: Job
metadata:
  name: babbler-study
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 3
  # A replacement pod starts only once the failed one is gone: two pods never
  # write one shard's folder.
  podReplacementPolicy: Failed
  podFailurePolicy:
    rules:
      - action: FailIndex
        onExitCodes: {containerName: babbler, operator: In, values: [2]}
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
      restartPolicy: Never
      containers:
        - name: babbler
          image: binding-affordances/babbler:0.1.0
          env:
            - name: SHARD
              valueFrom:
                fieldRef:
                  fieldPath: metadata.annotations['batch.kubernetes.io/job-completion-index']
            - name: BABBLER_TOKEN
              valueFrom:
                secretKeyRef: {name: sim-server-token, key: token}
          args:
            - --ca-cert=/tls/ca.crt
            - --server=https://sim-server-0.sim-server:50051
            - --server=https://sim-server-1.sim-server:50051
            - --server=https://sim-server-2.sim-server:50051
            - --server=https://sim-server-3.sim-server:50051
            - study
            - --object=all
            - --strategies=random,prerequisite,progress
            - --repeat=10
            - --seed=0
            - --shard=$(SHARD)/4
            - --out=/results/shard-$(SHARD)
            - --jobs=16
            - --resume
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
