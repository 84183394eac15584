site_name: armpa_opt
site_description: Mission-motion planning of autonomous underwater vehicles (ARMPA) with exact-solver baselines
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy

# the study stores are data, not pages
exclude_docs: |
  results/

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.details

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              # a Returns section is one description, its lines wrapped at the same indent
              returns_multiple_items: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            heading_level: 2
            merge_init_into_class: true
            filters: ["!^_"]

validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

nav:
  - Home: index.md
  - Architecture: architecture.md
  - Layers:
      - World: world.md
      - Currents from ocean models: currents.md
      - Mission: mission.md
      - Motion: motion.md
      - Synchron: synchron.md
  - Formulations: formulations.md
  - Command line: cli.md
  - Examples: examples/README.md
  - Performance: performance.md
  - Studies:
      - studies/index.md
      - studies/binding_gap.md
      - studies/ch5_montecarlo.md
      - studies/ch5_scaling.md
      - studies/ch6_scenario1.md
      - studies/ch6_scenario2.md
      - studies/ch7_montecarlo.md
      - studies/exact_gap.md
      - studies/memetic_generalisation.md
      - studies/motion_multimodal.md
      - studies/motion_vs_nlp.md
      - studies/oplib.md
      - studies/oplib_memetic.md
      - studies/orienteering_benchmarks.md
      - studies/perf.md
      - studies/synchron_ablation.md
      - studies/zermelo.md
  - API reference:
      - api/index.md
      - Top-level API: api/armpa_opt.md
      - core: api/core.md
      - world: api/world.md
      - optim: api/optim.md
      - mission: api/mission.md
      - motion: api/motion.md
      - synchron: api/synchron.md
      - studies: api/studies.md
