"""The lifecycle every coupling method shares, written once (as SciPy's ``OdeSolver`` family).

A method is a subclass of :class:`CouplingMethod` that declares its ``name`` and its
``options`` and implements :meth:`CouplingMethod.march`. The base class

* validates the options (an option the method does not take is a :class:`MethodOptionError`
  naming it and listing those it takes; defaults fill the rest);
* checks that the method can run the system (:meth:`CouplingMethod.check_applicable`, raising
  :class:`~vbi.coupling.errors.MethodNotApplicable`);
* computes the initial state and holds the histories: a *streaming* method
  (:attr:`CouplingMethod.streams`) marches through :attr:`CouplingMethod.window`
  (:class:`~vbi.coupling.stream.Window`), which hands each finished chunk of steps to the
  run's sink and keeps only a bounded window; a whole-history method fills ``state``
  (n_t, 3, n) and ``contact_force`` (n_t, n_wheels) (row 0 set), handed to the sink in chunks
  after its march;
* reports progress: :meth:`CouplingMethod.step_done` now and then, and always the final
  ``progress(n_steps, n_steps)``;
* keeps the work counters ``factorizations``, ``solves``, ``iterations``: the method's own
  (:attr:`CouplingMethod.work`, incremented where the work is done) plus those of the solvers
  it :meth:`~CouplingMethod.track`\\ s (which count their own factorisations and solves);
* refuses a march that diverged (:func:`~vbi.coupling.divergence.check_march`, chunk by
  chunk: a non-finite state or unbounded contact forces are a
  :class:`~vbi.coupling.errors.MarchFailed`);
* builds the :class:`~vbi.coupling.march.March`.

A minimal method::

    class MovingForces(CouplingMethod):
        name = "my-method"

        def march(self):
            ...  # fill self.state[1:] and self.contact_force[1:]

    METHODS["my-method"] = MovingForces

A streaming one (bounded memory; see :mod:`vbi.coupling.stream`)::

    class MovingForces(CouplingMethod):
        name = "my-method"
        streams = True

        def march(self):
            for lo, hi, state, force in self.window.chunks(self.chunk):
                ...  # fill state[1:] and force[1:] (row 0 is step lo - 1)
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from vbi.coupling.divergence import check_march, force_scale
from vbi.coupling.errors import MethodOptionError
from vbi.coupling.initial import initial_state
from vbi.coupling.march import March, new_history
from vbi.coupling.stream import CHUNK, ChunkSink, Window, check_finished
from vbi.coupling.system import CoupledSystem

__all__ = ["CouplingMethod", "Option", "Work"]

Progress = Callable[[int, int], None]


@dataclass(frozen=True)
class Option:
    """An option a coupling method takes.

    Attributes
    ----------
    name : str
        Keyword (and key of the case's ``solver`` section).
    default : object
        Value when not given.
    check : callable, optional
        ``check(value) -> str | None``: None if the value is acceptable, else what is wrong.
    """

    name: str
    default: Any
    check: Callable[[Any], str | None] | None = None


@dataclass
class Work:
    """Work counters: matrix factorisations, linear solves (each call of a factor, any number of
    right-hand sides) and coupling iterations (per-step iterations summed, or sweeps)."""

    factorizations: int = 0
    solves: int = 0
    iterations: int = 0


class CouplingMethod:
    """Base of the coupling methods (see the module docstring).

    Parameters
    ----------
    system : CoupledSystem
    progress : callable, optional
        ``progress(steps_done, n_steps)``.
    **options
        The method's declared :attr:`options`.

    Raises
    ------
    MethodOptionError
        An option the method does not take, or a value its check refuses.
    """

    #: Name in :data:`vbi.coupling.METHODS` and in the results.
    name: ClassVar[str] = ""
    #: The options the method takes.
    options: ClassVar[tuple[Option, ...]] = ()
    #: Whether :meth:`march` writes through :attr:`window` (its memory bounded by the chunk
    #: size when the run has a sink) rather than filling whole-history arrays.
    streams: ClassVar[bool] = False

    def __init__(self, system: CoupledSystem, progress: Progress | None = None, **options):
        self.system = system
        self.progress = progress
        self.opts: dict[str, Any] = self.check_options(options)
        self.work = Work()
        self._tracked: list = []
        self.warnings: list[str] = []
        self.stats: dict[str, Any] = {}
        self.step_iterations: np.ndarray | None = None
        self.sweeps: int | None = None
        self.n_steps = system.n_steps
        self.every = max(1, self.n_steps // 100)
        #: steps per chunk handed to the sink (a streaming method may march smaller chunks)
        self.chunk = CHUNK
        self.window: Window | None = None

    # ------------------------------------------------------------------ options

    @classmethod
    def option_names(cls) -> tuple[str, ...]:
        """Names of the options the method takes."""
        return tuple(o.name for o in cls.options)

    @classmethod
    def check_options(cls, options: Mapping[str, Any]) -> dict[str, Any]:
        """The full option set: ``options`` checked, defaults for the others."""
        known = {o.name: o for o in cls.options}
        for key in options:
            if key not in known:
                takes = f"it takes: {', '.join(known)}" if known else "it takes no options"
                raise MethodOptionError(
                    f"coupling method {cls.name!r} does not take the option {key!r}; {takes}"
                )
        out = {}
        for name, option in known.items():
            value = options.get(name, option.default)
            if option.check is not None:
                problem = option.check(value)
                if problem:
                    raise MethodOptionError(
                        f"coupling method {cls.name!r}: option {name!r} = {value!r}: {problem}"
                    )
            out[name] = value
        return out

    # ------------------------------------------------------------------ work

    def track(self, solver):
        """Count ``solver``'s factorisations and solves as this method's; returns it."""
        self._tracked.append(solver)
        return solver

    @property
    def factorizations(self) -> int:
        return self.work.factorizations + sum(s.factorizations for s in self._tracked)

    @property
    def solves(self) -> int:
        return self.work.solves + sum(s.solves for s in self._tracked)

    @property
    def iterations(self) -> int:
        return self.work.iterations

    # ------------------------------------------------------------------ lifecycle

    def check_applicable(self) -> None:
        """Raise :class:`~vbi.coupling.errors.MethodNotApplicable` if the system cannot be run."""

    def step_done(self, k: int) -> None:
        """Report step ``k`` to the progress callback (about a hundred times a run)."""
        if self.progress is not None and k % self.every == 0:
            self.progress(k, self.n_steps)

    def march(self) -> None:
        """March every step: through :attr:`window` (a streaming method), else fill
        ``self.state[1:]`` and ``self.contact_force[1:]`` (the method's own work)."""
        raise NotImplementedError

    def run(self, sink: ChunkSink | None = None, chunk: int = CHUNK) -> March:
        """Initial state, histories, the march, the final progress call and the result.

        Parameters
        ----------
        sink : callable, optional
            ``sink(lo, states (m, 3, n), forces (m, n_wheels))`` receives the histories chunk
            by chunk, in order, step 0 first; the :class:`March` then holds no histories
            (``state`` and ``contact_force`` None). Without it they are kept whole.
        chunk : int
            Steps per chunk handed to the sink.
        """
        self.check_applicable()
        sy = self.system
        t = sy.contact.t
        q0, qd0, qdd0, lam0 = initial_state(sy, self.opts.get("contact") == "unilateral")
        self.start = np.stack([q0, qd0, qdd0])
        self.lam0 = lam0
        self.chunk = max(1, int(chunk))
        scale = force_scale(lam0)
        if self.streams:
            self.window = Window(t, self.start, lam0, scale, sink, self.chunk)
            with np.errstate(over="ignore", invalid="ignore"):  # a divergence is reported
                self.march()
            check_finished(self.window, self.name)
            state, force = self.window.state, self.window.force
        else:
            self.state, self.contact_force = new_history(
                len(t), sy.n, sy.n_wheels, q0, qd0, qdd0, lam0
            )
            with np.errstate(over="ignore", invalid="ignore"):  # a divergence is reported below
                self.march()
            state, force = self.state, self.contact_force
            if sink is None:
                check_march(t, state, force, scale)
            else:
                window = Window(t, state[0], force[0], scale, sink, self.chunk)
                window.put(1, state[1:], force[1:])
                state = force = None
        if self.progress is not None:
            self.progress(self.n_steps, self.n_steps)
        return March(
            self.name,
            t,
            state,
            force,
            factorizations=self.factorizations,
            iterations=self.step_iterations,
            stats=dict(self.stats),
            solves=self.solves,
            warnings=tuple(self.warnings),
            sweeps=self.sweeps,
        )
