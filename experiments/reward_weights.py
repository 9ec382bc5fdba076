"""How the default reward ranks the passive frontier.

Runs every constant current 0-0.8 A on the tuning roads (ISO 8608 class C at 20 m/s, seeds
0-15, 20 s) and prints, per current, the mean episode reward, its terms and the benchmark's
metrics. The default weights (``mr_suspension_env.envs.spec.REWARD_TERMS``) were chosen so that
the reward falls monotonically with the current, as a_w (the benchmark's comfort metric)
rises, while deflection and tyre load keep a visible share of it.

    python experiments/reward_weights.py   # 10 s warm; writes results/reward_weights.md
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from mr_suspension_env.envs.spec import REWARD_TERMS
from mr_suspension_env.envs.vector import MRQuarterCarVectorEnv

SEEDS = list(range(16))
CURRENTS = [round(0.1 * k, 1) for k in range(9)]


def main() -> None:
    lines = [
        "# The default reward on the passive frontier",
        "",
        "`python experiments/reward_weights.py`: class C at 20 m/s, 20 s, tuning seeds 0-15. "
        "Episode reward = sum over steps of the weighted terms (means over the 16 roads).",
        "",
        "| current [A] | episode reward | " + " | ".join(REWARD_TERMS) + " | a_w [m/s^2] | "
        "deflection RMS [mm] | tyre load RMS [%] |",
        "|---" * (len(REWARD_TERMS) + 5) + "|",
    ]
    rewards = []
    for current in CURRENTS:
        env = MRQuarterCarVectorEnv(len(SEEDS), action_mode="physical", observation="sensors")
        env.reset(seed=SEEDS)
        total = np.zeros(len(SEEDS))
        terms = {name: np.zeros(len(SEEDS)) for name in REWARD_TERMS}
        action = np.full((len(SEEDS), 1), current, dtype=np.float32)
        while True:
            _, reward, _, truncated, info = env.step(action)
            total += reward
            for name in REWARD_TERMS:
                terms[name] += info["reward_terms"][name]
            if truncated.all():
                metrics = info["episode_metrics"]
                break
        rewards.append(total.mean())
        lines.append(
            f"| {current:.1f} | {total.mean():.1f} | "
            + " | ".join(f"{terms[n].mean():.1f}" for n in REWARD_TERMS)
            + f" | {np.mean(metrics['weighted_rms']):.3f} | "
            f"{1e3 * np.mean(metrics['deflection_rms']):.2f} | "
            f"{100 * np.mean(metrics['dynamic_tyre_load_rms']):.1f} |"
        )
    monotone = all(a > b for a, b in itertools.pairwise(rewards))
    lines += [
        "",
        f"Reward falls monotonically with the current: {'yes' if monotone else 'NO'}.",
        "",
    ]
    text = "\n".join(lines)
    out = Path(__file__).with_name("results") / "reward_weights.md"
    out.write_text(text)
    print(text)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
