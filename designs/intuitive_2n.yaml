# The "intuitive" 2N design (IJRR section 3, Fig. 6): 2N tendons in antagonistic pairs, each pair
# controlling one joint, with centred joints and equal maximal tensions.
#
# The same design as handgrasp.robot.intuitive_2n("index") / ("thumb") (variant "ijrr": the ab-ad
# pairs cross only ab-ad joints, the flexion pairs only flexion joints); its score must equal
# handgrasp.robot.hand_quality(intuitive_2n("index"), intuitive_2n("thumb")) (tests/test_design.py).
#
# Score it:  .venv/bin/handgrasp evaluate designs/intuitive_2n.yaml [--json] [--figures DIR]
#
# Format (handgrasp/design.py, designs/README.md): per finger, rows are joints from proximal to
# distal, columns are tendons. A sign is + (tendon on the flexion / abduction side of the joint),
# - (extension / adduction side) or 0 (joint not crossed). Quote the rows: a row starting with "-"
# would otherwise be read by YAML as a nested list.
kind: robot
name: intuitive 2N
description: antagonistic pairs per joint, centred joints, equal tensions (IJRR Fig. 6)

grasp: {}                # the paper's settings (params/paper.yaml): mu 0.5, ratio 7, 8-sided inscribed, r 0.03 m

index:                   # joints: MCP ab-ad, MCP flex, PIP, DIP
  links_m: [0.0, 0.045, 0.025, 0.026]   # m, Shadow Hand link after each joint (0: next axis at the same point)
  posture_deg: [0.0, -0.1, 44.9, 46.1]  # deg, the posture IJRR Fig. 2 draws (params/paper.yaml)
  joint_diameters_mm: [10.9, 21.0, 9.25, 5.14]  # mm, IJRR Table 1 (human joint diameters)
  signs:
    - "+ - 0 0 0 0 0 0"  # MCP ab-ad: only the ab-ad pair
    - "0 0 + - + - + -"  # MCP flex: the three flexion pairs
    - "0 0 0 0 + - + -"  # PIP
    - "0 0 0 0 0 0 + -"  # DIP
  centres: [0.0, 0.0, 0.0, 0.0]         # u in [-1, 1]: centred joints, equal moment arms on both sides
  tensions_N: [95.5, 95.5, 95.5, 95.5, 95.5, 95.5, 95.5, 95.5]   # N, 764 N / 8 tendons
  contact_position: 0.973  # contact along the distal link, fraction from its joint (Fig. 2)
  contact_tilt_deg: 28.8   # contact normal turned toward the fingertip (Fig. 2)

thumb:                   # joints: CMC ab-ad, CMC flex, MP ab-ad, MP flex, IP
  links_m: [0.0, 0.038, 0.0, 0.032, 0.0275]
  posture_deg: [45.0, 0.0, 0.0, 10.3, 21.5]
  joint_diameters_mm: [35.6, 40.4, 15.5, 20.2, 11.0]
  signs:
    - "+ - 0 0 + - 0 0 0 0"  # CMC ab-ad: the two ab-ad pairs
    - "0 0 + - 0 0 + - + -"  # CMC flex: the three flexion pairs
    - "0 0 0 0 + - 0 0 0 0"  # MP ab-ad
    - "0 0 0 0 0 0 + - + -"  # MP flex
    - "0 0 0 0 0 0 0 0 + -"  # IP
  centres: [0.0, 0.0, 0.0, 0.0, 0.0]
  tensions_N: [47.8, 47.8, 47.8, 47.8, 47.8, 47.8, 47.8, 47.8, 47.8, 47.8]   # N, 478 N / 10 tendons
  contact_position: 0.884
  contact_tilt_deg: 32.8
