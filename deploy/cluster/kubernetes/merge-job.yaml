# Merges the parts of trial-job.yaml once it has completed: refuses parts of
# different builds or trials, overlaps and missing runs; prints the table (see
# `kubectl logs job/rowfollow-merge`) and writes every run's results to
# /results/results.json and the merged results file to /results/results.jsonl.
apiVersion: batch/v1
kind: Job
metadata:
  name: rowfollow-merge
  labels:
    app.kubernetes.io/name: rowfollow-merge
spec:
  completions: 1
  backoffLimit: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: rowfollow-merge
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 65532
        fsGroup: 65532
      containers:
        - name: merge
          image: rowfollow/row-follow:latest
          # No shell in the image: the parts are named one by one, as many
          # as trial-job.yaml's completions.
          args: ["trial", "merge", "--json", "/results/results.json", "--out", "/results/results.jsonl", "/results/part-0.jsonl", "/results/part-1.jsonl", "/results/part-2.jsonl", "/results/part-3.jsonl", "/results/part-4.jsonl", "/results/part-5.jsonl", "/results/part-6.jsonl", "/results/part-7.jsonl", "/results/part-8.jsonl", "/results/part-9.jsonl", "/results/part-10.jsonl", "/results/part-11.jsonl", "/results/part-12.jsonl", "/results/part-13.jsonl", "/results/part-14.jsonl", "/results/part-15.jsonl"]
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: rowfollow-results
