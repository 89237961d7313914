"""The policy registry: a name -> (config class, model class).

A new policy is one config file, one model file and one line in :data:`POLICIES` naming its model class, whose
module is imported when its name is asked for.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypeVar

from human2locoman.config import from_dict
from human2locoman.embodiments import Embodiment
from human2locoman.errors import ConfigError
from human2locoman.policy.base import Policy, PolicyConfig
from human2locoman.registry import Registry

POLICIES: Registry[str, type[Policy]] = Registry(
    "policy",
    {
        "mxt": "human2locoman.policy.mxt.model:MXTPolicy",
        "mxt_agg": "human2locoman.policy.mxt_agg.model:MXTAggPolicy",
        "hpt": "human2locoman.policy.hpt.model:HPTPolicy",
        "hit": "human2locoman.policy.hit.model:HITPolicy",
    },
)
"""Policy name -> model class (a :class:`Policy` subclass; its ``config_class`` is the config), the built-ins by
``"module:class"``."""
PolicyType = TypeVar("PolicyType", bound=type[Policy])


def register_policy(name: str) -> Callable[[PolicyType], PolicyType]:
    """Class decorator for a policy outside :data:`POLICIES`: ``@register_policy("mine")`` on a Policy subclass."""

    def decorate(model_class: PolicyType) -> PolicyType:
        POLICIES.add(name, model_class)
        return model_class

    return decorate


def available_policies() -> list[str]:
    """Names of all known policies."""
    return POLICIES.names()


def policy_classes(name: str) -> tuple[type[PolicyConfig], type[Policy]]:
    """``(config class, model class)`` of a policy name."""
    model_class = POLICIES[name]
    return model_class.config_class, model_class


def make_config(
    name: str, config: Mapping[str, Any] | PolicyConfig | None = None, where: str = "policy"
) -> PolicyConfig:
    """The policy's config from a mapping (validated; ``where``: its key, for messages) or an instance of its
    config class."""
    config_class, _ = policy_classes(name)
    if config is None:
        return config_class()
    if isinstance(config, PolicyConfig):
        if not isinstance(config, config_class):
            raise ConfigError(f"policy '{name}' expects a {config_class.__name__}, got {type(config).__name__}")
        return config
    return from_dict(config_class, config, where)


def build_policy(
    name: str,
    config: Mapping[str, Any] | PolicyConfig | None = None,
    *,
    embodiments: Sequence[Embodiment],
    image_sizes: Mapping[str, tuple[int, int]],
    chunk_size: int,
) -> Policy:
    """Build a fresh policy for the given embodiments, training image sizes ``{view: (H, W)}`` and chunk h."""
    _, model_class = policy_classes(name)
    return model_class(
        make_config(name, config), embodiments=embodiments, image_sizes=image_sizes, chunk_size=chunk_size
    )
