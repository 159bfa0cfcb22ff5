"""The hand-written ray cast against MuJoCo's own ``mj_ray``, and the nearest-wall capacity bound."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from bugjax._src.physics import rays
from bugjax._src.physics import walls as W

HEIGHT = 0.25  # ray height: wall mid-height


def _boxes(rng, n):
    centre = rng.uniform(-3, 3, (n, 2))
    half = rng.uniform(0.02, 1.0, (n, 2))
    return np.c_[centre, half]


def _mujoco_world(boxes):
    spec = mujoco.MjSpec()
    for cx, cy, hx, hy in boxes:
        g = spec.worldbody.add_geom()
        g.type = mujoco.mjtGeom.mjGEOM_BOX
        g.pos = [cx, cy, 0.25]
        g.size = [hx, hy, 0.25]
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


@pytest.fixture(scope="module")
def cast():
    return jax.jit(rays.cast)


def test_cast_matches_mj_ray_on_random_boxes(cast):
    rng = np.random.default_rng(3)
    boxes = _boxes(rng, 40)
    model, data = _mujoco_world(boxes)
    n = 400
    angle = rng.uniform(-np.pi, np.pi, n)
    angle[:40] = np.round(angle[:40] / (np.pi / 2)) * (np.pi / 2)  # axis-parallel rays too
    direction = np.c_[np.cos(angle), np.sin(angle), np.zeros(n)]
    direction[:40, :2] = np.round(direction[:40, :2])  # exact zeros: no NaN, same answer
    origin = np.c_[rng.uniform(-4, 4, (n, 2)), np.full(n, HEIGHT)]
    geom = np.zeros(1, dtype=np.int32)
    want = np.array([mujoco.mj_ray(model, data, o, d, None, 1, -1, geom) for o, d in zip(origin, direction)])
    pos = np.c_[boxes[:, :2], np.full(len(boxes), 0.25)]
    size = np.c_[boxes[:, 2:], np.full(len(boxes), 0.25)]
    got = np.asarray(cast(jnp.asarray(origin, jnp.float32), jnp.asarray(direction, jnp.float32),
                          jnp.asarray(pos, jnp.float32), jnp.asarray(size, jnp.float32)))
    assert np.all(np.isfinite(got) == (want >= 0))
    hit = want >= 0
    assert hit.mean() > 0.5
    assert np.abs(got[hit] - want[hit]).max() < 2e-5
    # Some rays start inside a box: both read the distance to the face they leave through.
    inside = np.array([any(abs(o[0] - b[0]) < b[2] and abs(o[1] - b[1]) < b[3] for b in boxes) for o in origin])
    assert inside.sum() > 10 and np.all(hit[inside])


def test_boxes_off_the_ray_height_are_never_hit(cast):
    origin = jnp.array([[0.0, 0.0, HEIGHT]])
    direction = jnp.array([[1.0, 0.0, 0.0]])
    pos = jnp.array([[1.0, 0.0, -100.0], [3.0, 0.0, 0.25]])  # a parked slot in the way, a wall
    size = jnp.array([[0.5, 0.5, 0.05], [0.1, 0.1, 0.25]])
    assert float(cast(origin, direction, pos, size)[0]) == pytest.approx(2.9)


def test_crowding_never_undercounts():
    rng = np.random.default_rng(5)
    for trial in range(20):
        boxes = _boxes(rng, 12) * np.array([0.3, 0.3, 0.15, 0.15])  # dense clutter
        bound = W.crowding(boxes)
        dense = W.dense_count(boxes, W.REACH, 0.05)
        points = rng.uniform(-1.5, 1.5, (4000, 2))
        gap = np.maximum(np.abs(points[:, None] - boxes[None, :, :2]) - boxes[None, :, 2:], 0.0)
        count = (np.hypot(gap[..., 0], gap[..., 1]) <= W.REACH).sum(axis=1).max()
        assert count <= dense and count <= bound, trial
        # The per-wall window count equals the definition: every lattice point against every wall.
        grow = W.REACH + 0.05 / np.sqrt(2)
        lo = (boxes[:, :2] - boxes[:, 2:]).min(axis=0) - grow
        n = np.floor(((boxes[:, :2] + boxes[:, 2:]).max(axis=0) + grow - lo) / 0.05).astype(int) + 1
        lattice = lo + 0.05 * np.stack(np.meshgrid(np.arange(n[0]), np.arange(n[1]), indexing="ij"), -1).reshape(-1, 2)
        gap = np.maximum(np.abs(lattice[:, None] - boxes[None, :, :2]) - boxes[None, :, 2:], 0.0)
        assert dense == (np.hypot(gap[..., 0], gap[..., 1]) <= grow).sum(axis=1).max(), trial


def test_pack_parks_unused_slots_below_the_floor():
    walls = np.array([(1.0, 2.0, 0.5, 0.05), (-1.0, 0.0, 0.05, 2.0)])
    pos, size = W.pack(walls, 0.5, 5)
    assert np.allclose(pos[:2], [(1.0, 2.0, 0.25), (-1.0, 0.0, 0.25)])
    assert np.allclose(size[:2], [(0.5, 0.05, 0.25), (0.05, 2.0, 0.25)])
    assert np.all(pos[2:, 2] + size[2:, 2] < -10)  # out of reach of the robot and every ray
