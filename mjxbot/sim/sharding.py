"""Spreading a batch over every device: the robot axis padded and sharded over all
devices of all processes, what every robot reads replicated, results gathered to every
process (`jax.sharding`; one process per host under ``jax.distributed``)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from jax.experimental import multihost_utils
from jax.sharding import Mesh, NamedSharding, PartitionSpec


def _mesh() -> Mesh | None:
    """All devices of all processes (one process per host under ``jax.distributed``)."""
    devices = jax.devices()
    return Mesh(np.array(devices), ("robots",)) if len(devices) > 1 else None


def _place(tree, spec: PartitionSpec):
    """Every process holds the same values; each puts its devices' part in place."""
    mesh = _mesh()
    if mesh is None:
        return tree
    sharding = NamedSharding(mesh, spec)

    def put(leaf):
        host = np.asarray(leaf)
        return jax.make_array_from_callback(host.shape, sharding, lambda index: host[index])

    return jax.tree.map(put, tree)


def spread(tree, n: int):
    """Pads the robot axis (length ``n``) to a multiple of the device count and shards it
    over the devices, so a host with several GPUs (or several hosts) runs it on all."""
    pad = (-n) % jax.device_count()
    if pad:
        tree = jax.tree.map(lambda a: jnp.concatenate([a, jnp.repeat(a[-1:], pad, 0)]),
                            tree)
    return _place(tree, PartitionSpec("robots"))


def replicate(tree):
    """Puts what every robot reads (model, maps) on every device."""
    return _place(tree, PartitionSpec())


def gather(tree):
    """Device arrays (possibly spread over hosts) as NumPy arrays on every process."""
    if jax.process_count() > 1:
        return multihost_utils.process_allgather(tree, tiled=True)
    return jax.device_get(tree)
