"""The agents: network shapes (figure 2), the epsilon schedules, the DQN subclass, the presets."""

from __future__ import annotations

import pytest
import torch
from stable_baselines3.common.callbacks import BaseCallback
from torch import nn

from cdr.agents import (
    AgentConfig,
    EpisodicEpsilonDQN,
    PaperEpsilonSchedule,
    build_model,
    linear_schedule,
    load_preset,
    paper_epsilon,
    policy_kwargs,
    policy_name,
)
from cdr.common.config import ConfigError, validate
from cdr.sim.env import ConflictEnv

#: Small enough that a test allocates kilobytes, trains after a few steps, and sees targets update.
TINY = {"buffer_size": 500, "learning_starts": 20, "batch_size": 8, "target_update_interval": 50}


def layers(module: nn.Module, kind: type[nn.Module]) -> list[nn.Module]:
    return [m for m in module.modules() if isinstance(m, kind)]


# ------------------------------------------------------------------------------------------------
# Networks
# ------------------------------------------------------------------------------------------------


def test_cnn_matches_figure_2():
    env = ConflictEnv(n_intruders=1, observation="image")
    model = build_model("cnn", env, AgentConfig(buffer_size=100), seed=0)
    q_net = model.q_net
    convs = layers(q_net.features_extractor, nn.Conv2d)
    assert [tuple(c.weight.shape) for c in convs] == [(32, 4, 8, 8), (64, 32, 4, 4), (64, 64, 3, 3)]
    assert [c.stride for c in convs] == [(4, 4), (2, 2), (1, 1)]
    # 84 -> (84 - 8) / 4 + 1 = 20 -> (20 - 4) / 2 + 1 = 9 -> 9 - 3 + 1 = 7; 64 * 7 * 7 = 3136.
    flat = q_net.features_extractor.cnn(torch.zeros(1, 4, 84, 84))
    assert flat.shape == (1, 3136)
    linears = layers(q_net, nn.Linear)
    assert [(lin.in_features, lin.out_features) for lin in linears] == [(3136, 512), (512, 4)]
    # ReLU after each convolution and after the 512-unit layer, none on the Q-values.
    assert len(layers(q_net, nn.ReLU)) == 4
    assert isinstance(list(q_net.q_net.children())[-1], nn.Linear)
    assert q_net(torch.zeros(2, 4, 84, 84)).shape == (2, 4)
    assert model.policy.normalize_images
    # The replay buffer holds obs and next_obs: 100 x 4 x 84 x 84 uint8 = 2 822 400 bytes each.
    assert model.replay_buffer.observations.nbytes == 2_822_400
    assert model.replay_buffer.next_observations.nbytes == 2_822_400


def test_kernel_sentence_cnn_has_kernels_20_12_7_with_same_padding():
    from cdr.agents.networks import same_padding

    env = ConflictEnv(n_intruders=1, observation="image")
    agent = AgentConfig(buffer_size=100, cnn_architecture="kernels_20_12_7")
    q_net = build_model("cnn", env, agent, seed=0).q_net
    convs = layers(q_net.features_extractor, nn.Conv2d)
    assert [tuple(c.weight.shape) for c in convs] == [
        (32, 4, 20, 20),
        (64, 32, 12, 12),
        (64, 64, 7, 7),
    ]
    assert [c.stride for c in convs] == [(4, 4), (2, 2), (1, 1)]
    # TensorFlow's "same": 84 -> ceil(84 / 4) = 21 -> 11 -> 11; 64 * 11 * 11 = 7744.
    assert same_padding(84, 20, 4) == (8, 8, 8, 8)
    assert same_padding(21, 12, 2) == (5, 6, 5, 6)
    assert q_net.features_extractor.cnn(torch.zeros(1, 4, 84, 84)).shape == (1, 7744)
    linears = layers(q_net, nn.Linear)
    assert [(lin.in_features, lin.out_features) for lin in linears] == [(7744, 512), (512, 4)]
    assert len(layers(q_net, nn.ReLU)) == 4
    assert q_net(torch.zeros(2, 4, 84, 84)).shape == (2, 4)
    with pytest.raises(ValueError, match="no shifted variant"):
        AgentConfig(cnn_architecture="kernels_20_12_7", augmentation="random_shift")


