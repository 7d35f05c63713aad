# Demonstrations for SAC training (`gull train --demos`), not an evaluation scenario: the v1
# training distribution's starts (agents/hyperparams/*.yml: +-12 % speed, +-0.25 m, +-4 degrees)
# in still air, seeds 70000 + k (none of the evaluation or training seeds), with the perch zone
# narrowed to 0.03 m, so that the Oracle's (foresight, best found) slowest perches land near the
# top's centre. v1_train_still_r0.03/oracle.json was written from this file by
#   gull oracle --env-id GullLanding-v1 --objective min_speed \
#       --scenario-file agents/demo_data/v1_train_still_r0.03.yml --out DIR
# when the file was named train_starts_still_r003.yml (its `scenario` field).
env_id: GullLanding-v1
seed: 70000
episodes: 200
env_kwargs:
  init_speed_frac: 0.12
  init_height_m: 0.25
  init_path_angle_rad: 0.06981317007977318  # 4 degrees
  perch_radius_m: 0.03
