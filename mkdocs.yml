site_name: fotsm
site_description: Full-order terminal sliding mode control with neural-network adaptation, on a compiled sampled-data engine.
docs_dir: docs
site_dir: site
strict: true
# The site works opened as files (site/index.html): links to pages, not folders, and the
# search and MathJax served from it (the offline plugin, hooks/mathjax.py).
use_directory_urls: false
exclude_docs: |
  hooks/
hooks:
  - docs/hooks/mathjax.py
# Every warning below fails the strict build: a link to a page or anchor that does not exist,
# a link to a folder (a browser opening files shows a listing), a page left out of the nav.
validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    absolute_links: warn
    unrecognized_links: warn
    anchors: warn

theme:
  name: material
  font: false  # the system's fonts: no request to a font service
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
      - "Real loops, every table":
          - Case 1: figures/robustness/robustness_case1.md
          - Case 2: figures/robustness/robustness_case2.md
          - Case 3: figures/robustness/robustness_case3.md
          - Case 4: figures/robustness/robustness_case4.md
          - The two-link arm: figures/robustness/robustness_manipulator.md
      - "Digital sliding mode: the implicit sign": digital-sliding-mode.md
      - "Digital sliding mode, every table":
          - Case 1: figures/discretization/discretization_case1.md
          - Case 2: figures/discretization/discretization_case2.md
          - Case 3: figures/discretization/discretization_case3.md
          - Case 4: figures/discretization/discretization_case4.md
          - The two-link arm: figures/discretization/discretization_manipulator.md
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

extra:
  # The offline plugin's Web Worker shim for file://, served from the site (not from a CDN).
  polyfills:
    - javascripts/iframe-worker-shim.js

extra_javascript:
  - javascripts/mathjax.js
  - javascripts/mathjax/tex-svg.js

plugins:
  - search
  - offline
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
