# Jupyter Book 1.x configuration.  Everything is served locally: the book must
# render on a machine without network (tests/test_book_html.py, tests/test_browser.py).
title: "Handgrasp: a reproduction of Inouye & Valero-Cuevas (IJRR 2013)"
author: handgrasp contributors
copyright: ""
logo: ""
only_build_toc_files: true
exclude_patterns: [_build, "**.ipynb_checkpoints", README.md]

execute:
  # The notebooks in figures/ were executed by papermill (handgrasp build);
  # the book shows their outputs exactly as they are and never runs code.
  execute_notebooks: "off"

parse:
  myst_enable_extensions: [dollarmath, amsmath]

html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  use_download_button: true          # downloads the local .ipynb/.md source, no network
  use_multitoc_numbering: false
  favicon: ""
  analytics: {}
  comments:
    hypothesis: false
    utterances: false
  home_page_in_navbar: true

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  colab_url: ""
  deepnote_url: ""
  thebe: false

repository:
  url: ""

latex:
  latex_documents:
    targetname: handgrasp.tex

sphinx:
  local_extensions:
    offline_mathjax: _ext
    handgrasp_book: _ext       # verdict box, badges, rerun commands, alt texts, local plotly.js
  config:
    html_show_copyright: false
    html_show_sphinx: false
    html_last_updated_fmt: null
    nb_merge_streams: true
    # Markdown outputs (figure provenance lines, download lists) may use MyST roles such as
    # {download}, so the files they name are copied into the book.
    nb_render_markdown_format: myst
