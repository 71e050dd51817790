"""PhaseMP for Blender (extension entry point).

Smooth motion and fill in-betweens into new actions (the original action is
never modified), with a bone map onto PhaseMP's canonical skeleton. The work
is done by the bundled ``phasemp`` wheel (Rust).
"""

from __future__ import annotations


def register() -> None:
    from .phasemp_blender import blender

    blender.register()


def unregister() -> None:
    from .phasemp_blender import blender

    blender.unregister()
