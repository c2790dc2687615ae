site_name: lighting_demo
site_description: The lighting-model lecture as switchable GLSL stages, checked pixel by pixel
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Scene files: scene-files.md
  - Commands: commands.md
  - Teaching: teaching.md
  - Labs: lab.md
  - Checking: checking.md
  - Numerics: numerics.md
  - Performance: performance.md
  - Design: design.md
  - Contributing: contributing.md
# bench.md is the bench's own output, included whole into performance.md
exclude_docs: |
  bench/bench.md
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [docs]
      check_paths: true
validation:
  links:
    anchors: warn
