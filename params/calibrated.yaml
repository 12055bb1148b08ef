# The robot posture and contacts fitted by `handgrasp calibrate` to the paper's pre-optimisation
# numbers (data/calibration_targets.csv: the calibration set only; the held-out claims never enter).
# A calibrated reading, not evidence: the default scenario stays the one read from IJRR Fig. 2.
# Objective J = 0.301163 (at the start, the paper scenario's inputs: 0.440981);
# 984 candidates of a differential evolution (seed 20131001), fit key 8f496fcf23d12ea3.
# The fit's whole record: calibrated.fit.json.
name: calibrated
base: paper
index_mcp: 19.9489
index_pip: 57.7639
index_dip: 88.8707
thumb_cmc_flex: 13.9335
thumb_mp_ab: -11.93
thumb_mp_flex: 17.2326
thumb_ip: 46.3875
index_contact_position: 0.7977
thumb_contact_position: 0.9999
index_contact_tilt_deg: -8.4752
thumb_contact_tilt_deg: 3.1502
