"""EpisodeRecorder: GIF frames carry a caption of the step; the picture tells driven from teleported path."""

from pathlib import Path

import numpy as np
import pytest
from conftest import make_context

from himos_skills.cli.run import DRIVEN, GIF_HEIGHT, TELEPORTED, EpisodeRecorder, caption, caption_band, path_runs
from himos_skills.sim.episode import TargetPlacement
from himos_skills.sim.semantics import SemanticClass
from himos_skills.skills.builtin import LocalExploration, NavigateToInstance


@pytest.fixture()
def ctx(two_rooms_world):
    """A plant in view in the left room, a vase out of sight in the right one, the door closed."""
    return make_context(two_rooms_world, targets=[TargetPlacement("plant", 3.5, 1.2), TargetPlacement("vase", 7.3, 3.3)], start=(2.0, 2.0, 0.0))


def _slot(ctx, kind: SemanticClass) -> int:
    return next(m.slot for m in ctx.registry.mapped(kind))


def test_each_frame_has_a_caption_band_that_follows_the_step(ctx) -> None:
    recorder = EpisodeRecorder(gif=True, every=1)
    recorder.attach(ctx)
    captions = [caption(ctx)]
    ctx.on_step.append(lambda c: captions.append(caption(c)))  # after the recorder's hook: same state
    LocalExploration(steps_eval=2).run(ctx)
    outcome = NavigateToInstance().run(ctx, slot=_slot(ctx, SemanticClass.TARGET))
    assert outcome.succeeded and outcome.found == ["plant"]
    assert captions[0] == "step    0 | - | found 0/2"
    assert captions[1] == "step    1 | local_exploration | found 0/2"
    assert captions[-1] == f"step {ctx.steps:>4} | navigate_to_instance | found 1/2"
    assert len(recorder.frames) == len(captions) == ctx.steps + 1
    band_height = recorder.frames[0].shape[0] - GIF_HEIGHT
    assert band_height > 0
    for frame, text in zip(recorder.frames, captions):
        band = frame[:band_height]
        assert np.array_equal(band, caption_band(text, frame.shape[1]))
        assert band.min() < band.max()  # text, not an empty band
    assert not np.array_equal(recorder.frames[1][:band_height], recorder.frames[2][:band_height])  # step 1 vs 2


def test_the_caption_says_the_episode_is_over_after_the_last_skill(ctx) -> None:
    navigate = NavigateToInstance()
    navigate.run(ctx, slot=_slot(ctx, SemanticClass.TARGET))
    ctx.task.targets[1].found = True  # the vase, as the found rule would mark it
    assert caption(ctx).endswith("| episode over | found 2/2")


def test_a_caption_too_long_for_the_frame_is_cut_visibly() -> None:
    short, cut = caption_band("step 1", 60), caption_band("step 1 | a_very_long_skill_name | found 0/3", 60)
    assert short.shape == cut.shape and cut.shape[1] == 60
    assert not np.array_equal(short, cut)
    assert not np.array_equal(caption_band("step 1", 120), caption_band("step 2", 120))


def test_teleport_mode_navigation_is_recorded_as_teleported_and_drive_mode_as_driven(ctx, two_rooms_world) -> None:
    recorder = EpisodeRecorder(gif=False)
    recorder.attach(ctx)
    assert NavigateToInstance(mode="teleport").run(ctx, slot=_slot(ctx, SemanticClass.TARGET)).succeeded
    assert recorder.moves and set(recorder.moves) == {TELEPORTED}

    other = make_context(two_rooms_world, targets=[TargetPlacement("plant", 3.5, 1.2), TargetPlacement("vase", 7.3, 3.3)], start=(2.0, 2.0, 0.0))
    driven = EpisodeRecorder(gif=False)
    driven.attach(other)
    assert NavigateToInstance(mode="drive").run(other, slot=_slot(other, SemanticClass.TARGET)).succeeded
    assert len(driven.moves) == other.steps
    # the base moved only by driving; the last step turns it to face the plant on the spot
    assert {kind for kind, a, b in zip(driven.moves, driven.poses, driven.poses[1:]) if a != b} == {DRIVEN}


def test_the_picture_draws_teleported_segments_dashed_and_labels_both(ctx, tmp_path: Path) -> None:
    recorder = EpisodeRecorder(gif=False)
    recorder.attach(ctx)
    assert NavigateToInstance(mode="drive").run(ctx, slot=_slot(ctx, SemanticClass.TARGET)).succeeded
    assert NavigateToInstance(mode="teleport").run(ctx, slot=_slot(ctx, SemanticClass.DOOR)).succeeded
    fig = recorder.picture("both kinds")
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["driven path", "teleported path", "start"]
    styles = {line.get_label(): line.get_linestyle() for line in ax.get_lines() if line.get_label().endswith("path")}
    assert styles == {"driven path": "-", "teleported path": "--"}
    recorder.write_picture(tmp_path / "map.png", "both kinds")
    assert (tmp_path / "map.png").read_bytes()[:4] == b"\x89PNG"


def test_a_path_only_driven_has_no_teleported_label(ctx) -> None:
    recorder = EpisodeRecorder(gif=False)
    recorder.attach(ctx)
    assert NavigateToInstance(mode="drive").run(ctx, slot=_slot(ctx, SemanticClass.TARGET)).succeeded
    labels = [t.get_text() for t in recorder.picture("driven").axes[0].get_legend().get_texts()]
    assert labels == ["driven path", "start"]


def test_path_runs_keep_a_turn_inside_the_run_it_interrupts() -> None:
    poses = [(0.0, 0.0), (0.5, 0.0), (0.5, 0.0), (1.0, 0.0), (1.1, 0.0), (1.2, 0.0)]
    moves = [TELEPORTED, DRIVEN, TELEPORTED, DRIVEN, DRIVEN]  # the second step turned on the spot
    runs = path_runs(poses, moves)
    assert [kind for kind, _ in runs] == [TELEPORTED, DRIVEN]
    assert runs[0][1].tolist() == [[0.0, 0.0], [0.5, 0.0], [0.5, 0.0], [1.0, 0.0]]
    assert runs[1][1].tolist() == [[1.0, 0.0], [1.1, 0.0], [1.2, 0.0]]


def test_under_paper_accounting_the_arm_s_ticks_are_in_the_gif(ctx) -> None:
    """An interaction's ticks are not steps under ``paper``; frames follow the control ticks,
    so a physical opening is in the GIF although the step counter stands still."""
    import dataclasses

    from himos_skills.skills.motion import play_motion

    ctx.task.config = dataclasses.replace(ctx.task.config, accounting="paper")
    recorder = EpisodeRecorder(gif=True, every=2)
    recorder.attach(ctx)
    steps, frames = ctx.steps, len(recorder.frames)

    def arm_motion():
        for _ in range(6):
            yield 0.0

    list(play_motion(ctx, arm_motion(), "moving the arm"))
    assert ctx.steps == steps  # interaction time, not steps
    assert len(recorder.frames) == frames + 3  # a frame every 2 of its 6 ticks
