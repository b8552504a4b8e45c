# The documentation site: `pip install ".[docs]"` (or the docs extra's packages), then
# `mkdocs serve`, or `mkdocs build --strict` as CI does. A new page is one file under
# docs/ and one line in `nav`. The API pages render the docstrings of the installed
# package (the compiled arm5dof._core included), so install the package first.
site_name: arm5dof
site_description: Kinematics of serial robot arms with a Rust core
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
      primary: indigo

extra_css:
  - stylesheets/extra.css

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      check_paths: true

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [python]
          options:
            # The compiled _core: types from its .pyi stub, docstrings from the
            # installed module (they exist at run time only), merged by this extension.
            # Then one table row per parameter, with its type and default (see there).
            extensions:
              - tools/griffe_runtime_docstrings.py:RuntimeDocstrings
              - tools/griffe_parameter_rows.py:ParameterRows
            docstring_style: google
            docstring_options:
              warn_unknown_params: false  # "vmax, amax: ..." documents two at once
              warn_missing_types: false
              returns_multiple_items: false  # a Returns section is one description
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            inherited_members: true
            filters: ["!^_"]
            separate_signature: true
            show_signature_annotations: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The paper, walked through: paper.md
  - Guides:
      - Arms and arm files: guides/arms.md
      - URDF arms, base and tool: guides/urdf.md
      - Robot files (xacro, SRDF, MJCF, URDF out): guides/robot-files.md
      - Forward kinematics: guides/fk.md
      - Workspace and reachability maps: guides/workspace.md
      - Capability maps and base placement: guides/capability.md
      - Inverse kinematics: guides/ik.md
      - Collisions: guides/collisions.md
      - Trajectories: guides/trajectories.md
      - Plots: guides/plots.md
      - The browser viewer: guides/viewer.md
      - Command line: guides/cli.md
  - API reference:
      - Arm and IK results: api/arm.md
      - Workspace: api/workspace.md
      - Paths: api/paths.md
      - Trajectories: api/trajectories.md
      - Capability maps: api/capability.md
      - Plots: api/plot.md
      - Viewer: api/view.md
      - The paper's analysis: api/paper.md
      - Errors: api/errors.md
  - Architecture: architecture.md
  - Performance: performance.md
