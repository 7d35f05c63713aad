# GullLanding-v1, held out: a scenario the v1 agents never trained on, fixed before any v1 agent
# was evaluated (docs/agents.md). Outside the training distribution of agents/hyperparams/*.yml
# (steady wind within +-2 m/s, start +-12 % speed, +-0.25 m height, +-4 degrees) on purpose:
# - a steady headwind of 0.5-2.5 m/s (w_x' = -1.5 m/s plus a uniform +-1 m/s; negative is against
#   the flight), with "scene" turbulence from it and windy's gusts and lulls;
# - wider starts: initial speed +-15 %, height +-0.3 m, path angle +-5 degrees.
# Its seeds (50000 + k) are none of the training seeds (gull train --seed K: 0-4 and their sub-envs).
env_id: GullLanding-v1
seed: 50000
episodes: 100
env_kwargs:
  init_speed_frac: 0.15
  init_height_m: 0.3
  init_path_angle_rad: 0.08726646259971647  # 5 degrees
  wind_mps: [-1.5, 0.0]
  wind_random_mps: 1.0
  turbulence: scene
  gust_range_mps: [-0.5, 0.5]
  gust_start_range_s: [0.0, 1.0]
  gust_length_range_s: [0.2, 0.8]
