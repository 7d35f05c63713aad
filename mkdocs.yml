site_name: gull-landing
site_description: >-
  The landing of a seagull (Eisaki et al., arXiv:1903.07541) as research software: the paper's
  point-mass lift/drag model, its sweep and fit, Gymnasium environments, agents and an oracle.
docs_dir: docs
strict: true
# The pages of the former flat layout, whose content now lives in the pages of the nav; they are
# left out of the site until they are deleted.
validation:
  anchors: warn

theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
    - navigation.top
    - search.highlight
    - toc.follow

hooks:
  - docs/hooks/cli_reference.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            extensions:
              - docs/hooks/griffe_sphinx_roles.py:SphinxRolesToMarkdown
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_signature_annotations: true
            separate_signature: true
            line_length: 100
            heading_level: 3
            members_order: source
            merge_init_into_class: true
            show_if_no_docstring: false
            show_submodules: false
            filters: public

markdown_extensions:
  - abbr
  - admonition
  - attr_list
  - def_list
  - footnotes
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  - pymdownx.superfences

nav:
  - Getting started: index.md
  - How-to guides:
      - Your own flight: how-to/own-flight.md
      - Another bird: how-to/another-bird.md
      - A scenario file: how-to/scenario-file.md
      - Train and evaluate an agent: how-to/train-evaluate.md
      - The best landing (gull oracle): how-to/oracle.md
      - Sweeps on a cluster: how-to/cluster.md
  - Reference:
      - GullLanding-v0: reference/gullanding-v0.md
      - GullLanding-v1: reference/gullanding-v1.md
      - The gull command: reference/cli.md
      - Python API: reference/api.md
      - File formats: reference/file-formats.md
      - Architecture: reference/architecture.md
  - Explanation:
      - The model: explanation/model.md
      - The reference flight: explanation/reference-flight.md
      - The wind-aware fit: explanation/fit.md
      - The oracle: explanation/oracle.md
      - The causal MPC and the gap: explanation/mpc.md
      - Agents: explanation/agents.md
      - Security, outputs and errors: explanation/security.md
      - Benchmarks: explanation/benchmarks.md
  - Results: results.md
