site_name: mr-suspension-env
site_description: A Gymnasium benchmark for semi-active suspension control with a magnetorheological damper
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - toc:
      permalink: true
# docs/tables.py writes the pages' tables; it is not a page
exclude_docs: |
  tables.py
  __pycache__/
  results/**
  !results/**/*.png
  shipped/**
  !shipped/**/*.png
nav:
  - Overview: index.md
  - The environment: environment.md
  - The half and full car: vehicles.md
  - The damper models: dampers.md
  - Classical controllers: controllers.md
  - Sensors and the Kalman filter: estimation.md
  - Stable-Baselines3 agents: agents.md
  - The benchmark: benchmark.md
  - Performance: performance.md
  - Architecture: architecture.md
  - Versions, API and citing: api.md
