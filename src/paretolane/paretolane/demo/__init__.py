"""The demo: the paper's scenario over the real node graph, selected against baseline, and a
receding run on a fault.
"""
