site_name: sc-envs
site_description: Spacecraft guidance and control benchmark — Gymnasium/PettingZoo environments and classical SCP, LQR and passivity baselines
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

exclude_docs: |
  *.py

nav:
  - Home: index.md
  - Environments:
      - envs/index.md
      - envs/Slew-v0.md
      - envs/MultiTargetPointing-v0.md
      - envs/MultiTargetPointing-v1.md
      - envs/OrbitRaise-v0.md
      - envs/OrbitRaise-v1.md
      - envs/areostationary_phasing_v0.md
      - envs/areostationary_phasing_v1.md
  - Reference policies: policies.md
  - Thesis problems: problems.md
  - Evaluation, bench and reports: evaluation.md
  - Training: training.md
  - Run on a cluster: cluster.md
  - "Tutorial: train and compare": tutorial/index.md
  - Reproducing the thesis: reproducing.md
  - Architecture: ARCHITECTURE.md
  - API reference:
      - reference/sc_envs.md
      - reference/baselines.md
      - reference/training.md

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [docs]
      check_paths: true

plugins:
  - search
  - gen-files:
      scripts:
        - docs/gen_env_pages.py
        - docs/gen_figures.py
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            # The docstrings are Google style with units in brackets; griffe's style
            # warnings (a missing type, "a, b:" on one line) are not errors of the pages.
            docstring_options: {warnings: false}
            extensions: [docs/griffe_units.py:UnitBrackets]
            show_submodules: true
            show_source: false
            members_order: source
            heading_level: 2
