# The docs site: pip install ".[docs]" && mkdocs serve   (CI: mkdocs build --strict)
site_name: geyer_env
site_description: >-
  Geyer & Herr (2010) neuromuscular reflex walker in MuJoCo, with a Gymnasium environment,
  Optuna reflex optimisation and gait analysis
docs_dir: docs
# docs/hooks.py adds experiments/ (write-ups, figures, scripts, the notebook) and the reference
# data's PROVENANCE.md to the site at their repository paths, and points links at them
hooks:
  - docs/hooks.py
exclude_docs: |
  /hooks.py
  __pycache__/
watch:
  - experiments
  - geyer_env
  - controllers

theme:
  name: material
  font: false          # system fonts: the site loads nothing from other hosts
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - toc.follow
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
      toggle:
        icon: material/brightness-4
        name: Dark mode
    - scheme: slate
      primary: indigo
      toggle:
        icon: material/brightness-7
        name: Light mode

extra_css:
  - stylesheets/extra.css

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:       # prose docstrings: no per-parameter sections to check
              warn_unknown_params: false
              warn_missing_types: false
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            show_submodules: false
            members_order: source
            heading_level: 2
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
  - mkdocs-jupyter:
      include: ["*.ipynb"]
      execute: false     # committed executed; rendered as it is
      cache: false       # nothing written into the checkout
      include_source: true
      ignore_h1_titles: true   # the nav's title, not the notebook's first heading

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - The model: model.md
  - Commands: commands.md
  - Gymnasium environment: environment.md
  - Parameters and conditions: parameters-and-conditions.md
  - Optimisation and storages: optimisation.md
  - Gait analysis:
      - Analysis and conventions: gait-analysis.md
      - Reference data: geyer_env/reference/PROVENANCE.md
  - Ageing, pathologies and devices: ageing-and-devices.md
  - Performance: performance.md
  - Experiments:
      - Index: experiments.md
      - A human young gait (in progress): experiments/human_gait.md
      - The young set (young-1.3-thesis): experiments/young_1_3.md
      - The aged sets: experiments/aged_sets.md
      - Ageing over three seeds: experiments/aged_seeds.md
      - Does the fitness decide the trends?: experiments/aged_fitness.md
      - Spasticity: experiments/spasticity.md
      - Ankle exoskeleton on the aged models: experiments/exo_aged.md
      - Exoskeleton trained in exo mode: experiments/exo_rl.md
      - Is a 1 ms step a fair proxy?: experiments/timestep_proxy.md
      - Trend consensus: experiments/trend_consensus.md
      - Trend reachability: experiments/trend_reach.md
      - Joint power by phase: experiments/power_distribution.md
      - Young power survey: experiments/young_power_survey.md
  - API reference:
      - Simulation and environment: api/simulation.md
      - Model and controller: api/model.md
      - Conditions: api/conditions.md
      - Optimisation: api/optimize.md
      - Gait analysis: api/analysis.md
  - The aged-versus-young notebook: experiments/aged_vs_young.ipynb
  - Project: project.md
