"""Closed loops without ROS: the graph's loop in one process (simulator, tracker, plant), its
services in lockstep, the work-zone run on SUMO.
"""
