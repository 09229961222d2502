r"""How a long loop offers its complete state at its boundaries, for checkpoints and exact resume.

A resumable loop (a Lyapunov run, a Green-Kubo sampling run, a crack loading run) takes an
``at_boundary`` hook (:data:`Boundary`) and calls ``at_boundary(capture, step)`` after each of
its steps, segments or samples: ``capture()`` returns the loop's complete state (a nested dict
of arrays and numbers, as :class:`hybrid.core.checkpoint.Checkpoint` stores it) and is called
only when the state is wanted, so that a loop whose state is large (a growing series) pays for
the copy only when a checkpoint is written.  The loop takes the same state back as ``resume``
and continues from it, in fresh objects built with the same arguments, to the same numbers bit
for bit.  A loop of loops nests the hooks: its own hook wraps the inner state into its own
(the cases of ``hybrid lyapunov``, the seeds of ``hybrid demo crack``).

:func:`saver` is the hook that writes a :class:`~hybrid.core.checkpoint.Checkpoint` when it
is due (its interval elapsed, or a stop signal arrived inside its guard: then the save raises
:class:`~hybrid.core.checkpoint.RunInterrupted` and the loop ends there)::

    ckpt = Checkpoint(path, "kind", params)
    with ckpt.guard():
        result = run(..., resume=ckpt.load(), at_boundary=saver(ckpt))
"""

from __future__ import annotations

from typing import Callable

#: ``at_boundary(capture, step)``: ``capture()`` is the loop's complete state, ``step`` its
#: progress (steps or samples done, for the checkpoint's record).
Boundary = Callable[[Callable[[], dict], int], None]


def saver(checkpoint, wrap: Callable[[dict], dict] | None = None) -> Boundary:
    """The :data:`Boundary` that saves ``wrap(state)`` (default: the state) into ``checkpoint`` when due."""

    def at_boundary(capture, step: int) -> None:
        if checkpoint.due():
            state = capture()
            checkpoint.save(state if wrap is None else wrap(state), step)

    return at_boundary
