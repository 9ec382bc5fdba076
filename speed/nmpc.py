"""The nonlinear MPC's plan time and the cost of the agent that learned from it, per control
period, against their targets: the NMPC plans in real time on one core (plan time per
simulated second at most 1 s), the agent at most 1 % of the NMPC's compute per period.

    python -m speed.nmpc [--cars 1 16] [--seconds 5]

Each configuration drives ``cars`` cars on the headline road (ISO 8608 class C at 20 m/s,
Kalman estimate, the default preview sensor) for ``seconds`` of simulated time: the NMPC at its
defaults (``nmpc-preview``; its wall time in planning, ``NMPC.plan_seconds``) and the shipped
agent ``nmpc-imitation`` (one torch thread: its policy network's forward pass, and its whole
``predict`` with normalisation and Stable-Baselines3's conversions). It prints each per
car-period and as a share of the NMPC's.
"""

from __future__ import annotations

import argparse
import time

from mr_suspension_env.agents import shipped_agents
from mr_suspension_env.agents.policy import load
from mr_suspension_env.benchmark.protocol import CONTROLLERS
from mr_suspension_env.controllers.evaluate import Policy, run_policies

ROAD = {"road": "iso8608", "road_class": "C", "speed": 20.0, "preview": True}


class Timed:
    """An agent's ``predict`` with its wall time counted, and the wall time of its policy
    network's forward pass alone on the same normalised observations (the compute a deployed
    policy needs; ``predict`` adds Stable-Baselines3's conversions and checks)."""

    def __init__(self, predictor) -> None:
        self.predictor, self.seconds, self.network, self.calls = predictor, 0.0, 0.0, 0

    def predict(self, obs, state=None, episode_start=None, deterministic=True):
        import torch

        from mr_suspension_env.agents.imitation import _policy_mean

        began = time.perf_counter()
        out = self.predictor.predict(obs, state, episode_start, deterministic)
        self.seconds += time.perf_counter() - began
        normal = torch.as_tensor(self.predictor.normalizer.normalize_obs(obs.astype("float32")))
        began = time.perf_counter()
        with torch.no_grad():
            _policy_mean(self.predictor.model.policy, normal)
        self.network += time.perf_counter() - began
        self.calls += 1
        return out


def measure(cars: int, seconds: float) -> tuple[float, float, float]:
    """(NMPC plan time, agent network time, agent predict time) [s] per car-period on ``cars``
    cars."""
    import torch

    torch.set_num_threads(1)
    cls, kwargs = CONTROLLERS["nmpc-preview"]
    built = []

    def make(env):
        built.append(cls(env, **kwargs))
        return built[-1]

    run = next(p for p in shipped_agents() if p.name == "nmpc-imitation")
    predictor, config = load(run)
    agent = Timed(predictor)
    observation = config["env_kwargs"]["observation"]
    policies = [Policy("nmpc-preview", make),
                Policy("agent", lambda env: agent, observation=observation)]  # fmt: skip
    run_policies(policies, list(range(cars)), episode_length=seconds, **ROAD)
    periods = agent.calls * cars
    return built[0].plan_time_per_period(), agent.network / periods, agent.seconds / periods


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cars", type=int, nargs="+", default=[1, 16])
    parser.add_argument("--seconds", type=float, default=5.0)
    args = parser.parse_args()
    period = 0.01
    for cars in args.cars:
        plan, network, predict = measure(cars, args.seconds)
        print(f"{cars:3d} cars: NMPC plan {1e3 * plan:.3f} ms a car-period ({plan / period:.3f} s "
              f"a simulated second; target <= 1); agent: network {1e3 * network:.4f} ms "
              f"({100 * network / plan:.2f} % of the NMPC's; target <= 1 %), through SB3's "
              f"predict {1e3 * predict:.4f} ms ({100 * predict / plan:.2f} %)")  # fmt: skip


if __name__ == "__main__":
    main()
