"""Self-contained HTML reports of results folders (``report.html``), with Bokeh figures.

A report is built from what a command wrote, never from objects in memory, so a folder written
yesterday, or on another machine, gives the same report. The kind of a folder is recognised by
its files (registry :data:`REPORT_KINDS`, tried in order):

``paper``
    ``bumpsim paper``: ``study.json`` (written last) with ``claims.json`` and ``results.csv``.
``study``
    ``bumpsim study``: ``summary.json`` with ``aggregate.csv`` and ``rows.csv``.
``fleet``
    ``bumpsim study`` of a fleet study: ``summary.json`` with ``traffic.csv``, ``bands.csv``
    and ``rows.csv``.
``design``
    ``bumpsim design``: ``summary.json`` with ``design.csv`` and ``ranking.csv``.
``crossing``
    ``bumpsim simulate``: ``summary.json`` with ``timeseries.csv``.

Several folders make one report: crossings overlay (the forces of every run on one axis per
axle, D(%) side by side), studies and designs share their figures (one curve per run), paper
folders follow one another.

The page holds BokehJS inline and all the data of its figures: it opens offline, from a file,
in any current browser, and fetches nothing.
"""
from __future__ import annotations

from pathlib import Path

from ..errors import InputError

__all__ = ["write_report", "report_html", "report_kind", "REPORT_KINDS", "ReportKind"]


from typing import Callable, NamedTuple

from .crossing import crossing_sections, is_crossing
from .design import design_sections, is_design
from .fleet import fleet_sections, is_fleet
from .paper import is_paper, paper_sections
from .study import is_study, study_sections


class ReportKind(NamedTuple):
    """How to recognise a kind of results folder and what its report shows."""
    detect: Callable        # detect(folder: Path) -> bool
    sections: Callable      # sections(page, folders: list[Path]) -> None
    title: str


#: Report kinds by name, tried in this order (a paper folder also holds crossing folders).
REPORT_KINDS = {"paper": ReportKind(is_paper, paper_sections, "Paper study"),
                "study": ReportKind(is_study, study_sections, "Study"),
                "fleet": ReportKind(is_fleet, fleet_sections, "Fleet study"),
                "design": ReportKind(is_design, design_sections, "Speed-bump design"),
                "crossing": ReportKind(is_crossing, crossing_sections, "Crossing")}


def report_kind(folder) -> str:
    """The kind of results folder ``folder`` is (a key of :data:`REPORT_KINDS`).

    Raises
    ------
    InputError
        Not a folder, or not a complete results folder of any kind.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"{folder}: no such results folder")
    for name, (detect, _, _) in REPORT_KINDS.items():
        if detect(folder):
            return name
    raise InputError(f"{folder}: not a complete bumpsim results folder (expected the files of "
                     "simulate, study, paper or design, with summary.json or study.json "
                     "written last)")


def report_html(folders, *, title=None, base=None) -> str:
    """The HTML text of the report of ``folders`` (one or several results folders).

    Parameters
    ----------
    folders : str, Path or list of them
        Results folders, all checked before anything is built.
    title : str, optional
        Page title (default from the kinds and runs).
    base : Path, optional
        Folder the page will be written into, for the relative links to the results files.
    """
    from ._page import Page
    folders = [Path(f) for f in ([folders] if isinstance(folders, (str, Path)) else folders)]
    if not folders:
        raise InputError("no results folder given")
    kinds = [report_kind(f) for f in folders]
    order = [k for k in REPORT_KINDS if k in kinds]
    if title is None:
        title = " + ".join(REPORT_KINDS[k][2] for k in order) + " report"
        if len(folders) == 1:
            title += f": {folders[0].resolve().name}"
        else:
            title += f": {len(folders)} runs"
    page = Page(title, subtitle=", ".join(str(f) for f in folders))
    page.base = Path(base) if base is not None else None
    for kind in order:
        group = [f for f, k in zip(folders, kinds) if k == kind]
        if len(order) > 1:
            page.raw(f"<h2>{REPORT_KINDS[kind][2]}</h2>")
        REPORT_KINDS[kind][1](page, group)
    return page.render(source=", ".join(str(f) for f in folders))


def write_report(folders, out=None, *, title=None) -> Path:
    """Write the report of ``folders`` into one self-contained HTML file.

    Parameters
    ----------
    folders : str, Path or list of them
        Results folders written by ``simulate``, ``study``, ``paper`` or ``design``.
    out : str or Path, optional
        The HTML file; default ``report.html`` inside the folder when there is one folder
        (required for several).

    Returns
    -------
    Path
        The file written (atomically: under a temporary name, then renamed).
    """
    from ._page import write_text_atomic
    many = not isinstance(folders, (str, Path))
    folders = [Path(f) for f in (folders if many else [folders])]
    for f in folders:                   # every folder known good before anything is built
        report_kind(f)
    if out is None:
        if len(folders) != 1:
            raise InputError("a report of several folders needs --out FILE.html")
        out = folders[0] / "report.html"
    out = Path(out)
    if out.is_dir():
        raise InputError(f"--out {out} is a folder; give a file name such as {out}/report.html")
    if not out.parent.is_dir():
        raise InputError(f"--out {out}: folder {out.parent} does not exist")
    text = report_html(folders, title=title, base=out.parent)
    return write_text_atomic(out, text)
