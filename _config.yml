# Jupyter Book 1.x configuration (jupyter-book==1.0.4.post1).
title: "Matched-integrator HNNs: a reproduction"
author: hnnbook developers
copyright: "2026"
only_build_toc_files: true
# Virtual environments inside the checkout (.venv, venv, env: what `python -m venv` and `uv venv`
# make) ship Markdown files of their own; Sphinx must not read them.
exclude_patterns: ["chapters/*.ipynb", "_build", "README.md", "CHANGELOG.md", "benchmarks", "data", "tests", ".ci",
                   ".pytest_cache", "**/.ipynb_checkpoints", ".venv", "venv", "env", ".env", "**/site-packages",
                   "**/pyvenv.cfg", "_store", "_vendor", "_ext", "_scratch", ".git"]

execute:
  # Every build executes every chapter; a failing cell fails the build.
  execute_notebooks: force
  timeout: 3600
  allow_errors: false

# The paper and the works the chapters cite (sphinxcontrib-bibtex; the list is chapters/references.md).
bibtex_bibfiles:
  - references.bib

# The repository's address: set it (your fork's, say) and the book's extension switches on the
# pages' repository, issues and edit buttons (Jupyter Book refuses them without an address, so
# they stay off below); README, "Repository buttons, citation, downloads".
repository:
  url: ""
  branch: main

html:
  # a favicon, so a browser's automatic request for one does not end in a 404 (a console error)
  favicon: _static/favicon.svg
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false

launch_buttons:
  thebe: false

sphinx:
  local_extensions:
    # one script load per script; the executed notebook in each page's download menu
    hnnbook_pages: _ext/
  config:
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    # Tables from hnnbook.book are HTML outputs (with a Markdown and a text form beside them).
    nb_render_markdown_format: myst
    # Maths renders offline: MathJax 3 is vendored under _vendor/_static/mathjax, copied by
    # html_extra_path (Jupyter Book would register every .js under a static path a second time).
    mathjax_path: mathjax/es5/tex-mml-chtml.js
    html_extra_path: ["_vendor"]
    html_show_copyright: false
    bibtex_reference_style: author_year
    # the light theme (pydata-sphinx-theme logs a console error when no mode is set)
    html_context:
      default_mode: light
