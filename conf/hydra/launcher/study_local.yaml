# Local parallel jobs on this machine (hydra-joblib-launcher: pip install 'socialzoo[study]').
# The study's experiments use it by default. Jobs at once: study.jobs (the experiments set it
# from the cores: one per core, for evaluation and for training alike, as measured by
# benchmarks/concurrency.py); override with hydra.launcher.n_jobs=N.
defaults:
  - joblib

n_jobs: ${oc.select:study.jobs,-1}
