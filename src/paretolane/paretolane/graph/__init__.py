"""The node graph as OS processes: launching and supervising it, DDS profiles and private
domains, network namespaces, the smoke nodes.
"""
