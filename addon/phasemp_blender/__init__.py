"""PhaseMP for Blender: the add-on's Python package.

``core`` holds the logic without bpy (tested in plain Python), ``blender`` the
glue that reads and writes Blender data.
"""
