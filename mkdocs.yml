# The docs site: `pip install -e ".[docs]"`, then `mkdocs serve` (or `mkdocs build --strict`,
# which the tests run: tests/test_docs.py). The command reference is generated from the
# command's own parser (docs/hooks.py), the API reference from the docstrings (mkdocstrings).
site_name: scotch-yoke-sim
site_description: Spring-balanced Scotch yoke drives simulated in MuJoCo
docs_dir: docs
site_dir: site
exclude_docs: |
  hooks.py
  notebooks/
  screenshots.py
hooks:
  - docs/hooks.py
theme:
  name: material
  features: [navigation.sections, navigation.top, content.code.copy, search.highlight]
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [docs]
      check_paths: true
  - toc:
      permalink: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            heading_level: 3
            members_order: source
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - First hour:
      - Installing: install.md
      - A tour in Python (notebook): tutorial.md
  - The study:
      - The model and the paper: model.md
      - The controller: controller.md
      - Verdicts: verdicts.md
      - Recordings: recordings.md
  - Design studies:
      - Spring imperfections: studies/spring-imperfections.md
      - Springs for a speed range: studies/design.md
      - Off-design speeds: studies/off-design.md
      - Tolerances: studies/tolerance.md
      - Controller horizons and rates: studies/controller-study.md
      - "Drive sizing: motor, bearings, duty": studies/drive-sizing.md
      - Optimising a design: studies/optimize.md
  - Using it:
      - Commands: commands.md
      - Command reference: reference/commands.md
      - Scenario files: scenarios.md
      - Sweeps: sweeps.md
      - Python: python.md
      - API reference: reference/api.md
  - Engineering:
      - Performance: performance.md
      - Reliability: reliability.md
      - Architecture: architecture.md