def test_channels_last_cnn_is_the_same_function_in_another_layout():
    from stable_baselines3.common.torch_layers import NatureCNN

    from cdr.agents.networks import ChannelsLastNatureCNN

    space = ConflictEnv(n_intruders=1, observation="image").observation_space
    torch.manual_seed(0)
    plain = NatureCNN(space, 512)
    fast = ChannelsLastNatureCNN(space, 512)
    fast.load_state_dict(plain.state_dict())  # the same parameters, by the same names
    conv = fast.cnn[0].weight
    assert conv.is_contiguous(memory_format=torch.channels_last) and not conv.is_contiguous()
    x = torch.rand(3, 4, 84, 84)
    torch.testing.assert_close(fast(x), plain(x), rtol=1e-5, atol=1e-5)
    assert policy_kwargs("cnn", channels_last=True)["features_extractor_class"] is fast.__class__
    assert policy_kwargs("cnn")["features_extractor_class"] is NatureCNN


def test_a_channels_last_model_learns_saves_and_loads(tmp_path):
    env = ConflictEnv(n_intruders=1, observation="image")
    model = build_model("cnn", env, AgentConfig(**TINY), seed=0, channels_last=True)
    model.learn(40)
    path = tmp_path / "model.zip"
    model.save(path)
    loaded = EpisodicEpsilonDQN.load(path, device="cpu")
    obs = torch.as_tensor(env.reset(seed=1)[0][None]).float() / 255
    torch.testing.assert_close(loaded.q_net(obs), model.q_net(obs))


def test_device_auto_is_the_cpu_without_a_gpu_and_cuda_is_refused_by_name(monkeypatch):
    from cdr.agents.presets import resolve_device

    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    assert resolve_device("auto") == "cpu"
    assert resolve_device("cpu") == "cpu"
    with pytest.raises(ConfigError, match=r"train\.device is 'cuda'"):
        resolve_device("cuda")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    assert resolve_device("auto") == "cuda"


def test_mlp_is_the_same_head_without_convolutions():
    env = ConflictEnv(n_intruders=1, observation="positions")
    model = build_model("mlp", env, AgentConfig(buffer_size=100), seed=0)
    assert not layers(model.q_net, nn.Conv2d)
    linears = layers(model.q_net, nn.Linear)
    # positions: 4 frames x (4 + 3 x 8 intruder slots) = 112 inputs.
    assert [(lin.in_features, lin.out_features) for lin in linears] == [(112, 512), (512, 4)]
    assert len(layers(model.q_net, nn.ReLU)) == 1


def test_policy_settings_by_model_name():
    assert policy_name("cnn") == "CnnPolicy"
    assert policy_name("mlp") == "MlpPolicy"
    assert policy_kwargs("cnn")["features_extractor_kwargs"] == {"features_dim": 512}
    assert policy_kwargs("cnn")["net_arch"] == []
    assert policy_kwargs("mlp")["net_arch"] == [512]
    with pytest.raises(ValueError, match="'lstm'"):
        policy_name("lstm")


def test_cnn_refuses_the_positions_observation():
    env = ConflictEnv(n_intruders=1, observation="positions")
    with pytest.raises(ValueError, match="use one of image, ego_image, ssd, ssd_set"):
        build_model("cnn", env, AgentConfig(buffer_size=100), seed=0)


def test_optimizer_is_adam_with_table_1_settings():
    env = ConflictEnv(n_intruders=1, observation="positions")
    model = build_model("mlp", env, AgentConfig(buffer_size=100), seed=0)
    opt = model.policy.optimizer
    assert isinstance(opt, torch.optim.Adam)
    group = opt.param_groups[0]
    assert group["lr"] == 0.025
    assert group["betas"] == (0.9, 0.999)
    assert group["eps"] == 1e-5


