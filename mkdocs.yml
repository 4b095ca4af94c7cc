site_name: extjac
site_description: Repeatable inverse kinematics for redundant robots, extended Jacobian algorithms that approximate the Jacobian pseudo-inverse.
docs_dir: docs
strict: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The paper reproduced: paper.md
  - How the designs work: designs.md
  - Any robot: robots.md
  - Fits at scale: scale.md
  - The fixed-rate loop: controller.md
  - In pink: pink.md
  - Performance: performance.md
  - Troubleshooting: troubleshooting.md
  - Examples: examples.md
  - Extending extjac: extending.md
  - Reference:
      - Command line: cli.md
      - Python API: api.md

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  # formulas stay TeX, readable as they are: the site loads nothing from elsewhere
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences

# the command-line reference is generated from the argparse parsers at build time
hooks:
  - docs/hooks/cli_reference.py

exclude_docs: |
  hooks/

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            # the docstrings document related parameters together ("rtol, atol: ...")
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            heading_level: 3
