# A SLURM cluster (hydra-submitit-launcher: pip install 'socialzoo[slurm]'): one SLURM job
# per setting, submitted as a job array from the login node:
#   python -m socialzoo.study run study_train hydra/launcher=study_slurm \
#       hydra.launcher.partition=cpu
# Resources per job come from the experiment (study.cpus_per_job, study.slurm_timeout_min,
# study.slurm_max_num_timeout); any field of submitit_slurm can be overridden the same way
# (hydra.launcher.account=..., hydra.launcher.qos=..., hydra.launcher.setup=[...]).
# Training jobs resume from last.pt, so a job that hits its time limit is requeued and
# continues (max_num_timeout requeues).
defaults:
  - submitit_slurm

timeout_min: ${oc.select:study.slurm_timeout_min,240}
cpus_per_task: ${oc.select:study.cpus_per_job,1}
mem_gb: ${oc.select:study.mem_gb,8}
nodes: 1
tasks_per_node: 1
max_num_timeout: ${oc.select:study.slurm_max_num_timeout,0}
array_parallelism: 256
partition: null
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
