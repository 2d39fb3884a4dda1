"""Preloaded by the forkserver of a study's process pool: importing it loads the compiled
kernels in the server (:func:`._preload.warm`), so that every worker forked from it has them."""
from ._preload import warm

warm()
