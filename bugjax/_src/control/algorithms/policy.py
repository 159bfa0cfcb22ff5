"""policy: a learned navigator (an MLP or a GRU, ``bugjax._src.control.network``) in place of the bug rules.

It drives off at once and stays in FORWARD: no hit test, no wall following, no leave rule; its
``motion_to_goal`` is the network's command for this tick's observation (the noisy ranges, the
bearing and distance from the estimate, its previous command: ``network.observation``, the same
the environment ``bugjax.env`` gives a policy in training). Its state (``extra``) holds the
GRU's hidden units and the previous command.

The weights come from a checkpoint (``bugjax._src.control.checkpoint``), named in a config as
``[control.policy] checkpoint = "file"`` or on the CLI as ``--set policy.checkpoint=file`` (a sweep
on any arena of its training seeds is refused: ``check_arenas``); they
ride in ``ControlParams.algo["policy"]`` as arrays (one copy per episode in a batch), so policies
with different weights and the bugs run side by side in one compiled sweep program. A sweep or
an episode of it without a checkpoint is refused; a hook traced without weights (the contract
check, tests over every algorithm) runs an untrained GRU of 8 units from a fixed seed.
"""

import jax
import jax.numpy as jnp

from bugjax._src.control import checkpoint, network
from bugjax._src.control.spec import AlgorithmSpec, always, never
from bugjax._src.errors import BugjaxError

NAME = "policy"
UNTRAINED = ("gru", 8)  # the network of a policy without weights (module docstring)


def weights(p) -> dict:
    """The network weights ``p`` carries for this algorithm (the untrained ones when it has none)."""
    carried = p.algo.get(NAME, {})
    if "w_out" not in carried:
        return network.init(jax.random.PRNGKey(0), *UNTRAINED)
    return {k: v for k, v in carried.items() if k in network.shapes(*network.describe(carried))}


def init_extra(start, target):
    return {"h": jnp.zeros(network.HIDDEN_MAX, jnp.float32), "command": jnp.zeros(2, jnp.float32)}


def track(p, st, obs, f):
    x = st.extra[NAME]
    ob = network.observation(obs.ranges, obs.bearing, obs.distance, x["command"])
    h, action = network.apply(weights(p), x["h"], ob)
    return {"h": h, "command": jnp.stack(network.command(action))}


def motion_to_goal(p, st, obs):
    c = st.extra[NAME]["command"]
    return c[0], c[1]


def load(files: dict) -> dict:
    """The weights of ``files["checkpoint"]`` (a path): ``ControlParams.algo["policy"]``'s arrays."""
    return checkpoint.load(files["checkpoint"]).weights


def check_arenas(files: dict, seeds) -> None:
    """Refuse arenas the policy was trained on (its checkpoint's training seeds): never score a
    policy on its training arenas."""
    trained = checkpoint.load(files["checkpoint"]).training.get("train_seeds") or ()
    if isinstance(trained, dict):
        trained = range(int(trained["start"]), int(trained["start"]) + int(trained["count"]))
    both = sorted(set(trained) & set(seeds))
    if both:
        raise BugjaxError(f"policy checkpoint {files['checkpoint']} was trained on {len(both)} of this sweep's arenas "
                          f"(first seed {both[0]}); score it on arenas disjoint from its training seeds")


SPEC = AlgorithmSpec(
    name=NAME, label="Policy", color="#e6194b", leave=never, hit=never, watch_turn=never,
    skip_first_turn=always, motion_to_goal=motion_to_goal,
    extra={"h": ((network.HIDDEN_MAX,), "float32"), "command": ((2,), "float32")},
    init_extra=init_extra, track=track, files=("checkpoint",), load=load, check_arenas=check_arenas,
    description="a learned navigator (MLP or GRU from a checkpoint, trained by bugjax train)",
)
