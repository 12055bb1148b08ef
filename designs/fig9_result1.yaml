# IJRR Fig. 9, Result #1: the paper's best optimised design (the paper: GQ 34.8 N), as read from the figure.
#
# What the figure gives, and where it comes from:
#   signs       the tendon layout drawings, digitised into data/paper_routings.csv
#               (handgrasp.published.routing_signs("fig9_result1", finger)); tendons numbered by the
#               order of their arrowheads, top to bottom. Per-tendon confidence is medium or low where
#               lines converge in bundles (see data/paper_routings.provenance.json, "uncertain"); the
#               thumb's flexion side is inferred and the ab-ad side is a drawing convention.
#   tensions_N  the maximal-tension bars, digitised into data/paper_fig9_tensions.csv
#               (handgrasp.published.fig9_tensions(); about +-0.5 N index, +-0.3 N thumb), so their sums
#               miss the paper's 764 / 478 N by the reading error.
# What it does not give, and what this file uses instead:
#   centres     0 (centred joints): the optimised joint centres are not printed (the layouts are
#               only "roughly to scale"), so step 1 of the optimisation is not represented here;
#   posture_deg the posture and contacts IJRR Fig. 2 draws, as in params/paper.yaml;
#   links_m, joint_diameters_mm  the Shadow Hand link lengths and IJRR Table 1, as in the paper.
# With these gaps the file scores far below the paper's 34.8 N: it reproduces the drawn routing and
# tension bars, not the optimised design. Score it:  .venv/bin/handgrasp evaluate designs/fig9_result1.yaml
kind: robot
name: IJRR Fig. 9 result 1 (as read)
description: routing and tension bars digitised from IJRR Fig. 9; joint centres not printed, set to 0

grasp: {}                # the paper's settings (params/paper.yaml)

index:                   # joints: MCP ab-ad, MCP flex, PIP, DIP; 7 tendons (N+3)
  links_m: [0.0, 0.045, 0.025, 0.026]   # m, Shadow Hand
  posture_deg: [0.0, -0.1, 44.9, 46.1]  # deg, as drawn in IJRR Fig. 2 (params/paper.yaml)
  joint_diameters_mm: [10.9, 21.0, 9.25, 5.14]  # mm, IJRR Table 1
  signs:                 # + flexion / abduction side, - extension / adduction side, 0 not crossed
    - "- + - + - + -"  # MCP ab-ad
    - "- - - 0 + + +"  # MCP flex
    - "- - 0 0 0 + +"  # PIP
    - "- 0 0 0 0 0 +"  # DIP
  centres: [0.0, 0.0, 0.0, 0.0]         # not printed in Fig. 9
  tensions_N: [118.7, 63.3, 6.2, 73.2, 90.0, 161.4, 251.7]   # N, sum 764.5 (paper constraint 764)
  contact_position: 0.973
  contact_tilt_deg: 28.8

thumb:                   # joints: CMC ab-ad, CMC flex, MP ab-ad, MP flex, IP; 8 tendons (N+3)
  links_m: [0.0, 0.038, 0.0, 0.032, 0.0275]
  posture_deg: [45.0, 0.0, 0.0, 10.3, 21.5]
  joint_diameters_mm: [35.6, 40.4, 15.5, 20.2, 11.0]
  signs:
    - "+ - + - + + + -"  # CMC ab-ad
    - "+ + + 0 - - - -"  # CMC flex
    - "+ - + 0 0 + - +"  # MP ab-ad
    - "+ 0 - 0 0 + 0 -"  # MP flex
    - "+ 0 0 0 0 0 0 -"  # IP
  centres: [0.0, 0.0, 0.0, 0.0, 0.0]    # not printed in Fig. 9
  tensions_N: [78.3, 75.5, 34.0, 4.1, 18.6, 126.9, 78.2, 62.2]   # N, sum 477.8 (paper constraint 478)
  contact_position: 0.884
  contact_tilt_deg: 32.8
