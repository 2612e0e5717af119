"""The paper's experiments and the project's campaigns, one module per experiment, offline (no ROS graph).

`common` holds what they share (cells in parallel, provenance, CSV); `executors` where the
cases run (local pool or Ray); `case_store` a campaign's finished cases on disk. The
command line is `paretolane experiment NAME` (paretolane.cli.experiment).
"""
