# A Slurm cluster through Hydra's submitit plugin (hydra-submitit-launcher, installed with cable-yaw).
#   cable-yaw run -m +experiment=ambiguities hydra/launcher=slurm hydra.launcher.partition=cpu
# One cable-yaw run needs one core, < 1 GB and about a second (150 s scenario, warm numba cache);
# array_parallelism bounds how many run at once. Numba compiles on the first job of each node
# unless NUMBA_CACHE_DIR points to a shared, writable folder (set it in your job environment).
# Every field of the plugin can be overridden: see `cable-yaw run hydra/launcher=slurm --cfg hydra`.
# Without Slurm accounting (no slurmdbd) submitit warns "Bypassing sacct error" while it waits: harmless
# for jobs that finish, but it cannot see a job Slurm killed first (README, Slurm). `make slurm-test`
# runs this file on a real (single-node) cluster.
defaults:
  - submitit_slurm

timeout_min: 30
cpus_per_task: 1
mem_gb: 2
tasks_per_node: 1
nodes: 1
array_parallelism: 64
partition: null  # set hydra.launcher.partition=NAME for your cluster
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
