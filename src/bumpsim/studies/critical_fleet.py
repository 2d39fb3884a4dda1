"""Critical speed limit for a fleet: the highest posted limit at which the traffic's share of
crossings meeting a criterion (field 3 by default) stays under a target.

Speed model. The study's speed distributions describe the traffic under the posted limit
``posted_kmh`` at which they were observed. Under another limit ``L`` every class's speeds are
transformed (``model``):

* ``"shift"`` (default): ``V' = V + (L - posted)``: each class keeps its margin over the limit
  (``v85 = L + margin``, ``margin = v85(posted) - posted``) and its spread (``std`` fixed);
* ``"scale"``: ``V' = V L / posted``: speeds, margins and spread proportional to the limit.

Speeds a model would take below a class's ``min_kmh`` (default 5 km/h) are held there.

Monte Carlo error. At every limit the same crossings are run: the study's samples (class, speed
quantile, road) of all its batches up to ``monte_carlo.crossings``, only their speeds moved by the
model (common random numbers). So the estimated share ``p(L)`` has no sampling noise *between*
limits, and the decision at each limit uses the 95 % interval of :mod:`.traffic_aggregate`:
with ``decision = "upper"`` (default) a limit is acceptable when the interval's upper end is at
most the target (the share is below the target with 97.5 % one-sided confidence); with
``"estimate"`` when the estimate itself is. Search: the share is evaluated at ``min_limit_kmh``,
then upwards every ``scan_step_kmh``; the last acceptable and first unacceptable limits bracket the
answer and bisection narrows the bracket to ``tolerance_kmh``. The reported limit is the lower
end of the final bracket (acceptable). ``p(L)`` need not be monotonic; a dip narrower than the
scan step can be missed.
"""
from __future__ import annotations

from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field, replace

from ..errors import InputError
from .adaptive import TrafficChunk, batch_chunks, scenarios
from .critical import _check, _choice, scan_bisect
from .traffic import max_batches
from .traffic_aggregate import ALL_TRAFFIC, CRITERIA, StratumCounts, traffic_table

__all__ = ["fleet_speed_limit", "FleetSpeedLimit", "SPEED_MODELS", "DECISIONS"]


def _shift(posted, limit):
    return {"shift_kmh": limit - posted}


def _scale(posted, limit):
    return {"scale": limit / posted}


#: How the speed distributions follow the posted limit: name -> transform arguments.
SPEED_MODELS = {"shift": _shift, "scale": _scale}
#: Which value of the share is compared with the target.
DECISIONS = ("upper", "estimate")


@dataclass
class FleetSpeedLimit:
    """Result of :func:`fleet_speed_limit`.

    Attributes
    ----------
    limit_kmh : float or None
        Highest acceptable posted limit found [km/h]; None if none in the search range.
    bracket_kmh : (float or None, float or None)
        ``(lo, hi)`` [km/h]: acceptable at ``lo``, not at ``hi`` (``hi`` None: acceptable up to
        the maximum; ``lo`` None: not even at the minimum).
    evaluations : list of dict
        ``limit_kmh``, ``p``, ``p_low``, ``p_high`` [-], ``v85_kmh`` of each class, ``ok``.
    n_crossings : int
        Crossings simulated.
    """

    criterion: str
    target: float
    posted_kmh: float
    model: str
    decision: str
    limit_kmh: float | None
    bracket_kmh: tuple
    n_crossings: int
    crossings_per_limit: int
    evaluations: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"criterion": self.criterion, "target": self.target,
                "posted_kmh": self.posted_kmh, "model": self.model, "decision": self.decision,
                "limit_kmh": self.limit_kmh, "bracket_kmh": list(self.bracket_kmh),
                "n_crossings": self.n_crossings,
                "crossings_per_limit": self.crossings_per_limit,
                "evaluations": self.evaluations}


