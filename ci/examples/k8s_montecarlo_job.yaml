# A Monte Carlo study of recoil as a Kubernetes Indexed Job (docs/montecarlo.md): pod k runs
# shard k+1 of 16 into a shared volume; a second Job (below) merges them once all succeeded.
# The merged montecarlo.json and samples.csv are byte-identical to a single run of the design.
#   kubectl apply -f ci/examples/k8s_montecarlo_job.yaml -l part=shards
#   kubectl wait --for=condition=complete job/recoil-mc-shards --timeout=2h
#   kubectl apply -f ci/examples/k8s_montecarlo_job.yaml -l part=merge
# The image holds /opt/recoil/build/recoil (e.g. built from this repository on debian:12).
apiVersion: v1
kind: ConfigMap
metadata:
  name: recoil-mc-design
  labels: {part: shards}
data:
  # The study as a configuration: the P-64 default with a [montecarlo] section. Every shard
  # reads this same file (merge checks that the designs and configuration hashes agree).
  study.toml: |
    name = "p64-mc"
    [limits]
    phi_max = "8 deg"
    F_h_max = "600 N"
    [montecarlo]
    samples = 1000000
    seed = 20261217
    sampler = "lhs"
    dist = """
    hand.k_hx = lognormal(1000 N/m, 1.3)
    hand.k_hy = lognormal(5000 N/m, 1.3)
    hand.k_hphi = lognormal(20 N m/rad, 1.3)
    hand.b_hx = lognormal(200 N s/m, 1.3)
    hand.b_hy = lognormal(150 N s/m, 1.3)
    hand.b_hphi = lognormal(0.5 N m s/rad, 1.3)
    breech.P_max = normal(8.6 kN, 0.25 kN)
    breech.t_m = normal(0.11 ms, 0.005 ms)
    spring.k = normal(1000 N/m, 40 N/m)
    spring.F_0 = normal(40 N, 4 N)
    """
    correlation = "breech.P_max, breech.t_m = 0.5"
---
apiVersion: batch/v1
kind: Job
metadata:
  name: recoil-mc-shards
  labels: {part: shards}
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimit: 4
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: shard
          image: registry.example.com/recoil:latest
          resources:
            requests: {cpu: "2", memory: 512Mi}
            limits: {cpu: "2", memory: 1Gi}
          command: ["/bin/sh", "-c"]
          args:
            - exec /opt/recoil/build/recoil montecarlo /design/study.toml -j 2 -q
              --shard $((JOB_COMPLETION_INDEX + 1))/16 -o /results/shard-$((JOB_COMPLETION_INDEX + 1))
          volumeMounts:
            - {name: results, mountPath: /results}
            - {name: design, mountPath: /design}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: recoil-mc-results}  # ReadWriteMany
        - name: design
          configMap: {name: recoil-mc-design}
---
# The merge (-l part=merge): once recoil-mc-shards has completed.
apiVersion: batch/v1
kind: Job
metadata:
  name: recoil-mc-merge
  labels: {part: merge}
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: merge
          image: registry.example.com/recoil:latest
          command: ["/bin/sh", "-c"]
          args:
            - exec /opt/recoil/build/recoil merge $(seq -f /results/shard-%g 1 16) -o /results/merged
          volumeMounts:
            - {name: results, mountPath: /results}
      volumes:
        - name: results
          persistentVolumeClaim: {claimName: recoil-mc-results}
