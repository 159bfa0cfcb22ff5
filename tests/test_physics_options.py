"""Physics option overrides reach both backends alike, and the substep loop's unroll is a schedule.

``bugjax._src.physics.model.with_options`` rewrites the robot MJCF's ``<option>``; the MJX backend
takes the text as ``build(robot_xml=...)`` and MuJoCo C through ``arena_to_mjcf(robot=...)``.
``build(unroll=...)`` fuses substeps of a tick per iteration of the substep loop.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest
from mujoco import mjx

from bugjax._src.errors import BugjaxError
from bugjax._src.physics import mjx_backend as mb
from bugjax._src.physics import model as robot_model
from bugjax._src.physics import timing
from bugjax._src.physics.mujoco_backend import Episode
from envgen.arena import from_boxes
from envgen.mjcf import arena_to_mjcf

SCRIPT = timing.SCRIPT[:90]  # drive into the wall at x = 2 (contact from tick ~66), turn, slide


@pytest.fixture(scope="module")
def room():
    return from_boxes(timing.ROOM, start=(0.0, 0.0), target=(-1.0, -1.0), heading=0.0, size=6.0)


@pytest.fixture(scope="module")
def scripted():
    return jax.jit(mb.scripted)


def test_with_options_sets_timestep_and_integrator_on_both_backends(room):
    xml = robot_model.with_options(robot_model.robot_xml(), {"timestep": 0.02, "integrator": "Euler"})
    c = Episode(arena_to_mjcf(room, robot=xml))
    model = mb.build([room], robot_xml=xml)
    assert c.model.opt.timestep == pytest.approx(0.02) and c.substeps == 5
    assert float(model.physics.opt.timestep) == pytest.approx(0.02) and model.substeps == 5
    assert c.model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    assert model.physics.opt.integrator == mjx.IntegratorType.EULER
    # The shipped options not named stay: the solver limits of footbot.xml.
    assert (c.model.opt.iterations, c.model.opt.ls_iterations) == (4, 4)
    assert (model.physics.opt.iterations, model.physics.opt.ls_iterations) == (4, 4)


def test_with_options_refuses_text_that_is_not_xml():
    with pytest.raises(BugjaxError, match="does not parse"):
        robot_model.with_options("<mujoco><option", {"timestep": 0.02})


@pytest.mark.slow  # an MJX compile of the scripted episode at 5 substeps; run with -m slow
def test_overridden_timestep_keeps_backend_parity_through_a_wall_hit(room, scripted):
    """A parity run: the default suite's test_with_options_sets_timestep_and_integrator_on_both_backends
    checks that the override reaches both backends' models (timestep, substeps, integrator), and
    tests/test_physics_parity.py the two backends' parity at the shipped timestep."""
    # Both backends at 0.02 s x 5: if either ignored the override, the robot's 10 ms velocity lag
    # and the softer contact would separate them by millimetres at the wall.
    xml = robot_model.with_options(robot_model.robot_xml(), {"timestep": "0.02"})
    pc, _ = Episode(arena_to_mjcf(room, robot=xml)).run(SCRIPT)
    pm, _ = scripted(mb.select_arena(mb.build([room], robot_xml=xml), 0), jnp.asarray(SCRIPT))
    shipped, _ = Episode.from_arena(room).run(SCRIPT)
    assert np.abs(np.asarray(pm)[:, :2] - pc[:, :2]).max() < 1e-3
    assert np.abs(shipped[:, :2] - pc[:, :2]).max() > 1e-3  # the override does change the physics


@pytest.mark.slow  # two MJX compiles of the scripted episode; run with -m slow
def test_unrolled_substeps_step_the_rolled_physics(room, scripted):
    # The same 10 substeps per tick fused into one loop iteration. XLA fuses the unrolled body
    # differently, so float32 rounding may differ (the study measured it); a lost, repeated or reordered substep would move the robot by millimetres at the wall.
    rolled = [np.asarray(x) for x in scripted(mb.select_arena(mb.build([room]), 0), jnp.asarray(SCRIPT))]
    fused = [np.asarray(x) for x in scripted(mb.select_arena(mb.build([room], unroll=10), 0), jnp.asarray(SCRIPT))]
    assert rolled[0][-1, 0] > 1.8  # the script reached the wall
    assert np.abs(fused[0] - rolled[0]).max() < 1e-5
    assert np.abs(fused[1] - rolled[1]).max() < 1e-4


@pytest.mark.parametrize("unroll", [0, 11, True, 2.0])
def test_build_refuses_an_unroll_outside_the_substeps(room, unroll):
    with pytest.raises(BugjaxError, match="unroll"):
        mb.build([room], unroll=unroll)
