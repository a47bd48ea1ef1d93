"""A design's hash (``hexapod_pin.sweeps.spec.design_hash``): what a sweep store checks before it resumes.

The hash covers every field but the name, and leaves out a field that holds its default, so that a later version
of the package that adds a design field (with a default) does not make existing stores refuse to resume.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hexapod_pin import HexapodDesign
from hexapod_pin.sweeps.spec import design_canonical, design_hash

#: Regression value: the reference design's hash as stored by this version. A change to the hashing or to the
#: reference design changes it, and with it every existing store's spec hash (they would refuse to resume).
REFERENCE_HASH = "32d6bc7d4e6ad2c22213904e8bfc27b4cd88228c432ccbbe2e8964e49461ca40"


def test_fields_at_their_default_are_left_out():
    d = HexapodDesign.default()
    data = design_canonical(d)
    assert "leg_diameter" not in data and "min_leg_clearance" not in data and "name" not in data
    assert {"base_anchors", "platform_anchors", "payload", "screw_lead"} <= set(data)
    thicker = d.replace(leg_diameter=0.08)
    assert design_canonical(thicker)["leg_diameter"] == 0.08
    assert design_hash(thicker) != design_hash(d)
    assert design_hash(d.replace(name="other")) == design_hash(d)


def test_a_field_added_later_with_a_default_keeps_the_hash():
    """A subclass stands for a later version of HexapodDesign with one more field."""

    @dataclasses.dataclass(frozen=True, eq=False)
    class LaterDesign(HexapodDesign):
        cable_mass: float = 0.0

    d = HexapodDesign.default()
    later = LaterDesign(**{f.name: getattr(d, f.name) for f in dataclasses.fields(d)})
    assert design_hash(later) == design_hash(d)
    assert design_hash(dataclasses.replace(later, cable_mass=0.5)) != design_hash(d)


def test_every_value_counts():
    d = HexapodDesign.default()
    anchors = d.base_anchors.copy()
    anchors[0, 0] = np.nextafter(anchors[0, 0], 1.0)  # one ulp
    assert design_hash(d.replace(base_anchors=anchors)) != design_hash(d)
    payload = dataclasses.replace(d.payload, mass=d.payload.mass * (1 + 1e-15))
    assert design_hash(d.replace(payload=payload)) != design_hash(d)


def test_the_reference_design_hash_is_stable():
    assert design_hash(HexapodDesign.default()) == REFERENCE_HASH
