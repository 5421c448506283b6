# sae-eval as a Kubernetes Indexed Job: pod I of the shards Job runs
#   sae-eval $SAE_EVAL_ARGUMENTS --shard I/$SAE_EVAL_SHARDS --out /results/shard-I
# (I = JOB_COMPLETION_INDEX, set by Kubernetes in Indexed mode), and the merge Job runs
#   sae-eval --merge --out /results/merged /results/shard-0 ... /results/shard-(N-1)
# which refuses a shard that is missing or was made by another build or with other settings.
# Kubernetes orders no Job after another, so the two steps are applied in turn (README.md):
#   kubectl apply -f kubernetes.yaml -l step=shards
#   kubectl wait --for=condition=complete --timeout=48h job/sae-eval-shards
#   kubectl apply -f kubernetes.yaml -l step=merge
# The shard count is written three times and must agree: spec.completions of the shards Job and
# SAE_EVAL_SHARDS in both Jobs (tests/scale_out checks it). The image must have sae-eval and sae-sim
# on its PATH (build/release/bin of this tree) and the worlds the arguments name; /results is a
# volume every pod shares (ReadWriteMany). A shard whose episodes had errors exits 0 (the errors
# are results, listed by the merge); any other failure (refused arguments, an unwritable folder,
# a pod killed) fails the pod, and its retry resumes the shard from its results.jsonl.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: sae-eval-results
  labels:
    app: sae-eval
    step: shards
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 20Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: sae-eval-shards
  labels:
    app: sae-eval
    step: shards
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 16
  template:
    metadata:
      labels:
        app: sae-eval
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: sae:latest
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
          env:
            - name: SAE_EVAL_SHARDS
              value: "8"
            - name: SAE_EVAL_ARGUMENTS
              value: "--worlds /data/maps/ros --generate 20 --seeds 3 --drift 1 -j 2"
            - name: SAE_EVAL_OUT
              value: /results
          command: ["/bin/sh", "-c"]
          args:
            - |
              sae-eval $SAE_EVAL_ARGUMENTS --shard "$JOB_COMPLETION_INDEX/$SAE_EVAL_SHARDS" --out "$SAE_EVAL_OUT/shard-$JOB_COMPLETION_INDEX"
              status=$?
              if [ "$status" -gt 1 ]; then exit "$status"; fi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: sae-eval-results
---
apiVersion: batch/v1
kind: Job
metadata:
  name: sae-eval-merge
  labels:
    app: sae-eval
    step: merge
spec:
  backoffLimit: 0
  template:
    metadata:
      labels:
        app: sae-eval
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: sae:latest
          env:
            - name: SAE_EVAL_SHARDS
              value: "8"
            - name: SAE_EVAL_OUT
              value: /results
          command: ["/bin/sh", "-c"]
          args:
            - |
              set --
              i=0
              while [ "$i" -lt "$SAE_EVAL_SHARDS" ]; do set -- "$@" "$SAE_EVAL_OUT/shard-$i"; i=$((i + 1)); done
              exec sae-eval --merge --out "$SAE_EVAL_OUT/merged" "$@"
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: sae-eval-results
