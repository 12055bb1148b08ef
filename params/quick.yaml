# A few-minute smoke run of the whole book: the paper's model with a small study and small side
# studies (`handgrasp build --quick` is `handgrasp build -f params/quick.yaml`).
name: quick
base: paper

n_per_class: 40
n_top: 4
n_designs: 3
n_iter_centres: 20
n_iter_tensions: 20
n_random_starts: 3
n_tension_seeds: 3
gain_iteration: 7
sensitivity_n_per_class: 20
sensitivity_max_cone_sides: 16
rounding_draws: 20
band_seeds: 3
human_sd_draws: 50
diagnostic_iterations: 40

# --- the design search
search_budget: 4000
search_greedy_restarts: 2
search_restarts: 2
search_starts: 8
search_flip_evals: 60
search_top: 5
search_curve_points: 100

# --- the calibration
calibration_population: 12
calibration_generations: 10
