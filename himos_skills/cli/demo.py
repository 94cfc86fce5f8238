"""``himos demo``: the world alone, without skills (``make demo`` is an evaluation instead).

It draws an unseen apartment with a sampled episode, drives the robot through it for a
while with a simple bump-and-turn controller (a reactive wanderer, not a search policy),
and writes the plan with the driven trajectory, a first-person GIF and a JSON summary into
its own folder (``out/demo_drive``), not ``make demo``'s ``out/demo``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from himos_skills.io.output_folder import prepare_output_folder

WANDER_BACK_STEPS = 4  # steps the wanderer backs off after bumping into something
WANDER_TURN_STEPS = (6, 16)  # then it turns for a random number of steps in this range


def _wander(rng: np.random.Generator, state: dict, collided: bool) -> np.ndarray:
    if collided and state.get("back", 0) == 0 and state.get("turn", 0) == 0:
        state["back"] = WANDER_BACK_STEPS
        state["turn"] = int(rng.integers(*WANDER_TURN_STEPS))
        state["direction"] = float(rng.choice([-1.0, 1.0]))
    if state.get("back", 0) > 0:
        state["back"] -= 1
        return np.array([-0.5, 0.0], dtype=np.float32)
    if state.get("turn", 0) > 0:
        state["turn"] -= 1
        return np.array([0.0, state["direction"]], dtype=np.float32)
    return np.array([1.0, float(rng.uniform(-0.2, 0.2))], dtype=np.float32)


# Not out/demo: that is `make demo`'s evaluation folder, whose summary.json this would overwrite.
DEFAULT_OUT = Path("out/demo_drive")


def demo(
    out: Annotated[Path, typer.Option(help="folder for the pictures and the summary")] = DEFAULT_OUT,
    scene: Annotated[str, typer.Option(help="apartment to drive in")] = "unseen_01",
    seed: Annotated[int, typer.Option(help="episode seed (non-negative)", min=0)] = 0,
    steps: Annotated[int, typer.Option(help="low-level steps to drive", min=1)] = 300,
) -> None:
    """Draw an apartment, step the robot through it, and write what it saw."""
    import imageio.v3 as iio
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from tqdm import tqdm

    from himos_skills.envs.interactive_search import InteractiveSearchEnv
    from himos_skills.sim.episode import layout_overlay
    from himos_skills.sim.plan_drawing import draw_plan

    prepare_output_folder(out)
    env = InteractiveSearchEnv(scenes=scene, mode="eval", num_objects=3)
    obs, info = env.reset(seed=seed)
    assert env.layout is not None and env.world is not None
    rng = np.random.default_rng(seed)
    state: dict = {}
    trajectory = [obs["pose"][:2].copy()]
    frames = []
    collided = False
    for step in tqdm(range(steps), desc="driving", unit="step"):
        obs, reward, terminated, truncated, info = env.step(_wander(rng, state, collided))
        collided = bool(obs["robot_state"][-1])
        trajectory.append(obs["pose"][:2].copy())
        if step % 3 == 0:
            semantic = (obs["semantic"].astype(np.float32) * 37 % 255).astype(np.uint8)
            frames.append(np.concatenate([obs["rgb"], np.repeat(semantic[:, :, None], 3, axis=2)], axis=1))
        if terminated or truncated:
            break
    fig, ax = plt.subplots(figsize=(8, 8))
    draw_plan(env.world.apartment, ax, overlay=layout_overlay(env.layout, env.world.catalog))
    path = np.array(trajectory)
    ax.plot(path[:, 0], path[:, 1], color="tab:blue", linewidth=1.5, label="driven path")
    ax.set_title(f"{scene}: episode seed {seed}, {info['steps']} steps, {info['path_length']:.1f} m, {info['collisions']} collisions")
    fig.savefig(out / "plan.png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    iio.imwrite(out / "camera.gif", np.stack(frames), duration=100, loop=0)
    summary = {k: v for k, v in info.items() if k != "newly_found"}
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    env.close()
    typer.echo(json.dumps(summary, indent=2))
    typer.echo(f"wrote {out / 'plan.png'}, {out / 'camera.gif'}, {out / 'summary.json'}")
