site_name: socialzoo
site_description: PettingZoo environments and torchrl training for social robot navigation among ORCA / SFM / HSFM crowds
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
hooks:
  - docs/hooks/env_card.py
exclude_docs: |
  hooks/
  reproduction/**/*.md
  reproduction/**/*.csv
  reproduction/**/*.json
  realism/results/
  obstacles/
not_in_nav: |
  reproduction/
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            docstring_options:
              warn_unknown_params: false    # "a, b: as f()" groups several parameters
              warn_missing_types: false     # types live in the signatures
nav:
  - Home: index.md
  - Environment card: environment.md
  - Tutorials:
      - First rollout: tutorials/first_rollout.md
      - Evaluate a policy: tutorials/evaluate.md
      - Train a robot policy: tutorials/train.md
      - A learned crowd: tutorials/learned_crowd.md
      - The study: tutorials/study.md
      - A cluster sweep: tutorials/cluster_sweep.md
      - Off-the-shelf RL (SB3): tutorials/off_the_shelf_rl.md
      - Other libraries: tutorials/ecosystem.md
  - Figures: figures.md
  - Realism (ETH/UCY): realism.md
  - Performance: performance.md
  - API reference:
      - Environments: api/envs.md
      - Simulator: api/sim.md
      - Scenarios: api/scenarios.md
      - Metrics: api/metrics.md
      - Networks: api/networks.md
      - Policies: api/policies.md
      - Training: api/rl.md
      - Evaluation and study: api/evaluation.md
