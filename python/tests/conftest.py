"""Shared helpers: which envs exist, and whether frames can be drawn here."""

import os

import pytest

import magnets

CLASSIC = ["CartPole-v1", "MountainCar-v0", "MountainCarContinuous-v0", "Acrobot-v1", "Pendulum-v1"]


def render_available() -> bool:
    """Whether a graphics adapter draws frames here; where CI requires rendering, a missing
    adapter fails instead of skipping."""
    env = magnets.make("CartPole-v1", render_mode="rgb_array")
    env.reset(seed=0)
    try:
        env.render()
        return True
    except RuntimeError as e:
        if os.environ.get("MAGNETS_REQUIRE_RENDER"):
            raise AssertionError(f"MAGNETS_REQUIRE_RENDER is set but frames cannot be drawn: {e}")
        return False


@pytest.fixture(scope="session")
def can_render() -> bool:
    return render_available()
