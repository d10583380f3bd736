env: torchrl_elm/RockPaperScissors-v0
env_kwargs:
  opponent: patterned
  pattern:
  - 0
  - 0
  - 1
  - 2
eval_env_kwargs: {}
env_wrappers: []
preset: none
from_pixels: false
obs_key: null
image_size: 32
grayscale: true
blur_sigma: null
frame_stack: 2
discretize: null
model: dqn
model_kwargs:
  channels:
  - 16
  - 32
  kernel_sizes:
  - 5
  - 3
  strides:
  - 2
  - 2
  hidden:
  - 128
standardize: null
encoder_fit_frames: 4000
ridge: 0.001
prior: false
gamma: 0.0
double_dqn: true
advantage_learning: 0.0
n_steps: 1
loss_mode: fitted_q
bellman_iterations: 10
bellman_tol: null
decay: 0.99
solve_sample_size: null
lr: 0.001
batch_size: 64
updates_per_batch: 50
target_update_interval: 250
target_tau: null
max_grad_norm: 10.0
td_loss: l2
frames: 20000
frames_per_batch: 200
num_envs: 20
collectors: 1
init_random_frames: 260
buffer_size: 50000
replay_storage: memory
replay_dir: null
eps_start: 1.0
eps_end: 0.05
eps_frames: 3000
eval_interval: 1000
eval_first: 250
eval_episodes: 20
eval_fresh_seeds: false
threshold: null
stop_on_solve: true
stop_streak: 3
seed: 0
device: cpu
logger: csv
wandb_project: null
wandb_entity: null
wandb_group: null
tags:
- hard
out: /tmp/rps2/dqnbase/s0
progress: false
threads: 1
checkpoint_every: 20
dist_timeout_s: 60.0
