# SPDX-License-Identifier: Apache-2.0
"""docs/RESULTS.md, generated (``coloco study report``) from what the studies' and sweeps' output
folders hold, in the order of a small registry file (deploy/studies/report.yaml).

Per section the registry gives an ``id``, a ``title``, the ``command`` that produces it, its output
folder ``out`` and the paper's ``claim``. A folder with ``study.json`` is a study (``coloco study``),
one with ``sweep.json`` a sweep (``coloco sweep``); from its ``results.md`` the report takes the
parts under the headings ``include`` names (default: a bisect study's Summary, Figures and Trials; a
reduced study's Summary and Figures; a sweep's per-grid-point table and Figures). Tables longer
than :data:`FOLD_LINES` lines are folded into ``<details>``; links are rewritten relative to the
Markdown file. Hand-written commentary ``<notes>/<id>.md`` follows its section verbatim
(``<notes>/intro.md`` follows the header). A section whose folder has no results says so in one
line naming its command. The header lists this machine and, per section, the command, the commit
of its runs, its wall time, run count, date and machine.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from coloco.deploy.config.schema import build, load_yaml, require
from coloco.deploy.sweeps.study_report import machine, machine_text
from coloco.deploy.sweeps.sweep_report import markdown_table

#: Included tables longer than this many lines are folded into <details>.
FOLD_LINES = 30
#: The parts of results.md a section includes by default, per kind of output folder.
DEFAULT_INCLUDE = {
    "bisect": ("Summary", "Figures", "Trials"),
    "reduced": ("Summary", "Figures"),
    "sweep": ("Per grid point (over seeds)", "Pooled", "Figures"),
}
_LINK = re.compile(r"(\]\()([^)\s]+)(\))")


@dataclass(frozen=True)
class Section:
    """One section of the report: where its results are and what the paper claims."""

    id: str
    title: str
    command: str
    out: str
    claim: str = ""
    include: tuple[str, ...] = ()

    def validate(self, file: str, path: str) -> None:
        require(re.fullmatch(r"[a-z0-9][a-z0-9_-]*", self.id) is not None, file, f"{path}.id",
                f"must be lower-case letters, digits, - and _ (a notes file name), got {self.id!r}")  # fmt: skip


@dataclass(frozen=True)
class Registry:
    """The report's sections in order; ``root`` (relative to the registry file) anchors every path."""

    sections: tuple[Section, ...]
    title: str = "Results"
    root: str = "."
    notes: str = "docs/results-notes"

    def validate(self, file: str, path: str) -> None:
        ids = [s.id for s in self.sections]
        dup = next((i for i in ids if ids.count(i) > 1), None)
        require(dup is None, file, "sections", f"id {dup!r} appears twice")


def load_registry(path: str | Path) -> Registry:
    """Read and validate the registry; a problem is a ConfigError naming the file and the field."""
    return build(Registry, load_yaml(path), str(path))


def folder_kind(folder: Path) -> tuple[str, dict[str, Any]] | None:
    """``(kind, info)`` of an output folder (study.json or sweep.json with results.md), or None."""
    if not (folder / "results.md").is_file():
        return None
    for name in ("study.json", "sweep.json"):
        try:
            info = json.loads((folder / name).read_text())
        except (OSError, ValueError):
            continue
        if isinstance(info, dict):
            return (str(info.get("kind", "study")) if name == "study.json" else "sweep"), info
    return None


def parts(markdown: str) -> dict[str, list[str]]:
    """The ``## Heading`` parts of a Markdown file: heading → its lines (without the heading)."""
    out: dict[str, list[str]] = {}
    current: list[str] | None = None
    for line in markdown.splitlines():
        if line.startswith("## "):
            current = out.setdefault(line[3:].strip(), [])
        elif line.startswith("# "):
            current = None
        elif current is not None:
            current.append(line)
    return out


def relink(lines: list[str], folder: Path, doc_dir: Path) -> list[str]:
    """Relative link targets in ``lines`` (relative to ``folder``) made relative to ``doc_dir``."""

    def fix(m: re.Match[str]) -> str:
        target = m.group(2)
        if re.match(r"[a-z]+:|#|/", target):
            return m.group(0)
        return m.group(1) + Path(os.path.relpath(folder / target, doc_dir)).as_posix() + m.group(3)

    return [_LINK.sub(fix, line) for line in lines]


def _fold(title: str, lines: list[str]) -> list[str]:
    body = [ln for ln in lines if ln.strip()]
    if sum(ln.startswith("|") for ln in body) <= FOLD_LINES:
        return _trim(lines)
    return [f"<details><summary>{title} ({sum(ln.startswith('|') for ln in body) - 2} rows)</summary>", "",
            *_trim(lines), "", "</details>"]  # fmt: skip


