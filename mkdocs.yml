# The documentation site: `pip install -e ".[docs]" && mkdocs build --strict`
# (tests/test_docs.py builds it into a temporary folder and fails on any warning:
# a broken link or anchor, a missing API reference, a page left out of the nav).
site_name: jaxgear
site_description: Differentiable dynamics of electric-vehicle gear trains (Donmez & Kahraman 2024) in JAX
docs_dir: docs
site_dir: site

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: blue grey

# notebooks/*.ipynb (at the top level, not in docs/) are added as pages by this hook,
# so the notebooks are not kept twice in git
hooks:
  - docs/hooks.py

exclude_docs: |
  hooks.py
  __pycache__/

validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  - mkdocs-jupyter:
      include: ["notebooks/*.ipynb"]
      execute: false          # rendered from their stored outputs
      cache: false
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: google   # Args:, Returns:, Attributes:, Raises: sections; the rest prose
            docstring_options:
              warn_missing_types: false    # the types are in the signatures and the prose (SI units)
              warn_unknown_params: false   # "rpm_min, rpm_max:" documents two parameters in one row
              returns_multiple_items: false   # a Returns: section is prose, one item
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_symbol_type_heading: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: false
            members_order: source
            show_if_no_docstring: false
            heading_level: 2

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - Gear trains and the TOML files: guide/gear-trains.md
      - Conventions: guide/conventions.md
      - The command line: guide/command-line.md
      - Steady-state sweeps: guide/sweeps.md
      - Periodic orbits and bifurcations: guide/orbits.md
      - Drive-regen transients: guide/transients.md
      - Tooth contact: guide/contact.md
      - Sensitivity and optimisation: guide/sensitivity.md
      - Design studies: guide/studies.md
      - "Design studies: the reference": study.md
      - The paper's figures: gallery.md
  - The model's equations: model.md
  - "Beyond torsion: the coupled model": coupled.md
  - Notebooks:
      - notebooks/index.md
      - Quickstart: notebooks/01_quickstart.ipynb
      - Gradient sensitivity: notebooks/02_gradient_sensitivity.ipynb
      - Inertia optimisation: notebooks/03_inertia_optimisation.ipynb
      - Ripple design: notebooks/04_ripple_design.ipynb
      - Bifurcations: notebooks/05_bifurcations.ipynb
      - Tolerance study: notebooks/06_tolerance_study.ipynb
      - Coupled bearings: notebooks/07_coupled_bearings.ipynb
  - Benchmarks: benchmarks.md
  - Architecture: architecture.md
  - API reference:
      - api/index.md
      - Gear trains and models: api/model.md
      - Linear analyses: api/linear.md
      - The coupled model: api/coupled.md
      - Simulation, sweeps, transients: api/dynamics.md
      - Periodic orbits: api/periodic.md
      - Tooth contact: api/contact.md
      - Sensitivity and design: api/design.md
      - Design studies: api/study.md
      - Files and errors: api/files.md
