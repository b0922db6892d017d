# One shard of a rowfollow trial per pod of an Indexed Job: Kubernetes sets
# JOB_COMPLETION_INDEX in every pod, `--shard auto --shards 16` makes it shard
# INDEX of 16 (keep --shards equal to `completions`). Each pod streams its
# runs to /results/part-INDEX.jsonl on a shared volume and continues that
# file when it is restarted (--resume). merge-job.yaml merges the parts.
#
#   kubectl apply -f trial-job.yaml
#   kubectl wait --for=condition=complete --timeout=24h job/rowfollow-trial
#   kubectl apply -f merge-job.yaml
#   kubectl logs job/rowfollow-merge
apiVersion: batch/v1
kind: Job
metadata:
  name: rowfollow-trial
  labels:
    app.kubernetes.io/name: rowfollow-trial
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimitPerIndex: 3
  template:
    metadata:
      labels:
        app.kubernetes.io/name: rowfollow-trial
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 65532
        fsGroup: 65532
      containers:
        - name: trial
          image: rowfollow/row-follow:latest
          # The trial's arguments, then the shard's: Kubernetes expands
          # $(JOB_COMPLETION_INDEX) from the variable it sets in the pod.
          args: ["trial", "--suite", "paper", "--pipelines", "pl,pl-ekf,robust", "--seeds", "100", "--shard", "auto", "--shards", "16", "--out", "/results/part-$(JOB_COMPLETION_INDEX).jsonl", "--resume"]
          resources:
            requests:
              cpu: "4"
              memory: 1Gi
            limits:
              memory: 2Gi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: rowfollow-results
