site_name: reachbench
site_description: A reproducible benchmark harness and paper-replication suite for goal-conditioned robot reaching.
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
markdown_extensions:
  - tables
  - admonition
  - toc: {permalink: true}
  - pymdownx.highlight
  - pymdownx.superfences:
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options: {show_source: false, docstring_style: google, show_root_heading: true, members_order: source}
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Fidelity: fidelity.md
  - Algorithms, envs, protocol: algorithms.md
  - Command line:
      - How the commands fit: cli.md
      - Reference: cli-reference.md
  - Suite files:
      - How they work: suites.md
      - Every key: file-reference.md
  - Reports and statistics: reports.md
  - Tuning: tuning.md
  - Ray: ray.md
  - Run logs: run-logs.md
  - Architecture: architecture.md
  - How-to:
      - Add an algorithm: plugins.md
      - Add a claim: howto/add-a-claim.md
      - Change the report: howto/change-the-report.md
  - Plugin API: api.md
  - The reference:
      - Its logs, pull, verify, compare: reference.md
      - Provenance: replication.md
  - Studies:
      - Speed: speed.md
      - The planner benchmark: planner-benchmark.md
      - The tuned variant: tuning/alg2-fast/index.md
