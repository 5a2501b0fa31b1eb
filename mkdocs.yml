site_name: drillstring
site_description: Nonlinear, stochastic dynamics of oil-well drill strings (Ritto, Sampaio & Soize, 2010)
docs_dir: docs
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
  palette:
    primary: indigo
# The configuration reference is generated from drillstring.config at every build.
hooks:
  - docs/hooks/config_reference.py
exclude_docs: |
  hooks/
plugins:
  - search
  # docs/api.md: the API reference, generated from the numpydoc docstrings of src/drillstring
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            docstring_section_style: table
            heading_level: 3
            show_root_heading: true
            show_root_full_path: false
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.details
validation:
  nav:
    omitted_files: info    # a page not yet in the nav is not an error
    not_found: warn
  links:
    not_found: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Analyses:
      - Modal analysis: modal-analysis.md
      - Nonlinear internal forces (3D): nonlinear-forces.md
      - Full 3D dynamics: full-dynamics.md
      - Convergence and parameter studies: convergence-and-studies.md
      - Axial-torsional dynamics: dynamics.md
      - The top drive and its controller: top-drive.md
      - Bit-rock laws and calibration: bit-rock-laws.md
      - Stochastic model and Monte Carlo: stochastic.md
      - Identification of the uncertainty: identification.md
      - Measured records: measured-records.md
      - Robust optimisation: robust-optimization.md
      - Torque and drag (deviated wells): torque-drag.md
      - Deviated-well dynamics (friction along the string): deviated-dynamics.md
  - Python API: python-api.md
  - Reports and run folders: report.md
  - Monte Carlo on a cluster: cluster.md
  - Reliability: reliability.md
  - Start-up and timings: performance.md
  - Examples: examples.md
  - Configuration reference: configuration.md
  - API reference: api.md
  - Thesis typos and interpretations: interpretation.md
extra_css:
  - stylesheets/extra.css
