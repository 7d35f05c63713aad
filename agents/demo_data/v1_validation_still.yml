# Validation episodes for choices about the demonstrations (docs/agents-v1.md, "Behaviour cloning for
# PPO"), not an evaluation scenario and not for training: the v1 training distribution's starts
# (agents/hyperparams/*.yml: +-12 % speed, +-0.25 m, +-4 degrees) in still air, with the env's perch
# zone, seeds 71000 + k (none of the evaluation, training or demonstration seeds). For example
#   gull evaluate --env-id GullLanding-v1 --policies ppo --model-dir MDIR \
#       --scenario-file agents/demo_data/v1_validation_still.yml --out OUT
env_id: GullLanding-v1
seed: 71000
episodes: 200
env_kwargs:
  init_speed_frac: 0.12
  init_height_m: 0.25
  init_path_angle_rad: 0.06981317007977318  # 4 degrees
