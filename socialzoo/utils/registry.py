"""Name registries: the one way every kind of pluggable thing is registered.

Motion models, scenarios, robot policies, network kinds and crowd controllers each have a
:class:`Registry` (a ``dict`` of name -> class or factory) and a ``register_*`` function
with the same signature, ``register_x(name, obj=None)``: a decorator when ``obj`` is left
out, a plain call otherwise.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")


class Registry(dict[str, Any]):
    """Registered objects of one ``kind`` (e.g. "motion model") by name.

    Args:
        kind: what is registered, for error messages.
        base: registered objects must be subclasses of this class (None: anything).
        sets_name: give each registered class its name as the attribute ``name``.
    """

    def __init__(self, kind: str, base: type | None = None, sets_name: bool = True) -> None:
        super().__init__()
        self.kind = kind
        self.base = base
        self.sets_name = sets_name

    def register(self, name: str, obj: T | None = None) -> Any:
        """Register ``obj`` under ``name`` (the decorator form when ``obj`` is None).

        Raises:
            ValueError: an empty or non-string name, an object that is not a subclass of
                ``base``, or a name already taken by another object.
        """
        if not isinstance(name, str) or not name:
            raise ValueError(f"{self.kind} name must be a non-empty string, got {name!r}")

        def add(item: T) -> T:
            if self.base is not None and not (isinstance(item, type)
                                              and issubclass(item, self.base)):
                raise ValueError(f"{item!r} is not a {self.base.__name__} subclass")
            existing = self.get(name)
            if existing is not None and existing is not item:
                raise ValueError(f"{self.kind} {name!r} is already registered "
                                 f"({getattr(existing, '__name__', existing)!s})")
            if self.sets_name:
                item.name = name  # type: ignore[attr-defined]
            self[name] = item
            return item

        return add if obj is None else add(obj)

    def decorator(self) -> Callable[..., Any]:
        """``register_x(name, obj=None)``: :meth:`register` as a module-level function."""

        def register(name: str, obj: Any = None) -> Any:
            return self.register(name, obj)

        register.__doc__ = (f"Register a {self.kind} under ``name``: "
                            f"``@register(name)`` or ``register(name, obj)``.")
        return register
