# SPDX-License-Identifier: Apache-2.0
"""Run replays with a chosen PIQP build: another floating-point path on the same CPU.

The piqp wheel ships three builds of the solver (generic, AVX2, AVX-512) and imports the widest
one the CPU supports; a log recorded on a machine with another instruction set took another path.
``python tests/piqp_builds.py BUILD LOG COMPONENT…`` replays each component with ``BUILD`` loaded
instead and prints one JSON object: component → {ok, verdict, mismatch, compared, largest}, ``largest``
holding every compared field's largest deviation (``"<type>.<field>": value``; how the replay bounds of
docs/LOGS.md were measured).
"""

from __future__ import annotations

import importlib.util
import json
import sys
import types
from pathlib import Path

MODULES = {"generic": "piqp_python", "avx2": "piqp_python_avx2", "avx512": "piqp_python_avx512"}


def available_builds() -> list[str]:
    """The builds this CPU can run (generic always)."""
    from piqp import instruction_set

    wide = (("avx2", instruction_set.avx2), ("avx512", instruction_set.avx512f))
    return ["generic"] + [build for build, supported in wide if supported]


def default_build() -> str:
    """The build ``import piqp`` loads on this CPU."""
    import piqp

    return next(b for b, m in MODULES.items() if piqp.SparseSolver.__module__ == f"piqp.{m}")


def force_build(build: str) -> None:
    """Make ``import piqp`` return ``build`` (call before anything imports piqp)."""
    spec = importlib.util.find_spec("piqp")
    assert spec is not None and spec.origin is not None
    folder = Path(spec.origin).parent
    name = MODULES[build]
    path = next(folder.glob(f"{name}.cpython*"))
    ext_spec = importlib.util.spec_from_file_location(f"piqp.{name}", path)
    assert ext_spec is not None and ext_spec.loader is not None
    ext = importlib.util.module_from_spec(ext_spec)
    ext_spec.loader.exec_module(ext)
    package = types.ModuleType("piqp")
    package.__path__ = [str(folder)]
    package.__dict__.update({k: v for k, v in vars(ext).items() if not k.startswith("__")})
    sys.modules["piqp"] = package


def main(argv: list[str]) -> None:
    build, log, *components = argv
    force_build(build)
    import piqp

    assert piqp.SparseSolver.__module__ == f"piqp.{MODULES[build]}", piqp.SparseSolver.__module__
    from coloco.deploy.run.replay import replay

    out = {}
    for c in components:
        r = replay(log, c)
        largest = {f"{row.type}.{row.field}": row.max_abs for row in r.ledger.table()}
        out[c] = {"ok": r.ok, "verdict": r.verdict, "mismatch": r.mismatch, "compared": r.outputs_compared,
                  "largest": largest}  # fmt: skip
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1:])
