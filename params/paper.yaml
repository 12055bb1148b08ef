# The paper's scenario: every parameter of the package, with the value the book uses.
#
# This is the one place where the paper's numbers live. The library takes its defaults from here
# (handgrasp.config), the study and every notebook read it, and `handgrasp build` validates it
# before doing any work. The meaning, unit and allowed range of each name: `handgrasp params`,
# the book's "Run it with your own parameters" page, or handgrasp/config.py (SPEC).
#
# Your own scenario: copy the lines you want to change into a new file, add `base: paper`, and run
#   handgrasp build -f my.yaml          (the whole book, study included)
#   papermill notebooks/X.ipynb out.ipynb -f my.yaml
name: paper

# --- grasp model (IJRR section 2.1) --------------------------------------------------------------
mu: 0.5                  # Coulomb friction coefficient (after Kinoshita et al. 1997)
torsion_ratio: 7.0       # linear / rotational friction, read in the lambda-scaled wrench space
cone_sides: 8            # facets of the linearised friction cone (T-RO 2012: 8 vectors)
cone: inscribed          # edges on the Coulomb cone (T-RO: vectors on the cone's perimeter)
ball_radius: 0.03        # m: the 6 cm ball; also the torque scale length (lambda = 1/r)

# --- human hand (IJRR section 2.1, Table 1) ------------------------------------------------------
human_thumb_posture: opposition   # VC03 moment arms of the opposition pinch (Table 1 reproduces)

# --- robot fingers (IJRR section 2.2) ------------------------------------------------------------
tension_sum_index: 764.0   # N, sum of the maximal tendon tensions (the human index muscles)
tension_sum_thumb: 478.0   # N (the human thumb muscles, 477.9 N from P04)
miv_floor_index: 2.89      # N, the human index MIV: floor of every optimised design
miv_floor_thumb: 5.37      # N, the human thumb MIV
# grasp posture (deg), proximal to distal, and fingertip contacts: the paper takes them from the Shadow
# Hand grasping the 6 cm ball and draws them in Fig. 2 without printing them; these are the values read
# from that figure (data/fig2_posture.csv: points picked on the drawing, with the interval each reading
# allows). The joints a 2-D projection cannot show keep the human cadaver values. The cadaver posture
# with the contact at the end of the distal link (release 0.2.0's default) is the preset params/cadaver.yaml.
index_ab: 0.0              # not shown by the projection (cadaver value)
index_mcp: -0.1            # read against the drawn palm line (cadaver: 45)
index_pip: 44.9            # (cadaver: 45)
index_dip: 46.1            # (cadaver: 10)
thumb_cmc_ab: 45.0         # not shown (cadaver value)
thumb_cmc_flex: 0.0        # not shown (cadaver value)
thumb_mp_ab: 0.0           # not shown (cadaver value)
thumb_mp_flex: 10.3        # in-plane bend at the MP (cadaver: 10)
thumb_ip: 21.5             # (cadaver: 45)
index_contact_position: 0.973   # contact dot along the distal link, fraction from its joint (1 = the end)
index_contact_tilt_deg: 28.8    # contact normal (dot -> ball centre) turned toward the fingertip
thumb_contact_position: 0.884
thumb_contact_tilt_deg: 32.8
terminations: figures      # templates of the design classes: figures (read from IJRR Figs. 3, 6, 7, 9),
                           # spread (the earlier reading), or {finger: {class: [t...]}}
null_test: lp              # positive-null-vector test of admissibility: lp, linprog or svd

# --- the study (IJRR section 2.3) ----------------------------------------------------------------
seed: 20130923             # root seed of every random stream of the study
n_per_class: 1000          # random (index, thumb) designs per tendon class
n_top: 10                  # structure matrices of highest MIV per finger, crossed over
n_designs: 10              # crossed designs of highest grasp quality that are optimised
unique_structures: true    # a structure matrix drawn twice (or with its tendons renumbered) counts once
require_floors: true       # rank crossed designs meeting both MIV floors first
n_iter_centres: 150        # step 1: iterations per finger (joint centres)
n_iter_tensions: 150       # step 2: iterations per finger (maximal tensions)
sigma_centres: 0.02        # step 1 proposal SD, fraction of the joint diameter
sigma_tensions: 0.02       # step 2 proposal SD, fraction of the tension sum
nonnegativity: iterate     # step 2: how a tension pushed below 0 by the projection is handled
max_rounds: 50             # step 2: reflection/projection rounds of "iterate"
min_relative_gain: 1.0e-9  # a greedy step must raise GQ by more than this (relative)
finger_order: index,thumb  # order in which each design's fingers are optimised
convergence_design: 0      # Fig. 8: which optimised design (0 = the best crossover design)
n_random_starts: 10        # Fig. 8a: random starts of the step-1 chain (plus the centre start)
n_tension_seeds: 10        # Fig. 8: seeds of the step-2 chain
gain_iteration: 50         # share of the gain reached by this iteration (IJRR: 50)
max_redraws: 10000         # Fig. 8a: redraws of a random start that violates an MIV floor
checkpoint_every: 25       # resumability only: iterations between mid-chain checkpoints
band_seeds: 10             # the seed band: the whole study again with seeds seed+1 .. seed+9
human_sd_draws: 1000       # human GQ interval: draws within the published SDs (per reading of the SD)
human_sd_seed: 20130925    # seed of those draws
diagnostic_iterations: 600 # step-2 diagnostics: the long chains (the paper stops at 150)
diagnostic_sigma_tensions: 0.01  # step-2 diagnostics: the proposal SD of JMD 2014 (1 % of the sum)

