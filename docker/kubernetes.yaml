# The roles of scripts/slurm/ans-train.sbatch on Kubernetes: a discovery server, train servers, learning workers,
# two data-parallel trainer ranks, and an evaluation Job of the trained weights. Minimal and NOT TESTED here (no
# cluster in this project's CI; docker/README.md says what was checked): adapt the image, sizes and storage.
#   docker build -f docker/Dockerfile -t ans:latest . && (push it where the cluster pulls from)
#   kubectl apply -f docker/kubernetes.yaml        # then, once the trainer is done: the eval Job
# Pods do not share /dev/shm, so every process runs UDP only (--no-shm); discovery goes through the discovery
# server (no multicast between pods). Each pod generates the same split itself (same seed: same scenes).
# The run folder (checkpoints, weights, reports) is the `ans-run` volume: ReadWriteMany, shared by the ranks and
# the eval Job. Rank 1 writes run/rank-1; a pod restarted by Kubernetes resumes with --resume.
apiVersion: v1
kind: PersistentVolumeClaim
metadata: {name: ans-run}
spec:
  accessModes: [ReadWriteMany]
  resources: {requests: {storage: 20Gi}}
---
apiVersion: v1
kind: Service
metadata: {name: ans-discovery}
spec:
  selector: {app: ans-discovery}
  ports: [{name: rtps, protocol: UDP, port: 11811}]
---
apiVersion: apps/v1
kind: Deployment
metadata: {name: ans-discovery}
spec:
  replicas: 1
  selector: {matchLabels: {app: ans-discovery}}
  template:
    metadata: {labels: {app: ans-discovery}}
    spec:
      containers:
        - name: discovery
          image: ans:latest
          args: ["discovery", "--address", "0.0.0.0", "--port", "11811"]
---
# Train servers: each its own --name (the pod name), so workers move to another when one is lost.
apiVersion: apps/v1
kind: Deployment
metadata: {name: ans-server}
spec:
  replicas: 2
  selector: {matchLabels: {app: ans-server}}
  template:
    metadata: {labels: {app: ans-server}}
    spec:
      initContainers:
        - name: scenes
          image: ans:latest
          args: ["--log-level", "warn", "scenes", "generate", "--split", "train", "--count", "72", "--seed", "1",
                 "--out", "/data"]
          volumeMounts: [{name: data, mountPath: /data}]
      containers:
        - name: server
          image: ans:latest
          env: [{name: POD, valueFrom: {fieldRef: {fieldPath: metadata.name}}}]
          args: ["server", "--scenes", "/data/train", "--envs", "16", "--name", "$(POD)",
                 "--discovery-server", "ans-discovery:11811", "--no-shm"]
          resources: {requests: {cpu: "4", memory: 8Gi}}
          volumeMounts: [{name: data, mountPath: /data}]
      volumes: [{name: data, emptyDir: {}}]
---
apiVersion: apps/v1
kind: Deployment
metadata: {name: ans-worker}
spec:
  replicas: 8
  selector: {matchLabels: {app: ans-worker}}
  template:
    metadata: {labels: {app: ans-worker}}
    spec:
      containers:
        - name: worker
          image: ans:latest
          args: ["agent", "--policy", "ans", "--arch", "small", "--train", "--envs", "4",
                 "--discovery-server", "ans-discovery:11811", "--no-shm", "--wait", "300"]
          resources: {requests: {cpu: "2", memory: 4Gi}}
---
# The trainer ranks: a StatefulSet gives each a stable name (ans-trainer-0, -1) and so its rank; rank 0 is the
# rendezvous, reached through the headless Service.
apiVersion: v1
kind: Service
metadata: {name: ans-trainer}
spec:
  clusterIP: None
  selector: {app: ans-trainer}
  ports: [{name: rendezvous, port: 29500}]
---
apiVersion: apps/v1
kind: StatefulSet
metadata: {name: ans-trainer}
spec:
  serviceName: ans-trainer
  replicas: 2
  podManagementPolicy: Parallel
  selector: {matchLabels: {app: ans-trainer}}
  template:
    metadata: {labels: {app: ans-trainer}}
    spec:
      containers:
        - name: trainer
          image: ans:latest
          command: ["/bin/sh", "-c"]
          # The rank is the pod's ordinal; resume when a checkpoint is there (a restarted pod).
          args:
            - >-
              rank=${HOSTNAME##*-};
              resume=$([ -e /run/ans/checkpoint/checkpoint.pt ] && echo --resume);
              exec ans trainer --arch small --run /run/ans --world-size 2 --rank "$rank"
              --rendezvous ans-trainer-0.ans-trainer:29500 --seconds 86400 $resume
              --discovery-server ans-discovery:11811 --no-shm
          resources: {requests: {cpu: "8", memory: 16Gi}}
          volumeMounts: [{name: run, mountPath: /run/ans}]
      volumes: [{name: run, persistentVolumeClaim: {claimName: ans-run}}]
---
# The evaluation (apply after the trainer ended, or delete and apply again): a val server of its own and the
# eval client, in one pod; the report goes to the run volume (run/eval/index.html).
apiVersion: batch/v1
kind: Job
metadata: {name: ans-eval}
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      initContainers:
        - name: scenes
          image: ans:latest
          args: ["--log-level", "warn", "scenes", "generate", "--split", "val", "--count", "14", "--seed", "1",
                 "--out", "/data"]
          volumeMounts: [{name: data, mountPath: /data}]
      containers:
        - name: eval
          image: ans:latest
          command: ["/bin/sh", "-c"]
          args:
            - >-
              ans --log-level warn server --scenes /data/val --envs 4 --name val --no-shm --domain 1 &
              ans eval --scenes /data/val --server val --policy ans --weights /run/ans --episodes 4 --envs 4
              --report /run/ans/eval --no-shm --domain 1 --wait 120; rc=$?; kill %1; exit $rc
          volumeMounts: [{name: data, mountPath: /data}, {name: run, mountPath: /run/ans}]
      volumes:
        - {name: data, emptyDir: {}}
        - {name: run, persistentVolumeClaim: {claimName: ans-run}}
