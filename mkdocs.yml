site_name: fotsm
site_description: Full-order terminal sliding mode control with neural-network adaptation, on a compiled sampled-data engine.
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - How-to guides:
      - The command line: cli.md
      - Experiment files: experiment-files.md
      - Monte Carlo sweeps, local and on Dask: sweeping.md
      - "Sweeps: where they run, how large": sweeps.md
      - Manipulators: manipulators.md
      - python-control: python-control.md
      - Controller files and a real loop: controller-files.md
      - "Real loops: noise, delay, actuator limits": real-loops.md
      - Tuning: tuning.md
      - Gymnasium environments: gym.md
      - C export: c-export.md
      - "Processor in the loop: an emulated Cortex-M4F": pil.md
      - "FMUs: Simulink, OpenModelica, HIL rigs": fmu.md
  - Explanation:
      - The paper's laws: paper-laws.md
      - What the paper claims, what was measured: claims.md
      - Architecture: architecture.md
      - Compiled kernels: kernels.md
      - "Metrics: what is measured": metrics.md
      - "Performance: where the time goes": performance.md
  - Gallery: gallery.md
  - API reference:
      - The package: reference/index.md
      - Manifold and network: reference/manifold.md
      - Plants: reference/systems.md
      - Controllers: reference/controllers.md
      - Simulation: reference/simulation.md
      - Metrics: reference/metrics.md
      - Files: reference/files.md
      - python-control: reference/interop.md
      - Sweeps, tuning, Gymnasium: reference/studies.md
      - Errors: reference/errors.md
  - Contributing: contributing.md
  - Changelog: changelog.md

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            show_symbol_type_heading: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
