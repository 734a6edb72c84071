# Jupyter Book 1.x configuration (jupyter-book==1.0.4.post1).
title: "Matched-integrator HNNs: a reproduction"
author: hnnbook developers
copyright: "2026"
only_build_toc_files: true
# Virtual environments inside the checkout (.venv, venv, env: what `python -m venv` and `uv venv`
# make) ship Markdown files of their own; Sphinx must not read them.
exclude_patterns: ["chapters/*.ipynb", "_build", "README.md", "benchmarks", "data", "tests", ".ci", ".pytest_cache",
                   "**/.ipynb_checkpoints", ".venv", "venv", "env", ".env", "**/site-packages", "**/pyvenv.cfg", "_store"]

execute:
  # Every build executes every chapter; a failing cell fails the build.
  execute_notebooks: force
  timeout: 3600
  allow_errors: false

html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false

sphinx:
  config:
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    # Tables from hnnbook.book are Markdown outputs: render them with MyST (tables, maths).
    nb_render_markdown_format: myst
    # Maths renders offline: MathJax 3 is vendored under _static/mathjax.
    mathjax_path: mathjax/es5/tex-mml-chtml.js
    html_static_path: ["_static"]
    html_show_copyright: false
