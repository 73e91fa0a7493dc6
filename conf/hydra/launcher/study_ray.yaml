# Ray (hydra-ray-launcher: pip install 'socialzoo[ray]'): one Ray task per setting.
# RAY_ADDRESS unset starts a local Ray; RAY_ADDRESS=auto (or host:port) joins a running
# cluster (start it with `ray start --head` / `ray up cluster.yaml`):
#   RAY_ADDRESS=auto python -m socialzoo.study run study_test hydra/launcher=study_ray
# CPUs per task come from the experiment (study.cpus_per_job).
defaults:
  - ray

ray:
  init:
    address: ${oc.env:RAY_ADDRESS,null}
  remote:
    num_cpus: ${oc.select:study.cpus_per_job,1}
