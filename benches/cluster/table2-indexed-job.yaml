# table2 as a Kubernetes Indexed Job: pod i runs slice i of N (JOB_COMPLETION_INDEX), all pods
# share one volume for the units' runs and the slices' files; then one merge:
#   kubectl apply -f benches/cluster/table2-indexed-job.yaml
#   kubectl wait --for=condition=complete job/magnets-table2 --timeout=24h
#   kubectl run magnets-merge --rm -i --restart=Never --image=magnets:latest \
#     --overrides='{"spec":{"volumes":[{"name":"runs","persistentVolumeClaim":{"claimName":"magnets-runs"}}],"containers":[{"name":"m","image":"magnets:latest","command":["sh","-c","magnets table2 merge /runs/slice-* --out /runs"],"volumeMounts":[{"name":"runs","mountPath":"/runs"}]}]}}'
# The image is benches/cluster/Dockerfile (docker build -t magnets:latest -f benches/cluster/Dockerfile .);
# set completions = parallelism = N and the table2 arguments below.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: magnets-runs
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 20Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: magnets-table2
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimit: 8
  template:
    spec:
      restartPolicy: OnFailure
      volumes:
        - name: runs
          persistentVolumeClaim:
            claimName: magnets-runs
      containers:
        - name: table2
          image: magnets:latest
          env:
            - name: SLICES
              value: "4"
          command: ["sh", "-c"]
          args:
            - >-
              magnets table2 --envs cartpole,mountaincar-continuous --seeds 0,1
              --runs /runs/runs --out /runs/slice-$JOB_COMPLETION_INDEX
              --shard $JOB_COMPLETION_INDEX/$SLICES
          resources:
            requests:
              cpu: "1"
              memory: 2Gi
          volumeMounts:
            - name: runs
              mountPath: /runs
