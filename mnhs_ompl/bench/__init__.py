"""OMPL benchmark runs (issue 4): ``ompl.tools.Benchmark``, OMPL's SQLite statistics, tables and box plots;
campaigns of such experiments, serial, in local processes or on Ray (issue 8)."""
from mnhs_ompl.bench.campaign import Campaign, Task, bundled_campaigns, load_campaign, parse_campaign
from mnhs_ompl.bench.campaign_run import CampaignResult, TaskReport, run_campaign
from mnhs_ompl.bench.execute import LocalPool
from mnhs_ompl.bench.experiment import BenchResult, benchmark_experiment, run_benchmark
from mnhs_ompl.bench.stats import PlannerSummary, logs_to_database, read_summaries, run_keys, stats_script

__all__ = [
    "BenchResult", "Campaign", "CampaignResult", "LocalPool", "PlannerSummary", "Task", "TaskReport",
    "benchmark_experiment", "bundled_campaigns", "load_campaign", "logs_to_database", "parse_campaign",
    "read_summaries", "run_benchmark", "run_campaign", "run_keys", "stats_script",
]
