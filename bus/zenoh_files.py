# SPDX-License-Identifier: Apache-2.0
"""Zenoh settings from files, for runs that span hosts (docs/RELIABILITY.md, deploy/multihost/).

Two files, each in Zenoh's own configuration layout (the keys of Zenoh's ``DEFAULT_CONFIG.json5``),
written as YAML or JSON: one for the hub (the launcher's router session), one for the role
sessions. :func:`endpoints_from_files` turns them into :class:`~coloco.bus.zenoh_config.ZenohEndpoints`:

- hub file: ``listen/endpoints`` → where the hub listens, ``connect/endpoints`` → other routers it
  connects to; every other key is set last on the hub (TLS certificates, ``access_control``, …);
- roles file: ``connect/endpoints`` → where role sessions connect (the hub's address as the role
  hosts see it); every other key is set last on the role sessions (e.g. the CA they trust).

Everything else stays coloco's closed default (bus/zenoh_config.py). A file may not change
``mode`` or turn multicast or gossip scouting back on, and role sessions listen on nothing. Every
key and value is checked against the installed Zenoh, and every certificate, key or dictionary
file named must exist, before anything starts: a bad file raises :class:`~coloco.errors.ConfigError`
naming the file and the key.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml
import zenoh

from coloco.bus.zenoh_config import ZenohEndpoints
from coloco.errors import ConfigError

#: Keys coloco decides: the star topology and closed discovery.
_FIXED = {
    "mode": "coloco sets the mode (router for the hub, client for roles)",
    "scouting/multicast/enabled": "multicast scouting stays off: name every endpoint instead",
    "scouting/gossip/enabled": "gossip scouting stays off: name every endpoint instead",
}
#: Key suffixes whose string value is a file Zenoh opens when the session starts.
_FILE_SUFFIXES = ("_certificate", "_private_key", "_file")


def _zenoh_version() -> str:
    try:
        return importlib.metadata.version("eclipse-zenoh")
    except importlib.metadata.PackageNotFoundError:
        return "(unknown version)"


def _flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}}`` → ``{"a/b": 1}``; lists and scalars are leaves."""
    out: dict[str, Any] = {}
    for key, value in tree.items():
        path = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            out.update(_flatten(value, path + "/"))
        else:
            out[path] = value
    return out


def read_zenoh_file(path: str | Path, check_files: bool = True) -> dict[str, Any]:
    """The settings of one file as ``{key path: value}``, each checked against the installed Zenoh.

    ``check_files``: also require every certificate, private-key or dictionary file it names to
    exist (relative paths are taken from the file's folder).
    """
    path = Path(path)
    try:
        tree = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise ConfigError(str(path), "", f"cannot read: {exc.strerror or exc}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(str(path), "", f"not YAML or JSON: {str(exc).splitlines()[0]}") from None
    if not isinstance(tree, Mapping):
        raise ConfigError(str(path), "", "expected a mapping of Zenoh configuration keys")
    settings = _flatten(tree)
    scratch = zenoh.Config()
    for key, value in settings.items():
        if key in _FIXED and not (key.startswith("scouting/") and value is False):
            raise ConfigError(str(path), key, _FIXED[key])
        try:
            scratch.insert_json5(key, json.dumps(value))
        except (zenoh.ZError, TypeError, ValueError) as exc:
            reason = str(exc).split(" at /", 1)[0]
            raise ConfigError(str(path), key, f"rejected by Zenoh {_zenoh_version()}: {reason}") from None
        if check_files and isinstance(value, str) and key.endswith(_FILE_SUFFIXES):
            target = Path(value) if Path(value).is_absolute() else path.parent / value
            if not target.is_file():
                raise ConfigError(str(path), key, f"no such file: {target}")
            settings[key] = str(target)
    return settings


def _endpoints(path: Path, settings: dict[str, Any], key: str) -> tuple[str, ...]:
    value = settings.pop(key, [])
    if not all(isinstance(e, str) for e in value):
        raise ConfigError(str(path), key, "expected a list of endpoint strings, e.g. tcp/10.0.0.5:7447")
    return tuple(value)


def endpoints_from_files(hub: str | Path | None = None, roles: str | Path | None = None,
                         base: ZenohEndpoints | None = None, check_files: bool = True) -> ZenohEndpoints:  # fmt: skip
    """``base`` (default: the closed loopback defaults) with the hub's and the roles' files applied."""
    out = base or ZenohEndpoints()
    if hub is not None:
        hub = Path(hub)
        settings = read_zenoh_file(hub, check_files)
        listen = _endpoints(hub, settings, "listen/endpoints") or out.hub_listen
        connect = _endpoints(hub, settings, "connect/endpoints") or out.hub_connect
        out = dataclasses.replace(out, hub_listen=listen, hub_connect=connect,
                                  hub_overrides={**out.hub_overrides, **settings})  # fmt: skip
    if roles is not None:
        roles = Path(roles)
        settings = read_zenoh_file(roles, check_files)
        if settings.get("listen/endpoints", []):
            raise ConfigError(str(roles), "listen/endpoints", "role sessions listen on nothing (they are clients)")
        settings.pop("listen/endpoints", None)
        connect = _endpoints(roles, settings, "connect/endpoints") or out.client_connect
        out = dataclasses.replace(out, client_connect=connect, client_overrides={**out.client_overrides, **settings})
    return out
