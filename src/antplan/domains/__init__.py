"""The domain registry: the one place that knows which domains exist.

``get_domain(name)`` imports a domain's package on first use and returns its
:class:`~antplan.core.domain.Domain`. Nothing outside ``antplan.domains`` imports a particular
domain: stages ask this registry, by name or by an env's ``domain`` attribute.
"""

from __future__ import annotations

import importlib
from functools import cache

from antplan.core.domain import Domain, Env
from antplan.core.errors import AntplanError

DEFAULT_DOMAIN = "blockworld"

#: name -> module whose ``DOMAIN`` attribute is the domain object
DOMAINS: dict[str, str] = {
    "blockworld": "antplan.domains.blockworld.domain",
    "restaurant": "antplan.domains.restaurant.domain",
}


def domain_names() -> tuple[str, ...]:
    """The registered domains, in registration order."""
    return tuple(DOMAINS)


@cache
def get_domain(name: str = DEFAULT_DOMAIN) -> Domain:
    """The registered domain called ``name``; an unknown name is a one-line error."""
    if name not in DOMAINS:
        raise AntplanError(f"unknown domain '{name}' (known: {', '.join(DOMAINS)})")
    return importlib.import_module(DOMAINS[name]).DOMAIN


def domain_of(env: Env) -> Domain:
    """The domain an environment belongs to."""
    return get_domain(env.domain)


def env_from_json(data: object) -> Env:
    """An env of any registered domain, recognised by its ``schema`` (``antplan.<name>.env``)."""
    schema = data.get("schema") if isinstance(data, dict) else None
    for name in DOMAINS:
        if schema == f"antplan.{name}.env":
            return get_domain(name).env_from_json(data)
    known = ", ".join(f"antplan.{n}.env" for n in DOMAINS)
    if isinstance(data, dict) and "schema" in data:
        raise AntplanError(f"field 'schema': expected one of {known}, got {schema!r}")
    return get_domain(DEFAULT_DOMAIN).env_from_json(data)