def fleet_speed_limit(study, *, target=0.01, criterion="field3", posted_kmh=None,
                      model="shift", decision="upper", min_limit_kmh=10.0,
                      max_limit_kmh=120.0, tolerance_kmh=1.0, scan_step_kmh=10.0, workers=1,
                      scheduler=None, on_start=None, on_evaluation=None) -> FleetSpeedLimit:
    """Highest posted speed limit at which the traffic's share meeting ``criterion`` stays at or
    under ``target`` (module docstring: speed model, Monte Carlo error, search).

    Parameters
    ----------
    study : Study
        A fleet study with one roughness level and one obstacle.
    target : float
        Largest acceptable share of crossings [-], 0 < target < 1 (default 0.01).
    criterion : {"field3", "liftoff"}
    posted_kmh : float, optional
        Limit under which the study's speeds hold [km/h] (default: the study's
        ``traffic.speed_limit_kmh``).
    model : {"shift", "scale"}
        How the speeds follow the limit (:data:`SPEED_MODELS`).
    decision : {"upper", "estimate"}
        Compare the upper end of the 95 % interval (default) or the estimate with the target.
    min_limit_kmh, max_limit_kmh : float
        Search range [km/h].
    tolerance_kmh : float
        Width of the final bracket [km/h].
    scan_step_kmh : float
        Step of the upward scan [km/h].
    workers : int
        Local worker processes.
    scheduler : str or distributed.Client, optional
        Dask scheduler.
    on_start : callable, optional
        Called once the options are checked and before any crossing is run, with the study as
        it is run at ``min_limit_kmh`` (its speeds the slowest of the search): the command
        line estimates and guards the search there.
    on_evaluation : callable, optional
        Called with each evaluation's dict (:attr:`FleetSpeedLimit.evaluations`) as soon as it
        is known (the command line's progress lines).

    Returns
    -------
    FleetSpeedLimit

    Raises
    ------
    InputError
        Not a fleet study, several scenarios, or bad options.
    """
    if getattr(study, "fleet", None) is None:
        raise InputError("the critical speed limit of a fleet needs a study with [[fleet]]")
    if len(scenarios(study)) != 1:
        raise InputError(f"the critical speed limit needs one roughness level and one obstacle "
                         f"in the study, it has {len(study.roughness)} x "
                         f"{len(study.obstacles)}")
    _choice("criterion", criterion, CRITERIA)
    _choice("speed model", model, SPEED_MODELS)
    _choice("decision", decision, DECISIONS)
    target = _check("target", target, "-")
    if target >= 1:
        raise InputError(f"target must be < 1 [-], got {target!r}")
    if posted_kmh is None:
        posted_kmh = study.fleet.speed_limit_kmh
        if posted_kmh is None:
            raise InputError("give the posted limit under which the study's speeds were "
                             "observed (traffic.speed_limit_kmh in the study, or "
                             "--posted-limit)")
    posted = _check("posted limit", posted_kmh, "km/h")
    lo_lim = _check("minimum limit", min_limit_kmh, "km/h")
    hi_lim = _check("maximum limit", max_limit_kmh, "km/h")
    if hi_lim <= lo_lim:
        raise InputError(f"maximum limit ({hi_lim:g} km/h) must exceed the minimum "
                         f"({lo_lim:g} km/h)")
    tol = _check("tolerance", tolerance_kmh, "km/h")
    step = _check("scan step", scan_step_kmh, "km/h")
    # a plain sample of all batches to the cap, the same at every limit (common random
    # numbers): the proportional allocation (a Neyman one would differ between limits)
    fleet0 = study.fleet
    if fleet0.mc.allocation != "proportional":
        study = replace(study, fleet=replace(fleet0, mc=replace(fleet0.mc,
                                                                allocation="proportional")))
    chunks = [c for b in range(max_batches(study.fleet)) for c in batch_chunks(study, 0, b)]
    per_limit = sum(c.n_crossings(study) for c in chunks)
    if on_start is not None:
        on_start(replace(study, fleet=study.fleet.transformed(
            **SPEED_MODELS[model](posted, lo_lim))))
    from .run import Executor, close_client, scheduler_client
    client, owned = scheduler_client(scheduler)
    executor = Executor(workers, client)
    evaluations, cache, used = [], {}, {"n": 0}

    def evaluate(limit):
        limit = round(limit, 9)
        if limit in cache:
            return cache[limit]
        fleet = study.fleet.transformed(**SPEED_MODELS[model](posted, limit))
        s = replace(study, fleet=fleet)
        # each chunk's rows reduced to their counts as they arrive: the memory of a limit's
        # evaluation does not grow with its crossings
        parts = []
        executor.map(s, [TrafficChunk(c.scenario, c.batch, c.k0, c.k1) for c in chunks],
                     lambda r: parts.append(StratumCounts.from_rows(r["rows"])), encode=False)
        used["n"] += per_limit
        counts = StratumCounts.concat(parts)
        t = traffic_table(counts, fleet).set_index("group").loc[ALL_TRAFFIC]
        p, lo, hi = (float(t[f"p_{criterion}"]), float(t[f"p_{criterion}_low"]),
                     float(t[f"p_{criterion}_high"]))
        ok = (hi if decision == "upper" else p) <= target
        evaluations.append({"limit_kmh": limit, "p": p, "p_low": lo, "p_high": hi, "ok": ok,
                            "v85_kmh": {c.name: float(c.speed.ppf(0.85))
                                        for c in fleet.classes}})
        if on_evaluation is not None:
            on_evaluation(evaluations[-1])
        cache[limit] = ok
        return ok

    def result(limit, bracket):
        return FleetSpeedLimit(criterion, target, posted, model, decision, limit, bracket,
                               used["n"], per_limit, evaluations)

    try:
        # the search of :func:`.critical.scan_bisect` for the first unacceptable limit
        lo, hi = scan_bisect(lambda v: not evaluate(v), lo_lim, hi_lim, step, tol)
        if lo is None:
            return result(None, (None, lo_lim))
        return result(lo, (lo, hi))
    except BrokenProcessPool:
        raise InputError("a worker process died (killed, or out of memory) during the search; "
                         "run the command again") from None
    finally:
        executor.close()
        close_client(client, owned)
