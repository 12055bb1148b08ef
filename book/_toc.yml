# Table of contents of the book.
#
# A chapter page (book/<page>.md) is followed by the notebooks it introduces.
# Each notebook is listed as figures/<name>: the papermill output of
# notebooks/<name>.ipynb, written by `handgrasp build`.  The build runs the
# notebooks in this order (environment last) and fails (-W) on an entry whose
# notebook does not exist, so add a notebook's line when the notebook lands:
#
#   - file: <chapter page>
#     sections:
#     - file: figures/<notebook name>
#
format: jb-book
root: intro
chapters:
- file: methods
- file: human
- file: random_designs
- file: optimisation
- file: results
- file: assumptions
- file: own_parameters
- file: environment
  sections:
  - file: figures/environment
