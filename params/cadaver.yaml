# The robot grasp posture of release 0.2.0: the human cadaver postures (the paper's human data were
# measured in them, and its text says the robots use "the same hand posture"), with both contacts at the
# end of the distal link and their normals perpendicular to it (pad thickness neglected). The default
# scenario (params/paper.yaml) instead takes the posture and contacts the paper draws in Fig. 2, since its
# text says the Shadow Hand layout determined "finger link lengths, fingertip placements, and postures".
#
#   handgrasp study -f params/cadaver.yaml      handgrasp build -f params/cadaver.yaml
name: cadaver
base: paper

index_mcp: 45.0
index_pip: 45.0
index_dip: 10.0
thumb_mp_flex: 10.0
thumb_ip: 45.0
index_contact_position: 1.0
index_contact_tilt_deg: 0.0
thumb_contact_position: 1.0
thumb_contact_tilt_deg: 0.0
