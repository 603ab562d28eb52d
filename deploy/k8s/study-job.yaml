# The shards of a rollgen study as a Kubernetes Indexed Job: pod i (JOB_COMPLETION_INDEX =
# 0 … N-1, set by Kubernetes) runs
#   rollgen study /study/<FILE> --shard $((i+1))/N --out /out/shard_$((i+1))
# on a shared PersistentVolumeClaim; merge-job.yaml merges them once this Job is Complete.
#
# What to change (every place is marked CHANGE):
#   - image: an image with the rollgen binary on PATH and /bin/sh (build it yourself);
#   - completions, parallelism and the N variable: the number of shards (N = completions);
#   - STUDY: the study file under /study (the model-specs folder, laid on the claim);
#   - claimName: a ReadWriteMany claim holding model-specs/ and receiving out/.
# kubectl apply -f study-job.yaml; kubectl wait --for=condition=complete job/rollgen-study
apiVersion: batch/v1
kind: Job
metadata:
  name: rollgen-study
  labels:
    app.kubernetes.io/name: rollgen-study
spec:
  completionMode: Indexed
  completions: 4 # CHANGE: N, the number of shards (also the N variable below)
  parallelism: 4 # CHANGE: how many shards run at once (at most N)
  backoffLimit: 8 # retries of failed pods, over all indices
  template:
    metadata:
      labels:
        app.kubernetes.io/name: rollgen-study
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: REGISTRY/rollgen:TAG # CHANGE: placeholder, your image with rollgen on PATH
          env:
            - name: N # CHANGE: equal to completions
              value: "4"
            - name: STUDY # CHANGE: the study file, under /study (the claim's model-specs/)
              value: /study/studies/radius_ratio.toml
            - name: OUT
              value: /out
            - name: RAYON_NUM_THREADS # rollgen's threads: the cores requested below
              value: "2"
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -eu
              K=$((JOB_COMPLETION_INDEX + 1))
              echo "rollgen study $STUDY shard $K/$N"
              exec rollgen study "$STUDY" --shard "$K/$N" --out "$OUT/shard_$K"
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
            limits:
              memory: 4Gi
          volumeMounts:
            - name: data
              mountPath: /study
              subPath: model-specs
              readOnly: true
            - name: data
              mountPath: /out
              subPath: out
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: rollgen-data # CHANGE: your ReadWriteMany claim
