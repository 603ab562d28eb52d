# The merge of a sharded rollgen study (study-job.yaml), once every shard succeeded:
#   kubectl wait --for=condition=complete --timeout=24h job/rollgen-study
#   kubectl apply -f merge-job.yaml
# runs  rollgen study-merge /out/shard_1 … /out/shard_N --out /out/merged  on the same claim.
# The shards are listed in numeric order from N (not a glob, which sorts shard_10 before
# shard_2); study-merge checks their manifests. CHANGE: image, N (= the study Job's
# completions) and claimName, as in study-job.yaml.
apiVersion: batch/v1
kind: Job
metadata:
  name: rollgen-study-merge
  labels:
    app.kubernetes.io/name: rollgen-study-merge
spec:
  completions: 1
  backoffLimit: 2
  template:
    metadata:
      labels:
        app.kubernetes.io/name: rollgen-study-merge
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: REGISTRY/rollgen:TAG # CHANGE: placeholder, the same image as the study Job
          env:
            - name: N # CHANGE: the study Job's completions
              value: "4"
            - name: OUT
              value: /out
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -eu
              set --
              k=1
              while [ "$k" -le "$N" ]; do
                [ -d "$OUT/shard_$k" ] || { echo "merge: $OUT/shard_$k is missing (shard $k of $N)" >&2; exit 2; }
                set -- "$@" "$OUT/shard_$k"
                k=$((k + 1))
              done
              echo "rollgen study-merge of $N shards into $OUT/merged"
              exec rollgen study-merge "$@" --out "$OUT/merged"
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
            limits:
              memory: 4Gi
          volumeMounts:
            - name: data
              mountPath: /out
              subPath: out
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: rollgen-data # CHANGE: the same claim as the study Job
