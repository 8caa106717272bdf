"""glibc's ``srand``/``rand`` in JAX, so each robot draws what the report's C++ draws.

The seed controller calls ``rand()`` for its wander distances and random turns. glibc's
``rand()`` is its additive feedback generator (TYPE_3): ``srand(s)`` fills ``r[0..30]``
with a multiplicative congruential sequence from ``s``, copies ``r[0..2]`` to
``r[31..33]``, then every value is ``r[i] = r[i-3] + r[i-31]`` (mod 2^32) and the k-th
call returns ``r[k + 344] >> 1``. A robot seeded as a MobileSim run's controller was
(``srand(repeat + 1)``, or 1, the default) makes the same draws as long as it takes the
same branches.

`State` keeps the last 34 values; `peek` gives the next three outputs without consuming
them, `advance` consumes some.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

RAND_MAX = 2**31 - 1
DISCARDED = 310  # srand's warm-up draws


class State(NamedTuple):
    r: jnp.ndarray  # (34,) uint32: r[i-34] .. r[i-1]


def _next(r):
    value = r[-3] + r[-31]  # uint32 arithmetic wraps, as C's does
    return value, jnp.concatenate([r[1:], value[None]])


def seed(s) -> State:
    """The state after ``srand(s)`` (``s`` an unsigned int; 0 acts as 1)."""
    s = jnp.asarray(s, jnp.uint32)
    first = jax.lax.bitcast_convert_type(jnp.where(s == 0, jnp.uint32(1), s), jnp.int32)

    def lcg(word, _):
        # 16807 * word mod (2^31 - 1) by Schrage's method, in C's truncating int32 division.
        hi, lo = jax.lax.div(word, jnp.int32(127773)), jax.lax.rem(word, jnp.int32(127773))
        word = 16807 * lo - 2836 * hi
        word = jnp.where(word < 0, word + 2147483647, word)
        return word, word

    _, rest = jax.lax.scan(lcg, first, None, length=30)
    r = jax.lax.bitcast_convert_type(jnp.concatenate([first[None], rest]), jnp.uint32)
    r = jnp.concatenate([r, r[:3]])  # r[0..33]
    return State(jax.lax.fori_loop(0, DISCARDED, lambda _, r: _next(r)[1], r))


def peek(state: State, n: int = 3) -> jnp.ndarray:
    """The next ``n`` outputs of ``rand()`` (int32 in [0, RAND_MAX]), not consumed."""
    out, r = [], state.r
    for _ in range(n):
        value, r = _next(r)
        out.append((value >> 1).astype(jnp.int32))
    return jnp.stack(out)


def advance(state: State, count, most: int = 3) -> State:
    """The state after ``count`` (0..most, traced) calls of ``rand()``."""
    states, r = [state.r], state.r
    for _ in range(most):
        _, r = _next(r)
        states.append(r)
    return State(jnp.stack(states)[jnp.clip(count, 0, most)])
