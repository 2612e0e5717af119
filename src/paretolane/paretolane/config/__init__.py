"""Command-line inputs shared below the commands: scenario, drivers and planner files, `--set`,
`--mode`, checked argparse types.
"""