# ------------------------------------------------------------------------------------------------
# Exploration schedules
# ------------------------------------------------------------------------------------------------


def test_paper_epsilon_by_hand():
    def eps(e: int) -> float:
        return paper_epsilon(e, eps0=0.9, eps_min=0.05, decay=0.0009, threshold=10)

    assert [eps(e) for e in range(10)] == [0.9] * 10
    assert eps(10) == 0.9
    assert eps(11) == pytest.approx(0.9 * 0.9991)
    assert eps(12) == pytest.approx(0.9 * 0.9991**2)
    # ln(0.05 / 0.9) / ln(0.9991) = 3210.08: just above the floor after 3210 decays, on it after.
    assert eps(10 + 3210) > 0.05
    assert eps(10 + 3211) == 0.05
    assert eps(1_000_000) == 0.05


def test_paper_schedule_object():
    schedule = PaperEpsilonSchedule(eps0=0.9, eps_min=0.05, decay=0.5, threshold=1)
    assert [schedule(e) for e in range(7)] == [0.9, 0.9, 0.45, 0.225, 0.1125, 0.05625, 0.05]
    assert schedule.episodes_to_floor() == 6
    table_1 = PaperEpsilonSchedule(eps0=0.9, eps_min=0.05, decay=0.0009, threshold=50)
    assert table_1.episodes_to_floor() == 50 + 3211
    with pytest.raises(ValueError, match="eps_min"):
        PaperEpsilonSchedule(eps0=0.05, eps_min=0.9, decay=0.0009, threshold=0)
    with pytest.raises(ValueError, match="decay"):
        PaperEpsilonSchedule(eps0=0.9, eps_min=0.05, decay=1.0, threshold=0)


def test_linear_schedule_by_hand():
    schedule = linear_schedule(1.0, 0.05, 0.1)
    # progress_remaining 1 -> start; 5% of training done -> halfway; 10% done onwards -> end.
    assert schedule(1.0) == 1.0
    assert schedule(0.95) == pytest.approx(0.525)
    assert schedule(0.9) == pytest.approx(0.05)
    assert schedule(0.0) == 0.05


# ------------------------------------------------------------------------------------------------
# The DQN subclass
# ------------------------------------------------------------------------------------------------


class RateLog(BaseCallback):
    """Record (episode being played, epsilon it was played with) at every step."""

    def __init__(self) -> None:
        super().__init__()
        self.seen: list[tuple[int, float]] = []

    def _on_step(self) -> bool:
        self.seen.append((self.model._episode_num, self.model.exploration_rate))
        return True


def visible_decay_config(**extra) -> AgentConfig:
    return AgentConfig(**{"eps_threshold_episodes": 1, "eps_decay": 0.5, **TINY, **extra})


@pytest.fixture
def trained() -> tuple[EpisodicEpsilonDQN, RateLog]:
    env = ConflictEnv(n_intruders=1, observation="positions")
    model = build_model("mlp", env, visible_decay_config(), seed=3)
    log = RateLog()
    model.learn(total_timesteps=300, callback=log)
    return model, log


def test_learning_follows_the_paper_schedule_per_episode(trained):
    model, log = trained
    episodes = model._episode_num
    assert episodes >= 4, "300 steps should hold several episodes"
    # Every action, the first of each episode included, is played with its episode's epsilon.
    for episode, rate in log.seen:
        assert rate == pytest.approx(paper_epsilon(episode, 0.9, 0.05, 0.5, 1)), episode
    rates = {episode: rate for episode, rate in log.seen}
    assert rates[0] == rates[1] == 0.9
    assert rates[2] == pytest.approx(0.45)
    assert rates[3] == pytest.approx(0.225)
    assert model.exploration_rate < 0.9


def test_linear_exploration_follows_training_progress():
    env = ConflictEnv(n_intruders=1, observation="positions")
    agent = AgentConfig(exploration="linear", exploration_fraction=0.5, **TINY)
    model = build_model("mlp", env, agent, seed=0)
    assert model.episode_schedule is None
    assert model.exploration_rate == 0.9
    log = RateLog()
    model.learn(total_timesteps=200, callback=log)
    # Step 50 of 200 is a quarter of the way: halfway down the first half, 0.9 - 0.85 / 2.
    assert log.seen[50][1] == pytest.approx(0.475)
    assert model.exploration_rate == 0.05


