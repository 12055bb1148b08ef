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
  sections:
  - file: methods_fast_quality
  - file: methods_numerics
- file: human
  sections:
  - file: figures/table1_joint_diameters
  - file: figures/fig1_human_hand
  - file: figures/human_sensitivity
- file: random_designs
  sections:
  - file: figures/fig2_posture
  - file: figures/fig3_procedure
  - file: figures/admissibility
  - file: figures/fig6a_monte_carlo
  - file: figures/fig7_routings
- file: optimisation
  sections:
  - file: figures/fig4_joint_centre
  - file: figures/fig5_tension_mcmc
  - file: figures/fig8_convergence
- file: results
  sections:
  - file: figures/fig6_optimised
  - file: figures/fig9_best_designs
  - file: figures/results_table
  - file: figures/what_remains
  - file: figures/evaluate_design
- file: calibration
  sections:
  - file: figures/calibration
- file: design_search
  sections:
  - file: figures/search
- file: assumptions_intro
  sections:
  - file: figures/assumptions
- file: installation
- file: own_parameters
- file: environment
  sections:
  - file: figures/environment
- file: glossary
