# GullLanding-v1, held out (second file, written 2026-12-19 after the first held-out file turned out
# easier than windy): windy's steady wind, so that its success is comparable with windy's, in what
# the v1 agents never trained on (agents/hyperparams/*.yml: scene turbulence at the default
# intensity 0.1; starts +-12 % speed, +-0.25 m height, +-4 degrees):
# - scene turbulence twice as strong (turbulence_intensity 0.2: sigma_u / |mean wind|);
# - wider starts: initial speed +-15 %, height +-0.3 m, path angle +-5 degrees;
# - windy's steady head- or tailwind (uniform +-1.5 m/s) and windy's gusts and lulls.
# Chosen from the training ranges above, not from any result on it. Its seeds (60000 + k) are none
# of the training seeds.
env_id: GullLanding-v1
seed: 60000
episodes: 100
env_kwargs:
  init_speed_frac: 0.15
  init_height_m: 0.3
  init_path_angle_rad: 0.08726646259971647  # 5 degrees
  wind_random_mps: 1.5
  turbulence: scene
  turbulence_intensity: 0.2
  gust_range_mps: [-0.5, 0.5]
  gust_start_range_s: [0.0, 1.0]
  gust_length_range_s: [0.2, 0.8]
