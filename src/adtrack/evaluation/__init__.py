"""The benchmark toolkit: MATLAB-faithful OPE metrics, the runner, reports, plots and statistics."""

from . import metrics
from .published import load_results, read_mat_result
from .report import Report, build_report
from .runner import RunSummary, run_benchmark
from .statistics import benchmark_statistics, dataset_statistics, illumination_table, statistics_table

__all__ = [
    "Report",
    "RunSummary",
    "benchmark_statistics",
    "build_report",
    "dataset_statistics",
    "illumination_table",
    "load_results",
    "metrics",
    "read_mat_result",
    "run_benchmark",
    "statistics_table",
]
