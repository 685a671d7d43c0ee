"""OMPL benchmark runs (issue 4): ``ompl.tools.Benchmark``, OMPL's SQLite statistics, tables and box plots."""
from mnhs_ompl.bench.runner import BenchResult, run_benchmark
from mnhs_ompl.bench.stats import PlannerSummary, logs_to_database, read_summaries, stats_script

__all__ = [
    "BenchResult", "PlannerSummary", "logs_to_database", "read_summaries", "run_benchmark", "stats_script",
]
