# Validation episodes for choices about the demonstrations (docs/agents-v1.md, "Behaviour cloning for
# PPO"), not an evaluation scenario and not for training: the v1 training distribution
# (agents/hyperparams/*.yml: +-12 % speed, +-0.25 m, +-4 degrees; steady wind up to 2 m/s either way,
# scene turbulence, a gust or lull of up to 0.7 m/s starting 0-1.2 s in, lasting 0.2-1 s) with the
# env's perch zone, seeds 73000 + k (none of the evaluation, training or demonstration seeds).
env_id: GullLanding-v1
seed: 73000
episodes: 200
env_kwargs:
  init_speed_frac: 0.12
  init_height_m: 0.25
  init_path_angle_rad: 0.06981317007977318  # 4 degrees
  wind_random_mps: 2.0
  turbulence: scene
  gust_range_mps: [-0.7, 0.7]
  gust_start_range_s: [0.0, 1.2]
  gust_length_range_s: [0.2, 1.0]
