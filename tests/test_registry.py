"""Every pluggable kind registers the same way: register_x(name, obj=None)."""

from __future__ import annotations

import inspect

import pytest

from socialzoo.envs.crowd_control import CROWD_CONTROLLERS, register_crowd_controller
from socialzoo.networks.registry import NETWORKS, register_network
from socialzoo.policies.base import POLICIES, register_policy
from socialzoo.scenarios.base import SCENARIOS, register_scenario
from socialzoo.sim.models import MODELS, register_model
from socialzoo.utils.registry import Registry

REGISTRIES = [(MODELS, register_model), (SCENARIOS, register_scenario),
              (POLICIES, register_policy), (NETWORKS, register_network),
              (CROWD_CONTROLLERS, register_crowd_controller)]


@pytest.mark.parametrize(("registry", "register"), REGISTRIES)
def test_one_signature_and_one_class_for_every_kind(registry, register):
    assert isinstance(registry, Registry) and registry
    assert list(inspect.signature(register).parameters)[0] in ("name", "kind")
    assert len(inspect.signature(register).parameters) == 2
    some_name = sorted(registry)[0]
    holder = registry[some_name]
    assert register(some_name, holder) is holder          # the same object again: fine
    with pytest.raises(ValueError, match="already registered"):
        register(some_name, type("Other", (holder,), {}) if isinstance(holder, type)
                 else (lambda config: None))


def test_decorator_and_call_forms_name_the_class_and_check_the_base():
    class Base:
        pass

    things = Registry("thing", Base)

    @things.register("a")
    class A(Base):
        pass

    class B(Base):
        pass

    assert things.register("b", B) is B and A.name == "a" and B.name == "b"
    assert sorted(things) == ["a", "b"]
    with pytest.raises(ValueError, match="is not a Base subclass"):
        things.register("c", int)
    with pytest.raises(ValueError, match="non-empty string"):
        things.register("", B)
    with pytest.raises(ValueError, match=r"thing 'a' is already registered \(A\)"):
        things.register("a", B)
    plain = Registry("factory", sets_name=False)
    plain.register("f", len)
    assert plain["f"] is len