def _trim(lines: list[str]) -> list[str]:
    start, end = 0, len(lines)
    while start < end and not lines[start].strip():
        start += 1
    while end > start and not lines[end - 1].strip():
        end -= 1
    return lines[start:end]


def _overview(info: dict[str, Any] | None, kind: str | None) -> dict[str, str]:
    """The header row of a section: commit, wall time, runs, date, machine."""
    if info is None:
        return {"commit": "", "wall": "", "runs": "not run", "date": "", "machine": "", "wall_s": ""}
    commits = info.get("commits") or [info.get("commit", "unknown")]
    runs = (f"{info.get('rows', '')} rows, {info.get('finished_runs', info.get('executed', ''))} runs"
            if kind == "sweep" else f"{info.get('trials', '')} trials")  # a resumed sweep executes none
    # studies: the invocations that built the folder; sweeps: their runs' worker time over --jobs
    wall = float(info.get("wall_s_total", info.get("rerun_s", info.get("wall_s", 0.0))))
    return {"commit": ", ".join(f"`{str(c)[:12]}`" for c in commits), "wall": f"{wall:.0f} s", "runs": runs,
            "date": str(info.get("date", "")), "machine": machine_text(info.get("machine")),
            "wall_s": f"{wall}"}  # fmt: skip


def section_text(section: Section, root: Path, doc_dir: Path, notes: Path) -> tuple[list[str], dict[str, str]]:
    """The section's Markdown lines and its header-table row."""
    folder = root / section.out
    found = folder_kind(folder)
    text = [f"## {section.title}", ""]
    if section.claim:
        text += [f"**Paper:** {section.claim.strip()}", ""]
    text += [f"Produced by `{section.command}` → `{section.out}/`.", ""]
    if found is None:
        text += [f"*Not run yet: `{section.out}/` holds no results; `{section.command}` writes them.*", ""]
    else:
        kind = found[0]
        md = parts((folder / "results.md").read_text())
        for heading in section.include or DEFAULT_INCLUDE.get(kind, ("Summary", "Figures")):
            if heading in md:
                text += [*_fold(heading, relink(md[heading], folder, doc_dir)), ""]
    note = notes / f"{section.id}.md"
    if note.is_file():
        text += [note.read_text().rstrip(), ""]
    overview = _overview(None, None) if found is None else _overview(found[1], found[0])
    return text, {"section": section.title, "command": f"`{section.command}`", **overview}


def rerun_text(rows: list[dict[str, str]]) -> str:
    """One line: the wall time a rerun of every section takes, from the sections' recorded wall times."""
    walls = [float(r["wall_s"]) for r in rows if r.get("wall_s")]
    missing = [r["section"] for r in rows if not r.get("wall_s")]
    text = (f"A full rerun of the {len(walls)} sections that ran takes about {sum(walls) / 60:.0f} min of wall time "
            "on the machine of each section (the commands one after another, each with the `--jobs` it names; "
            "a study's time is that of the invocations that built it, a sweep's the worker time of its runs over "
            "its `--jobs`).")
    return text + (f" Not run yet: {'; '.join(missing)}." if missing else "")


def results_doc(registry_path: Path, doc: Path) -> str:
    """The text of the report (:func:`write_results_doc` writes it)."""
    registry = load_registry(registry_path)
    root = (registry_path.resolve().parent / registry.root).resolve()
    doc_dir = doc.resolve().parent
    notes = root / registry.notes
    bodies, rows = [], []
    for section in registry.sections:
        body, row = section_text(section, root, doc_dir, notes)
        bodies += body
        rows.append(row)
    registry_rel = Path(os.path.relpath(registry_path.resolve(), root)).as_posix()
    notes_rel = Path(os.path.relpath(notes, root)).as_posix()
    text = [
        f"# {registry.title}", "",
        f"<!-- Generated by `coloco study report` from {registry_rel}: edit {notes_rel}/ or the studies, "
        "not this file. -->", "",
        "Every section below is written by the command it names, from that command's output folder "
        f"(`coloco study report` regenerates this file). Report generated on: {machine_text(machine())}.", "",
        *markdown_table(["section", "command", "commit of the runs", "wall", "runs", "date", "machine"],
                        ([r[k] for k in ("section", "command", "commit", "wall", "runs", "date", "machine")]
                         for r in rows)),
        "",
        rerun_text(rows),
        "",
    ]  # fmt: skip
    intro = notes / "intro.md"
    if intro.is_file():
        text += [intro.read_text().rstrip(), ""]
    return "\n".join(text + bodies).rstrip() + "\n"


def write_results_doc(registry_path: Path, doc: Path) -> Path:
    """Write the report to ``doc``; returns it."""
    text = results_doc(registry_path, doc)
    doc.parent.mkdir(parents=True, exist_ok=True)
    doc.write_text(text)
    return doc
