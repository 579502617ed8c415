# Loop detector (backend/place_recognition/loop_detector.h): DBoW2-style bag of ORB words, islands,
# temporal consistency and a geometric check. Used by nb_loops --config and nb_vocab --config (orb:).
orb:
  features: 500            # kept per image, spread over a grid_cols x grid_rows grid (1000-2000 at 1241x376)
  scale_factor: 1.2
  levels: 8
  fast_threshold: 20
  min_fast_threshold: 7    # tried when an image gives fewer candidates than `features`
  edge_threshold: 19
  grid_cols: 8
  grid_rows: 4
  oversample: 3            # candidates detected per kept feature
direct_index_levels: 4     # guided matching groups features under nodes this many levels above the words
max_results: 50            # database results per query
exclude_recent_frames: 50  # never match the last 50 frames ...
exclude_recent_seconds: 0  # ... nor the last n seconds
min_previous_score: 0.005  # frames whose score against the previous frame is lower are skipped
min_normalised_score: 0.3  # alpha: score / score against the previous frame
min_similarity: 0.8       # learned place recognition (nb_infer --loops learned): the standardised descriptors' cosine
island_gap: 3              # candidates at most this many frames apart form one island
min_island_size: 1
max_island_distance: 3     # islands of consecutive queries this close (frames) agree
max_query_gap: 2           # queries this close (frames) count as consecutive
min_consecutive: 6         # agreeing consecutive queries that must precede a query before its geometric check
                           # (the paper: 6)
restart_after_loop: true   # the count starts over after an accepted loop (one revisit: a loop every 7 frames)
prefer_agreeing_island: true  # the island continuing the run where one does (false: the best island, DBoW2's)
geometric_check: true
geometry:
  max_hamming: 50
  ratio: 0.8
  min_inliers: 30
  essential_threshold_px: 1.5
  pnp_threshold_px: 3.0
  pnp_iterations: 300
  confidence: 0.999
