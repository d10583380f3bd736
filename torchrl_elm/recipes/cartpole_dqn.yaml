# DQN baseline on CartPole-v1: TorchRL's published DQN configuration
# (sota-implementations/dqn/config_cartpole.yaml: MLP 120-84, Adam 2.5e-4, batch 128, one update
# per 10 frames, a hard target update every 50 updates, 10k random frames, ε over 250k frames),
# on this project's evaluation protocol (greedy, 10 episodes, geometric start, 3 passes in a row).
env: CartPole-v1
model: dqn
model_kwargs: {hidden: [120, 84]}
double_dqn: false
td_loss: l2
lr: 0.00025
batch_size: 128
frames_per_batch: 10
updates_per_batch: 1
target_update_interval: 50
max_grad_norm: 10.0
init_random_frames: 10000
buffer_size: 10000
eps_start: 1.0
eps_end: 0.05
eps_frames: 250000
gamma: 0.99
frames: 300000
eval_first: 250
eval_interval: 5000
eval_episodes: 10
threshold: 475.0
stop_on_solve: true
stop_streak: 3
checkpoint_every: 2000  # a batch is 10 frames: checkpoint every 20k frames
