"""Bone maps between an armature and the canonical skeleton (no bpy).

A bone map is ``{canonical joint: armature bone}``; a bone may be empty
(unmapped). The canonical joints and the required ones come from ``phasemp``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import phasemp


def canonical_joints() -> list[str]:
    return phasemp.canonical_skeleton().names


def auto_map(bones: Iterable[str]) -> tuple[str | None, dict[str, str]]:
    """The detected preset (``None`` when no preset fits) and a map with an
    entry for every canonical joint (``""`` where the preset has no bone)."""
    names = list(bones)
    preset = phasemp.detect_preset(names) if names else None
    found = phasemp.preset_bone_map(preset, names) if preset else {}
    present = set(names)
    return preset, {j: (found.get(j, "") if found.get(j, "") in present else "") for j in canonical_joints()}


def problems(bone_map: Mapping[str, str], bones: Iterable[str]) -> list[str]:
    """What keeps ``bone_map`` from being used, in words a user can act on:
    required canonical joints without a bone, bones the armature lacks, and
    bones mapped twice."""
    present = set(bones)
    out = []
    unmapped = [j for j in phasemp.canonical_required() if not bone_map.get(j)]
    if unmapped:
        out.append("unmapped: " + ", ".join(unmapped) + " (pick a bone for each in the PhaseMP bone map)")
    missing = sorted({b for b in bone_map.values() if b and b not in present})
    if missing:
        out.append("not in the armature: " + ", ".join(missing))
    seen: dict[str, str] = {}
    twice = []
    for j, b in bone_map.items():
        if b and b in seen:
            twice.append(f"{b} ({seen[b]} and {j})")
        seen.setdefault(b, j)
    if twice:
        out.append("mapped twice: " + ", ".join(twice))
    return out
