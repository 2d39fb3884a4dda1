"""The output layer: everything that writes a result folder (CSV, JSON, figures; reports).

The top library layer, below the command line only: it takes result objects (which know
nothing of files or figures), draws them with :mod:`bumpsim.plotting` and writes through the
atomic primitives of :mod:`bumpsim.io.files`. Nothing below imports it.
"""
from .figures import save_figure, save_figures
from .crossing import (crossing_tables, crossing_windows, deficit_summary, simulate_to,
                       write_crossing)
from .study import write_study_figures
from .paper import write_paper_figures
from .design import write_design

__all__ = ["save_figure", "save_figures", "crossing_tables", "crossing_windows",
           "deficit_summary", "write_crossing", "write_study_figures", "write_paper_figures",
           "write_design"]

