# Demonstrations for training (`gull train --demos`), not an evaluation scenario: the v1 training
# distribution (agents/hyperparams/*.yml: +-12 % speed, +-0.25 m, +-4 degrees; steady wind up to 2 m/s
# either way, scene turbulence, a gust or lull of up to 0.7 m/s starting 0-1.2 s in, lasting 0.2-1 s),
# seeds 72000 + k (none of the evaluation, training or other demonstration seeds), with the perch zone
# narrowed to 0.03 m as in v1_train_still_r0.03.yml. The Oracle (foresight, best found) knows each
# episode's wind; its programs are replayed in the training env with that wind. Written by
#   gull oracle --env-id GullLanding-v1 --objective min_speed \
#       --scenario-file agents/demo_data/v1_train_windy_r0.03.yml --out agents/demo_data/v1_train_windy_r0.03
env_id: GullLanding-v1
seed: 72000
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
  perch_radius_m: 0.03
