# The tiny study of the test suite (a few seconds): the paper's model, minimal sizes.
name: test
base: paper

n_per_class: 6
n_top: 3
n_designs: 2
n_iter_centres: 6
n_iter_tensions: 6
n_random_starts: 2
n_tension_seeds: 2
gain_iteration: 2
checkpoint_every: 2
sensitivity_n_per_class: 6
sensitivity_max_cone_sides: 8
rounding_draws: 4
band_seeds: 2
human_sd_draws: 3
diagnostic_iterations: 10

# --- the design search
search_budget: 360
search_greedy_restarts: 2
search_restarts: 2
search_screen_share: 0.2
search_starts: 4
search_anneal_share: 0.3
search_flip_evals: 20
search_top: 5
search_curve_points: 20

# --- the calibration
calibration_population: 6
calibration_generations: 2
calibration_spread_points: 2