# --- notebooks: illustration settings of single pages ----------------------------------------------
load_maintained: 15.0      # N, Fig. 1e: a test load the grasp holds
load_failed: 25.0          # N, Fig. 1e: a test load it does not
sensitivity_max_cone_sides: 64   # largest pyramid of the human cone-sensitivity study
rounding_draws: 200        # perturbed data sets of the rounding study (human page, assumptions)
rounding_seed: 20130924    # seed of the rounding study
sensitivity_n_per_class: 100     # designs per class of the small Monte Carlo runs of the assumptions page
sensitivity_seed: 2013     # root seed of those runs
posture_step_deg: 10.0     # flexion-angle change of the alternative postures (assumptions, G1)
example_signs: "++---/0+-+-/00+--/000+-"   # admissibility page: an admissible N+1 index pattern
u_example: 0.5             # admissibility page: a centre shift to try
procedure_finger: index    # Fig. 3: the finger whose random fill is traced
procedure_class: N+1       # Fig. 3: its design class
procedure_seed: 3          # Fig. 3: seed of the traced draws
joint_centre_finger: index # Fig. 4: the finger of the drawn joint
joint_centre_joint: 1      # Fig. 4: the joint row (0 = proximal): index MCP flexion
joint_centre_seed: 4       # Fig. 4: seed of the drawn proposal
joint_centre_shift: 0.35   # Fig. 4: a larger centre shift, for legibility
tension_demo_total: 100.0  # N, Fig. 5: tension sum of the two-tendon example
tension_demo_flexor_arm_mm: 13.2     # Fig. 5: flexor moment arm (the human MCP extreme)
tension_demo_extensor_arm_mm: 7.77   # Fig. 5: extensor moment arm
tension_demo_start: 0.9    # Fig. 5: starting flexor share of the tension sum
tension_demo_sigma: 0.1    # Fig. 5: proposal SD / sum (larger than the paper's 0.02, to see the steps)
tension_demo_iterations: 30
tension_demo_seed: 5
convergence_dim_x: 1       # Fig. 8a: joint centre on the horizontal axis (0 = MCP ab-ad)
convergence_dim_y: 2       # Fig. 8a: joint centre on the vertical axis
design: designs/intuitive_2n.yaml   # "Evaluate your own design": the design file the page scores
other_reading: spread      # results chapter: the template preset whose study is shown beside this one
timing_digits: 1           # environment page: decimals of the build-time table
show_all_locked: false     # environment page: list every locked package, not only those imported

# --- the design search ----------------------------------------------------------------------------
# `handgrasp search` (handgrasp.search, book chapter "Beyond the paper's search"): each optimiser gets
# the same number of grasp-quality evaluations.
search_seed: 20130926          # root seed of the local-search restarts
search_budget: 30300           # GQ evaluations per optimiser (= 3 runs of the paper's protocol)
search_greedy_restarts: 3      # greedy baseline: the paper's protocol with seeds seed .. seed+2
search_restarts: 3             # local search: independent restarts
search_screen_share: 0.1       # local search: share of a restart's budget on random routings
search_starts: 16              # local search: screened routings entering the successive halving
search_anneal_share: 0.45      # local search: share annealing over routings (one-sign flips)
search_flip_evals: 150         # local search: evaluations of the local solve after one flip
search_t_start: 1.0            # N, routing annealing: first temperature
search_t_end: 0.05             # N, routing annealing: last temperature
search_solver: direct          # local search: BLAS-free direct search (cobyla: scipy's, kernel-dependent)
search_rhobeg: 0.3             # COBYLA's first trust-region radius (log tensions, joint centres)
search_top: 10                 # best designs (distinct routings) kept in search.json
search_curve_points: 200       # points of each GQ-versus-evaluations curve

# --- the calibration of the unpublished robot inputs ---------------------------------------------
# `handgrasp calibrate` (handgrasp.calibration): the robot posture and contacts that fit the paper's
# pre-optimisation numbers (data/calibration_targets.csv fixes targets, held-out set and objective).
calibration_seed: 20131001     # root seed of the differential evolution
calibration_population: 24     # candidate inputs per generation (the first: this scenario's inputs)
calibration_generations: 40    # generations after the first
calibration_near_J: 0.05       # identifiability: objective within this of the best fits as well
calibration_spread_points: 4   # identifiability: near-best candidates, far apart, whose studies show the spread
