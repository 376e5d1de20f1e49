# the documentation site: pip install -e ".[docs]" && mkdocs build --strict (into site/)
site_name: jtfsim
site_description: A MuJoCo testbed for direct-drive joints with H-infinity positive joint torque feedback
docs_dir: docs
site_dir: site
strict: true
theme:
  name: mkdocs
  navigation_depth: 3
  highlightjs: false  # nothing fetched from elsewhere: the site browses offline
hooks:
  - scripts/docs_nav.py  # the navigation: every docs/*.md, in reading order
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - fenced_code
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 3
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    unrecognized_links: warn
