# The documentation site: `pip install -e ".[docs]"`, then `mkdocs serve` (preview) or
# `mkdocs build --strict -d "$(mktemp -d)"` (what CI runs; never commit site/; never add -q:
# mkdocs 1.6 then neither prints nor counts the warnings, and strict passes).
site_name: vmsctl
site_description: >-
  A MuJoCo benchmark harness for robust hierarchical tracking control of vehicle-manipulator
  systems (Dyrhaug et al. 2023)
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

# Every check a warning, so that `--strict` fails on it: a page left out of the nav (mkdocs
# reports those only as INFO by default), a link to a missing page or anchor, an absolute link.
validation:
  omitted_files: warn
  not_found: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Implementation choices: implementation.md
  - Plants: plants.md
  - Known model: known-model.md
  - Disturbances and plant gains: disturbances-and-gains.md
  - The space scenario: space-scenario.md
  - Baselines:
      - baselines.md
      - Full comparison table: baselines/baselines.md
  - Claims: claims.md
  - Cross-plant results: results.md
  - Statistics over seeds: statistics.md
  - Tuning:
      - tuning.md
      - Tuned sets as shipped: tuning-notes.md
  - Status and warnings: status-and-warnings.md
  - The regression gate: gate.md
  - Robustness: robustness.md
  - Reports: reports.md
  - Results in SQL: results-sql.md
  - Python API: python-api.md
  - Tracking: tracking.md
  - Video: video.md
  - Outputs: outputs.md
  - Launchers: launchers.md
  - Performance: performance.md
  - Design: design.md
  - Changelog: changelog.md
