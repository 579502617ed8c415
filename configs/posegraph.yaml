# Pose-graph back-end (backend/pose_graph/optimiser_config.h): these are the built-in defaults of
# OptimiserOptions. Read by nb_posegraph --config (its flags override) and read_optimiser_options().
# nb_infer without --posegraph-config runs these with two changes, since loop closing must survive false
# loops: robust huber and reject_outlier_loops true. nb_infer --paper runs the paper's back-end: these with
# init odometry (robust none, no rejection).
# Start: odometry (the poses as given) | chordal (Carlone et al., ICRA 2015; with a robust kernel or
# rejection it leaves out the loops that contradict it) | auto (chordal when the graph has loops, unless
# the poses as given fit the edges it keeps better). From odometry, large rotation errors (torus3D,
# cubicle) stop in a local minimum.
init: auto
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
# back; at most reject_rounds re-solves. From the chordal start (auto, chordal) loops 10x above
# reject_chi2 there start switched off and loops get no kernel (the annealing is for odometry starts).
reject_outlier_loops: false
reject_chi2: 22.46          # 99.9% quantile of chi2 with 6 dof
reject_rounds: 8
