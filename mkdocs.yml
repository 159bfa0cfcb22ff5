site_name: bugjax
site_description: Bug algorithms for robot navigation on MuJoCo/MJX physics, vmapped in JAX
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
    - navigation.top
  palette:
    - scheme: default
      primary: indigo

nav:
  - Home: index.md
  - Tutorials:
      - Reproduce the study: tutorials/reproduce.md
      - Write your own bug algorithm: tutorials/own-algorithm.md
      - Debug one episode: tutorials/debug-episode.md
      - Explore a sweep in the browser: tutorials/explore.md
      - Noise models: tutorials/noise.md
      - Arenas from your own maps: tutorials/maps.md
      - On a GPU and on Ray: tutorials/gpu-ray.md
      - Train a navigator and compare it with the bugs: tutorials/learned.md
  - Results, versions and limits: results.md
  - API reference: api.md

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.inlinehilite

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
