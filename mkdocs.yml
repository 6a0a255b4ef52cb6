# The documentation site: `make docs` builds it strict into site/ (docs/development.md).
site_name: viz-app
site_description: A browser tutor for a wind-profile Kalman filter and a mass/thrust particle filter on real flights
docs_dir: docs
exclude_docs: |
  hooks/
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

# Fills in the generated parts of the pages (the CLI reference, the limits table).
hooks:
  - docs/hooks/generated.py

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            show_submodules: false
            members_order: source
            heading_level: 2

markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences

# A broken link, a missing anchor or a page left out of the nav is a warning, so strict fails.
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - The browser app: guide/app.md
      - Instructors and classes: guide/instructors.md
  - Command line: cli.md
  - Flight data: data.md
  - Models:
      - Wind-profile Kalman filter: models/wind.md
      - Mass and thrust particle filter: models/mass.md
      - Mass filter evaluation: models/mass_evaluation.md
  - Reproducing the papers: reproduce.md
  - Core API: api.md
  - Development: development.md
