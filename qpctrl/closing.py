"""A context manager for the objects that must be closed on every exit path."""

from __future__ import annotations

from types import TracebackType
from typing import TypeVar

_Self = TypeVar("_Self", bound="ClosesOnExit")


class ClosesOnExit:
    """``with obj:`` calls ``obj.close()`` on exit, exception or Ctrl-C included.

    Robots stop the arm in ``close()``; the cycle log flushes its last row.
    """

    def close(self) -> None:
        """Release the resource; subclasses make it safe to call twice."""

    def __enter__(self: _Self) -> _Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
