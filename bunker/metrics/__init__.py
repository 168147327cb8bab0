"""Agreement metrics of aligned tables: Theil's inequality coefficient (paper eq. 6), RMSE, bias."""

from bunker.metrics.accuracy import RECEIVER_LIMITED, TIC_FLOOR_LIMIT, tic_floor
from bunker.metrics.compare import NO_MEASUREMENT, align_on_common_time, score_table, variant_tic
from bunker.metrics.paper import NOT_SCORED, paper_experiments, paper_tic_table, summary_table
from bunker.metrics.tic import bias, rmse, tic

__all__ = [
    "NOT_SCORED",
    "NO_MEASUREMENT",
    "RECEIVER_LIMITED",
    "TIC_FLOOR_LIMIT",
    "align_on_common_time",
    "bias",
    "paper_experiments",
    "paper_tic_table",
    "rmse",
    "score_table",
    "summary_table",
    "tic",
    "tic_floor",
    "variant_tic",
]