def test_linear_episode_reading_subtracts_the_decay_per_episode():
    env = ConflictEnv(n_intruders=1, observation="positions")
    agent = visible_decay_config(exploration="linear_episode", eps_decay=0.3)
    model = build_model("mlp", env, agent, seed=3)
    log = RateLog()
    model.learn(total_timesteps=300, callback=log)
    rates = {episode: rate for episode, rate in log.seen}
    assert len(rates) >= 4
    assert rates[0] == rates[1] == 0.9
    assert rates[2] == pytest.approx(0.6)
    assert rates[3] == pytest.approx(0.3)
    assert all(rate == pytest.approx(0.05) for episode, rate in log.seen if episode >= 4)
    # Table 1's 0.0009 read this way reaches the floor 945 episodes after the threshold.
    assert PaperEpsilonSchedule(0.9, 0.05, 0.0009, 50, "linear").episodes_to_floor() == 995


def test_multiplicative_step_reading_decays_every_step_from_learning_starts():
    env = ConflictEnv(n_intruders=1, observation="positions")
    agent = visible_decay_config(exploration="multiplicative_step", eps_decay=0.01)
    model = build_model("mlp", env, agent, seed=3)
    steps: list[tuple[int, float]] = []

    class StepLog(BaseCallback):
        def _on_step(self) -> bool:
            steps.append((self.model.num_timesteps, self.model.exploration_rate))
            return True

    model.learn(total_timesteps=120, callback=StepLog())
    # The rate a step was taken with is set from the steps before it (num_timesteps - 1).
    for t, rate in steps:
        assert rate == pytest.approx(paper_epsilon(t - 1, 0.9, 0.05, 0.01, 20)), t
    assert steps[19][1] == 0.9 and steps[-1][1] < 0.9
    assert model.episode_schedule == PaperEpsilonSchedule(0.9, 0.05, 0.01, 20, "multiplicative")


def test_loss_is_huber(monkeypatch):
    calls = []
    smooth_l1 = torch.nn.functional.smooth_l1_loss

    def spy(*args, **kwargs):
        calls.append(1)
        return smooth_l1(*args, **kwargs)

    monkeypatch.setattr(torch.nn.functional, "smooth_l1_loss", spy)
    env = ConflictEnv(n_intruders=1, observation="positions")
    model = build_model("mlp", env, AgentConfig(**TINY), seed=0)
    model.learn(total_timesteps=60)
    # SB3 trains after every 4-step rollout once num_timesteps > learning_starts (20): after
    # steps 24, 28, ..., 60, i.e. 10 updates of one loss each.
    assert len(calls) == model._n_updates == 10


def test_save_load_keeps_the_schedule(trained, tmp_path):
    model, _ = trained
    model.save(tmp_path / "model.zip")
    env = ConflictEnv(n_intruders=1, observation="positions")
    loaded = EpisodicEpsilonDQN.load(tmp_path / "model.zip", env=env)
    # Not the class defaults (decay 0.0009, threshold 0): the saved values came back.
    assert loaded.exploration == "paper"
    assert loaded.episode_schedule == PaperEpsilonSchedule(0.9, 0.05, 0.5, 1)
    assert loaded._episode_num == model._episode_num
    assert loaded.exploration_rate == model.exploration_rate
    log = RateLog()
    loaded.learn(total_timesteps=100, callback=log, reset_num_timesteps=False)
    assert log.seen[0][0] == model._episode_num
    for episode, rate in log.seen:
        assert rate == pytest.approx(paper_epsilon(episode, 0.9, 0.05, 0.5, 1))


def test_unknown_exploration_kind():
    env = ConflictEnv(n_intruders=1, observation="positions")
    with pytest.raises(ValueError, match="'cosine'"):
        EpisodicEpsilonDQN("MlpPolicy", env, exploration="cosine")


