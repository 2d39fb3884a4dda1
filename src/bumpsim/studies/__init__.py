"""Studies at scale: every combination of vehicles, speeds, roughness levels and obstacles over
many random road realisations; the probability of the adherence criteria with confidence
intervals; the critical speed.

* :mod:`.spec`: the study TOML schema, validated completely before anything runs.
* :mod:`.crossing`: one crossing reduced to its per-axle summary rows.
* :mod:`.run`: chunks, the local process pool and Dask executors, resumable Parquet storage.
* :mod:`.aggregate`: P(field 3), P(lift-off) with Wilson score intervals.
* :mod:`.critical`: the lowest speed at which a criterion reaches a probability.
* :mod:`.traffic`: fleets, speed distributions and bands, the sampling of fleet studies.
* :mod:`.traffic_aggregate`: traffic-level shares (stratified estimator), per-day counts, bands.
* :mod:`.adaptive`: fleet studies run in batches to a target interval half-width.

Speeds are in km/h in study files and on the command line (``speeds_kmh``); the functions take
them in km/h only where the name says so (``speed_kmh``), everything else is SI.
"""
from .spec import Study, ObstacleSpec, load_study, study_from_dict, road_seed, KEEP_CHOICES
from .crossing import crossing_rows, ROW_METRICS
from .run import (Chunk, plan_chunks, run_chunk, run_study, read_rows, finished_chunks,
                  write_outputs, study_road, StudyRun, ROW_KEYS)
from .aggregate import (wilson_interval, aggregate, AggregateSums, crossing_table,
                        aggregate_markdown)
from .critical import critical_speed, CriticalSpeed
from .traffic import (Fleet, FleetClass, SpeedDistribution, SpeedBands, MonteCarlo,
                      SPEED_DISTRIBUTIONS, speed_distribution, batch_draws)
from .traffic_aggregate import stratified_share, plain_share, traffic_table, band_table
from .adaptive import run_fleet_study

__all__ = ["Study", "ObstacleSpec", "load_study", "study_from_dict", "road_seed",
           "KEEP_CHOICES", "crossing_rows", "ROW_METRICS", "Chunk",
           "plan_chunks", "run_chunk", "run_study", "read_rows", "finished_chunks",
           "write_outputs", "study_road", "StudyRun", "ROW_KEYS", "wilson_interval",
           "aggregate", "AggregateSums", "crossing_table", "aggregate_markdown", "critical_speed",
           "CriticalSpeed", "Fleet", "FleetClass", "SpeedDistribution", "SpeedBands",
           "MonteCarlo", "SPEED_DISTRIBUTIONS", "speed_distribution", "batch_draws",
           "stratified_share", "plain_share", "traffic_table", "band_table", "run_fleet_study"]
