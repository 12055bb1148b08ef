# The human hand as a design file: the index-thumb pinch of the cadaveric data.
#
# A `kind: human` design has no finger sections: the fingers are the measured basis vectors of
# handgrasp.human (the fingertip output of each muscle at its maximal tension), from
#   index: Valero-Cuevas et al. 2000, Fig. 3 (7 muscles, x4 from 25 % of maximal tension),
#          data/human_index_basis.csv; the feasible force set is its zero-fingertip-torque slice;
#   thumb: Pearlman et al. 2004, Table 1 (10 muscles, x3 from F_MAX = 1/3), data/human_thumb_basis.csv.
# Only the grasp settings can be changed here; omitted ones are the paper's (params/paper.yaml).
#
# Score it:  .venv/bin/handgrasp evaluate designs/human.yaml
# The IJRR prints 24.0 N for the human hand; this package's reading of the same data gives 23.05 N
# (see the book's human-hand chapter). Its index MIV, 2.885 N, falls 0.005 N short of the published
# 2.89 N floor (the floors are the paper's rounded human MIVs), so `evaluate` reports the index floor
# as not met for the human hand itself.
kind: human
name: human hand
description: cadaveric basis vectors (VC00 index, P04 thumb), the IJRR's human reference

grasp:                   # the paper's settings, written out (the same as omitting them)
  mu: 0.5                # Coulomb friction coefficient
  torsion_ratio: 7.0     # linear / rotational friction, in the lambda-scaled wrench space
  cone_sides: 8          # facets of the linearised friction cone
  cone: inscribed        # pyramid edges on the Coulomb cone
  ball_radius: 0.03      # m: the 6 cm ball; also the torque scale length (lambda = 1/r)
