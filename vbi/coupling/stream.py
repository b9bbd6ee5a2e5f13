"""The steps a march holds at once: a window that hands each finished chunk to a sink.

A coupling method marches chunk by chunk through :meth:`Window.chunks`::

    for lo, hi, state, force in self.window.chunks(size):
        for k in range(lo, hi):
            j = k - lo + 1          # state[j] is step k, state[j - 1] step k - 1
            ...                     # fill state[j] (q, q̇, q̈) and force[j]

Row 0 of ``state`` and ``force`` is the step before the chunk (step lo − 1: the initial state
for the first chunk), rows 1 … hi − lo are the chunk's steps. When the method asks for the
next chunk, the finished one is checked for divergence
(:func:`~vbi.coupling.divergence.check_march`: a non-finite state or unbounded contact
forces are a :class:`~vbi.coupling.errors.MarchFailed` at its step) and handed to the sink,
``sink(lo, states (m, 3, n), forces (m, n_wheels))`` (step 0 included in the first call), and
its last row becomes row 0 of the next. The buffers are reused for the next chunk (a sink
copies what it keeps), never after the last one: a sink given the whole march in one call
(lo = 0, m = n_t) may keep views of it, as :class:`vbi.reduce.Reducer` does.

Two storages, one code path for the methods:

* with a sink, the window holds ``capacity + 1`` steps (the largest chunk asked for and the
  step before it): the march's memory is bounded by the chunk size, whatever its length;
* without one (``sink=None``), the window is the whole history (views into one
  (n_t, 3, n) array, nothing copied), returned as :attr:`Window.state` and
  :attr:`Window.force` (what :func:`vbi.coupling.march` gives callers that want the state).

:attr:`Window.held` is the largest number of steps the window held at once (its rows), the
property the memory tests assert on.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

from vbi.coupling.divergence import check_march

__all__ = ["CHUNK", "ChunkSink", "Window", "check_finished"]

#: Default steps per chunk handed to a sink (a few MB of state for a large bridge).
CHUNK = 512

#: ``sink(lo, states, forces)``: states (m, 3, n) of q, q̇, q̈ and contact forces (m, n_wheels;
#: N, compression +) of the time indices lo … lo + m − 1.
ChunkSink = Callable[[int, np.ndarray, np.ndarray], None]


class Window:
    """The steps of a march held at once (see the module docstring).

    Parameters
    ----------
    t : ndarray (n_t,)
        Times (s).
    start : ndarray (3, n)
        q, q̇, q̈ at t₀.
    force0 : ndarray (n_wheels,)
        Contact forces at t₀ (N, compression +).
    scale : float
        The vehicles' total weight (N), for the divergence check.
    sink : callable, optional
        Receives every finished chunk; None keeps the whole history.
    capacity : int
        Steps per chunk the buffer is first sized for (it grows if a method asks for more).
    """

    def __init__(
        self,
        t: np.ndarray,
        start: np.ndarray,
        force0: np.ndarray,
        scale: float,
        sink: ChunkSink | None = None,
        capacity: int = CHUNK,
    ):
        self.t = t
        self.n_t = n_t = len(t)
        self.sink = sink
        self.scale = scale
        self.n = n = start.shape[1]
        n_w = len(force0)
        rows = n_t if sink is None else min(n_t, capacity + 1)
        self._state = np.empty((rows, 3, n))
        self._force = np.empty((rows, n_w))
        self._state[0], self._force[0] = start, force0
        #: steps lo, hi of the open chunk (rows 1 … hi − lo of the buffer)
        self._open: tuple[int, int] | None = None
        self.done = 1  # steps finished (step 0 is given)
        self.held = 1

    # ------------------------------------------------------------------ marching

    def chunks(self, size: int = CHUNK) -> Iterator[tuple[int, int, np.ndarray, np.ndarray]]:
        """(lo, hi, state, force) for steps 1 … n_t − 1 in chunks of ``size`` steps: ``state``
        (hi − lo + 1, 3, n) and ``force`` (hi − lo + 1, n_wheels), row 0 the step lo − 1.

        Each chunk is closed (checked, handed on) when the next is asked for, the last one
        when the loop ends."""
        for lo in range(self.done, self.n_t, max(1, int(size))):
            hi = min(self.n_t, lo + max(1, int(size)))
            yield (lo, hi, *self.open(lo, hi))
            self.close()

    def open(self, lo: int, hi: int) -> tuple[np.ndarray, np.ndarray]:
        """Views for steps lo … hi − 1 and the step before (row 0); ``lo`` must be the first
        step not done."""
        if lo != self.done or self._open is not None or hi <= lo or hi > self.n_t:
            raise ValueError(f"window: chunk [{lo}, {hi}) does not follow step {self.done - 1}")
        self._open = (lo, hi)
        if self.sink is None:
            a = lo - 1
        else:
            a = 0
            if hi - lo + 1 > len(self._state):  # a method asked for a larger chunk
                self._grow(hi - lo + 1)
        self.held = max(self.held, hi - lo + 1 if self.sink is not None else self.n_t)
        b = a + hi - lo + 1
        return self._state[a:b], self._force[a:b]

    def close(self) -> None:
        """Check the open chunk, hand it to the sink, keep its last step as row 0."""
        lo, hi = self._open
        self._open = None
        m = hi - lo
        first = 1 if lo > 1 else 0  # the first chunk also hands on step 0
        if self.sink is None:
            rows = slice(lo - 1 + first, hi)
        else:
            rows = slice(first, m + 1)
        state, force = self._state[rows], self._force[rows]
        check_march(self.t, state, force, self.scale, lo - 1 + first)
        if self.sink is not None:
            self.sink(lo - 1 + first, state, force)
            if hi < self.n_t:  # the last chunk's rows are left as the sink saw them
                self._state[0], self._force[0] = self._state[m], self._force[m]
        self.done = hi

    def put(self, lo: int, states: np.ndarray, forces: np.ndarray) -> None:
        """Take steps lo … lo + m − 1 computed elsewhere (a whole-history method's own arrays,
        rows of the state at those steps), in chunks of the window's capacity."""
        size = max(1, len(self._state) - 1) if self.sink is not None else len(states)
        for a in range(0, len(states), size):
            b = min(len(states), a + size)
            state, force = self.open(lo + a, lo + b)
            state[1:], force[1:] = states[a:b], forces[a:b]
            self.close()

    def _grow(self, rows: int) -> None:
        state, force = self._state, self._force
        self._state = np.empty((rows, *state.shape[1:]))
        self._force = np.empty((rows, force.shape[1]))
        self._state[0], self._force[0] = state[0], force[0]

    # ------------------------------------------------------------------ results

    @property
    def complete(self) -> bool:
        return self.done == self.n_t

    @property
    def state(self) -> np.ndarray | None:
        """The whole history (n_t, 3, n) without a sink, else None."""
        return self._state if self.sink is None else None

    @property
    def force(self) -> np.ndarray | None:
        """The contact-force history (n_t, n_wheels) without a sink, else None."""
        return self._force if self.sink is None else None


def check_finished(window: Window, method: str) -> None:
    """A march must leave no step undone."""
    if not window.complete:
        raise RuntimeError(
            f"coupling method {method!r} marched {window.done - 1} of {window.n_t - 1} steps"
        )
