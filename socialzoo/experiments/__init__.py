"""The study's experiments, above the learning layers: evaluation runs and their lockstep
batches, the study's plans, launches, reports and figures, the findings, model cards and
plots, and the Hydra resolvers of the configs."""
