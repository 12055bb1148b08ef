# The robot grasp posture and contact geometry drawn in IJRR Fig. 2 (the Shadow-Hand skeleton over the
# hand pinching the 6 cm ball), as read into data/fig2_posture.csv (its provenance record says how, and
# the interval each reading allows). Only what the figure shows is set; everything else is the paper
# scenario's, including the joints the 2-D projection cannot show (index MCP ab-ad; thumb CMC ab-ad,
# CMC flexion and MP ab-ad keep the cadaver values).
#
#   handgrasp study -f params/fig2.yaml      handgrasp build -f params/fig2.yaml
name: fig2
base: paper

# index: the three flexion joints drawn as circles, angles in the figure plane (deg)
index_mcp: -0.1            # MCP flexion against the drawn palm line (paper scenario: 45, the cadaver)
index_pip: 44.9            # (45)
index_dip: 46.1            # (10)
# thumb: the in-plane bends at the MP and IP cylinders (deg)
thumb_mp_flex: 10.3        # (10)
thumb_ip: 21.5             # (45)
# contact geometry: the model has one pair for both fingers, Fig. 2 draws index 0.973 / 28.8 deg and
# thumb 0.884 / 32.8 deg; the preset takes the mean of the two fingers
contact_position: 0.9285   # fraction of the distal link from its joint (paper scenario: 1.0, the end)
contact_tilt_deg: 30.8     # normal turned toward the fingertip (paper scenario: 0)
