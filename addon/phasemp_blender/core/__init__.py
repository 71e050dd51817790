"""The add-on's logic without bpy: arrays, rotations, rigs, tasks, jobs.

Everything here runs (and is tested) in plain Python; ``..blender`` is the
glue that reads and writes Blender data.
"""
