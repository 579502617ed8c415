# Pose-graph back-end (backend/pose_graph/optimiser_config.h): these are the built-in defaults of
# OptimiserOptions. Read by nb_posegraph --config (its flags override) and read_optimiser_options().
init: odometry              # start: odometry (the poses as given) | chordal (Carlone et al., ICRA 2015)
trust_region: lm            # lm (Levenberg-Marquardt) | dogleg
max_iterations: 100         # Ceres iterations per solve (each annealing stage is one solve)
function_tolerance: 1.0e-7  # Ceres: stop when the cost changes by less than this fraction

# Robust kernel on the whitened residual L^T e, with the scale in units of |L^T e| = sqrt(edge chi2).
robust: none                # none | huber | cauchy
robust_scale: 3.5           # 3.5^2 ~ the 95% quantile of chi2 with 6 dof
robust_on: loops            # loops | all (edges that get the kernel)
# Graduated non-convexity: start at a scale where every robust residual is quadratic and divide it by
# anneal_factor per stage down to robust_scale; stages but the last run anneal_stage_iterations.
anneal: true
anneal_factor: 4.0          # > 1
anneal_stage_iterations: 5

# Loop rejection after the solve: loops with e^T Omega e above reject_chi2 (and within a factor 10 of
# the worst) are switched off and the graph re-solved without the kernel; loops that fit again come
# back; at most reject_rounds re-solves.
reject_outlier_loops: false
reject_chi2: 22.46          # 99.9% quantile of chi2 with 6 dof
reject_rounds: 8