# ------------------------------------------------------------------------------------------------
# Presets
# ------------------------------------------------------------------------------------------------


def test_paper_preset_is_table_1(tmp_path):
    agent = load_preset("paper", "cnn", tmp_path / "absent.yaml")
    assert agent == AgentConfig()
    table_1 = {
        "learning_rate": 0.025,
        "gamma": 0.95,
        "eps0": 0.9,
        "eps_min": 0.05,
        "eps_decay": 0.0009,
        "adam_beta1": 0.9,
        "adam_beta2": 0.999,
    }
    assert {k: getattr(agent, k) for k in table_1} == table_1
    assert agent.exploration == "paper"


def test_paper_preset_takes_overrides(tmp_path):
    agent = load_preset("paper", "mlp", tmp_path / "absent.yaml", {"buffer_size": 10_000})
    assert agent.buffer_size == 10_000
    assert agent.learning_rate == 0.025


def test_tuned_preset_missing_says_how_to_make_it(tmp_path):
    path = tmp_path / "tuned.yaml"
    with pytest.raises(ConfigError, match="cdr tune") as err:
        load_preset("tuned", "cnn", path)
    assert str(path) in str(err.value)
    assert "dvc repro tune" in str(err.value)


def test_tuned_preset_per_model_sections(tmp_path):
    path = tmp_path / "tuned.yaml"
    path.write_text("cnn:\n  learning_rate: 0.0003\nmlp:\n  learning_rate: 0.001\n  gamma: 0.9\n")
    overrides = {"learning_rate": 0.5, "buffer_size": 20_000}
    cnn = load_preset("tuned", "cnn", path, overrides)
    mlp = load_preset("tuned", "mlp", path, overrides)
    # Tuned values win over the params.yaml section, which still sets what was not searched.
    assert (cnn.learning_rate, cnn.gamma, cnn.buffer_size) == (0.0003, 0.95, 20_000)
    assert (mlp.learning_rate, mlp.gamma, mlp.buffer_size) == (0.001, 0.9, 20_000)


def test_tuned_preset_flat_file_and_errors(tmp_path):
    path = tmp_path / "tuned.yaml"
    path.write_text("learning_rate: 0.0003\n")
    assert load_preset("tuned", "mlp", path).learning_rate == 0.0003
    path.write_text("cnn:\n  learning_rate: 0.0003\n")
    with pytest.raises(ConfigError, match="not for 'mlp'"):
        load_preset("tuned", "mlp", path)
    path.write_text("cnn:\n  gamma: 0.9\nlearning_rate: 0.0003\n")
    with pytest.raises(ConfigError, match="learning_rate"):
        load_preset("tuned", "cnn", path)
    path.write_text("learning_rat: 0.0003\n")
    with pytest.raises(ConfigError, match="learning_rat"):
        load_preset("tuned", "cnn", path)


def test_unknown_preset_lists_the_choices(tmp_path):
    with pytest.raises(ConfigError, match="'zoo'") as err:
        load_preset("zoo", "cnn", tmp_path / "tuned.yaml")
    assert "paper" in str(err.value)
    assert "tuned" in str(err.value)


@pytest.mark.parametrize(
    ("values", "field"),
    [
        ({"learning_rate": -0.1}, "learning_rate"),
        ({"gamma": 1.5}, "gamma"),
        ({"eps_decay": 1.0}, "eps_decay"),
        ({"exploration": "cosine"}, "exploration"),
        ({"batch_size": 0}, "batch_size"),
        ({"eps0": 0.01}, "eps_min"),
        ({"buffer_size": 16, "batch_size": 32}, "buffer_size"),
        ({"gama": 0.9}, "gama"),
    ],
)
def test_agent_config_rejects_bad_values(values, field):
    with pytest.raises(ConfigError, match=field):
        validate(AgentConfig, values, source="params.yaml")


def test_every_field_has_a_description():
    missing = [k for k, f in AgentConfig.model_fields.items() if not f.description]
    assert missing == []
