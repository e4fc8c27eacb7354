# The documentation site: the pages of docs/ and an API reference generated from the
# docstrings. Build: `.venv/bin/mkdocs build --strict` (after `pip install -e ".[docs]"`);
# .ci/run builds it so, where a broken link or a public name without a docstring fails.
site_name: reach-bench
site_description: Benchmark suite for episodic policy search on a MuJoCo 5-link arm
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  *.py
# the lab's pages are reached from its notebook page (lab/index.md), not the navigation
not_in_nav: |
  /lab/*.md
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.highlight
  - pymdownx.superfences
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            # the docstrings group parameters ("dim, mean, sigma: ..."): not a fault here
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: true
            extensions:
              - docs/require_docstrings.py
              - docs/sphinx_roles.py
nav:
  - Home: index.md
  - The v1 protocol: protocol.md
  - How-to:
      - Run a sweep: howto/sweep.md
      - Resume a sweep: howto/resume.md
      - Run on a Ray cluster: howto/ray.md
      - Add your own optimiser: howto/own-optimizer.md
      - Export the results: howto/export.md
      - Place your optimiser on the v1 board: howto/v1-board.md
      - Publish your runs as an archive: howto/contribute-archive.md
      - Where a new part goes: howto/extend.md
  - The optimisers: optimizers.md
  - Instances: instances.md
  - Bad inputs: bad-inputs.md
  - Reference:
      - CLI: reference/cli.md
      - Python API (overview): reference/api.md
      - "API: more": reference/api/more.md
      - "API: dmp": reference/api/dmp.md
      - "API: suite": reference/api/suite.md
      - "API: renders": reference/api/renders.md
  - Results:
      - results/index.md
      - results/main-job.md
      - results/speed.md
      - results/budgets.md
      - results/thesis-viapoint.md
      - results/baselines.md
      - results/scaling-sample.md
      - results/rank-stability.md
      - results/arm-family.md
      - results/heldout-structured.md
      - results/bench-scaling.md
      - results/field-baselines.md
  - Lab notebook: lab/index.md
