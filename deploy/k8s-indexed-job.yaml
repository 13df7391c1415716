# One pod per tree of the paper preset (3 trees), as a Kubernetes Indexed Job: pod I runs
# `xtask train --tree I`, from JOB_COMPLETION_INDEX. The data and the outputs are on a shared
# volume (a ReadWriteMany claim). When the Job has succeeded, `forest-join` (the Job below)
# joins the three files into the forest one `xtask train` would have written.
apiVersion: batch/v1
kind: Job
metadata:
  name: handpose-forest-trees
spec:
  completionMode: Indexed
  completions: 3
  parallelism: 3
  backoffLimit: 6
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: train
          # An image with the repository's release build of xtask at /handpose.
          image: registry.example/handpose:latest
          workingDir: /handpose
          command: ["/bin/sh", "-c"]
          args:
            - >-
              target/release/xtask train --data /data/synth --preset paper
              --tree "$JOB_COMPLETION_INDEX"
              --checkpoint /data/ckpt/tree-$JOB_COMPLETION_INDEX
              $( [ -f /data/ckpt/tree-$JOB_COMPLETION_INDEX/checkpoint.bin ] && echo --resume )
              --out /data/out/tree-$JOB_COMPLETION_INDEX.forest
          resources:
            requests: { cpu: "8", memory: 16Gi }
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: handpose-data }
---
# Run once the Job above has succeeded (e.g. `kubectl wait --for=condition=complete
# job/handpose-forest-trees` and then `kubectl apply` this one).
apiVersion: batch/v1
kind: Job
metadata:
  name: handpose-forest-join
spec:
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: join
          image: registry.example/handpose:latest
          workingDir: /handpose
          command: ["target/release/xtask", "forest-join",
                    "/data/out/tree-0.forest", "/data/out/tree-1.forest",
                    "/data/out/tree-2.forest", "--out", "/data/out/paper.forest"]
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: handpose-data }
