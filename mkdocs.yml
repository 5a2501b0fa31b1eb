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
      - Stochastic model and Monte Carlo: stochastic.md
      - Identification of the uncertainty: identification.md
      - Robust optimisation: robust-optimization.md
  - Reports and run folders: report.md
  - Monte Carlo on a cluster: cluster.md
  - Examples: examples.md
  - Configuration reference: configuration.md
  - Thesis typos and interpretations: interpretation.md
extra_css:
  - stylesheets/extra.css
